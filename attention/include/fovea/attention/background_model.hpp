#pragma once

#include <string_view>

#include "fovea/core/param_table.hpp"

// Parameters of the background-model motion attention (paper Section 4): a per-pixel Gaussian
// model of range (Stauffer and Grimson [19]) with the paper's heuristics for a moving sensor.
// Each heuristic is switchable so its effect can be measured; `heuristics = false` runs the
// plain model (steps 1, 6, 7 only: the paper's "without heuristics" column).
//
// The steps, as numbered below and in the implementation (paper Section 4, in its order):
//   1 initial motion detection      a valid pixel deviating from its model is a candidate
//   2 camera vs object motion       odometry predicts the model's range from the new viewpoint
//   3 closer / farther              closer halts learning, farther relearns fast
//   4 overall scene motion          too many candidates: relearn the whole image
//   5 connected components          filter candidate regions by size and shape
//   6 model update                  per-pixel learning rates chosen by steps 1-5
//   7 saliency                      new range against the updated model
//
// "sigma" below is the model's standard deviation floored at min_sigma_m:
// sigma = max(sqrt(variance), min_sigma_m).

namespace fovea::attention {

/// The builds of the background model's row kernels (BackgroundModelConfig::kernels).
enum class KernelBuild { widest, avx512, avx2, baseline };

/// Whether this CPU and this build of fovea run `build` as such (widest and baseline: always).
bool kernel_build_available(KernelBuild build);
/// "widest", "avx512", "avx2", "baseline".
std::string_view to_string(KernelBuild build);

struct BackgroundModelConfig {
  // --- the plain model (steps 1, 6, 7) ---

  /// Step 1: a pixel whose range r deviates from the model mean by |r - mean| >
  /// match_sigmas * sigma is a motion candidate. Unitless (standard deviations), default 3,
  /// allowed (0, 100]. Stauffer's "2.5 standard deviations" match test; MOG2's varThreshold
  /// is its square.
  double match_sigmas = 3.0;
  /// Floor of the model's standard deviation, metres, default 0.02, allowed (0, 100]. Keeps a
  /// well-learnt pixel from matching only its exact past (range noise never reaches zero).
  double min_sigma_m = 0.02;
  /// Standard deviation given to a freshly learnt pixel (first valid range), metres, default
  /// 0.10, allowed (0, 100]. MOG2's fVarInit, as a standard deviation.
  double initial_sigma_m = 0.10;
  /// Steady-state memory of the model, frames, default 50, allowed [1, 1e6]. The default
  /// learning rate of a pixel that has learnt n samples (this one included) is
  /// 1 / min(n, history_frames) (MOG2's rule: it learns fast while the pixel is young).
  double history_frames = 50.0;
  /// Step 7: saliency ramps linearly from 0 at match_sigmas to 1 at match_sigmas +
  /// saliency_scale_sigmas deviations from the updated model. Unitless (standard deviations),
  /// default 3, allowed (0, 100].
  double saliency_scale_sigmas = 3.0;

  // --- the heuristics (steps 2-5) ---

  /// Master switch, default true. false = the plain model: steps 1, 6 and 7 only, every
  /// candidate (closer or farther) learns at the default rate and is scored for saliency.
  bool heuristics = true;
  /// Step 2, default true: a candidate whose range is predicted by the odometry (the sensor's
  /// motion since the previous frame applied to the model's point) is camera motion: not a
  /// candidate, and its background is relearnt at once (mean := r).
  bool use_odometry = true;
  /// Step 2 for every pixel it does not explain, default true: with odometry, the mean of each
  /// valid pixel with a model is first carried to the new viewpoint (mean := its predicted
  /// range), then steps 3-6 apply as usual (candidates are still found against the uncarried
  /// mean). A match whose carry moved it by more than min_sigma_m / 10 teaches that frame to
  /// the mean only, not the variance (the residual is then camera motion and approximation
  /// error, not range noise). false: only candidates use the odometry (the paper's text);
  /// camera motion smaller than the match band then accumulates as lag and variance
  /// (measured: from a fresh model, 0.1 m per frame towards a wall at 8 m made sigma 0.9 m in
  /// 40 frames), and the background behind a halted object stays where it was.
  bool odometry_carries_model = true;
  /// Step 2: |r - predicted| < odometry_tolerance_m + match_sigmas * sigma is camera motion.
  /// Metres, default 0.10, allowed [0, 100]. Covers odometry error and the per-pixel
  /// approximation (the model point seen along its old ray, not re-projected).
  double odometry_tolerance_m = 0.10;
  /// Step 2's neighbourhood test, default true (beyond the paper's text, in its per-pixel
  /// spirit). Under rotation and translation the image slides by a pixel or more per frame, so
  /// near a depth edge a pixel may now see the surface its NEIGHBOUR's model holds (a box edge
  /// moved into pixels whose model is the wall behind it); the per-pixel test then calls it
  /// "closer", learning halts there (step 3) and the region grows frame after frame. With the
  /// test, a candidate the per-pixel test left unexplained is still camera motion when its range
  /// matches (|r - predicted_k| < odometry_tolerance_m + match_sigmas * sigma_k) the predicted
  /// range of ANY model pixel k in a window around it, and is relearnt at once like any camera
  /// motion. The window comes from the odometry, per candidate and per axis: the image
  /// displacement the sensor's motion causes at that pixel for the nearer of the observed and
  /// the model range (formula in background_attention.cpp), rounded up, capped at
  /// odometry_search_max_cols / odometry_search_max_rows. No motion (a static sensor) gives an
  /// empty window: static scenes are unchanged. Only candidates are searched. false: the
  /// paper's per-pixel test only.
  bool odometry_search = true;
  /// Step 2, default true: the window reaches only towards where the pixel's content came from
  /// (the displacement's source), not as far on the other side. A moving object's own edge
  /// advances over the background by its own motion; a symmetric window lets the object's
  /// pixels already in the model (an object present in the first frame) explain its advancing
  /// edge, frame after frame, whatever direction it moves in. false: symmetric, +-the
  /// displacement in each axis.
  bool odometry_search_directed = true;
  /// Step 2, default true: a candidate that was accepted as a moving object on the previous
  /// frame (step 5) is not searched; only its own pixel test can explain it. An object already
  /// found is not eaten from behind by the model pixels that hold it (an object in the first
  /// frame, or an edge the test explained once). false: every candidate is searched.
  bool odometry_search_keeps_accepted = true;
  /// Step 2: largest half-width of the neighbourhood window, columns, default 4, allowed
  /// [0, 64]: 0.8 deg on the default grid, a 0.4 deg turn plus 0.025 m of travel seen at
  /// 2.5 m between two uniform frames. A larger displacement is no longer a small-window
  /// matter (steps 4 and 5 handle it) and a wider window starts explaining objects that move
  /// beside furniture at their own range.
  int odometry_search_max_cols = 4;
  /// Step 2: largest half-height of the neighbourhood window, rows, default 2, allowed [0, 64].
  /// Rows are about 4 times coarser than columns on the default grid (0.78 vs 0.2 deg).
  int odometry_search_max_rows = 2;
  /// Step 3, default true: a candidate closer than the model is a foreground object (learning
  /// halts there, rate 0); one farther away is a background change (uncovered or moved away):
  /// relearnt at farther_rate and never salient. false: both sides are foreground candidates
  /// that learn at the default rate.
  bool closer_farther = true;
  /// Step 3: learning rate where the background moved away (candidate farther than the model).
  /// Per frame, default 0.5, allowed (0, 1].
  double farther_rate = 0.5;
  /// Step 4, default true: when more than scene_motion_share of the modelled valid pixels are
  /// candidates after step 2 (a jolt, a fast turn), the whole image is relearnt at
  /// scene_relearn_rate instead of being flagged, and the frame's saliency is zero.
  bool scene_motion = true;
  /// Step 4: share of the valid pixels with a model that must be candidates for overall scene
  /// motion. Unitless, default 0.35, allowed (0, 1].
  double scene_motion_share = 0.35;
  /// Step 4: learning rate of every valid pixel on a scene-motion frame. Per frame, default 1
  /// (the model restarts from the new view), allowed (0, 1].
  double scene_relearn_rate = 1.0;
  /// Step 5, default true: 8-connected components of the foreground candidates are filtered
  /// by size and shape. false: every foreground candidate is accepted.
  bool component_filter = true;
  /// Step 5: components with fewer pixels are noise (not salient; their mean learns at the
  /// default rate, their variance only with noise_teaches_variance). Pixels, default 12,
  /// allowed [1, 1e8].
  int min_component_pixels = 12;
  /// Step 5, persistence: a component with at least this many pixels but fewer than
  /// min_component_pixels is not noise when one of its pixels, or one of their 8 neighbours,
  /// was salient or noise in the previous frame (the model's previous labels; warped into this
  /// viewpoint with motion_compensation): a small object far away stays where it was, range
  /// noise does not. It then goes through the shape tests as a large one. Pixels, default 0
  /// (off: the paper's size test), allowed [0, 1e8]; values >= min_component_pixels change
  /// nothing.
  int min_persistent_pixels = 0;
  /// Step 5: components covering more than this share of the image are misclassified
  /// background (relearnt at fast_relearn_rate, not salient). Unitless, default 0.25, allowed
  /// (0, 1].
  double max_component_share = 0.25;
  /// Step 5: components whose fill (area / bounding-box area) is below this are misclassified
  /// (thin slivers: moving depth edges under camera motion). Unitless, default 0.15, allowed
  /// [0, 1].
  double min_fill = 0.15;
  /// Step 5, shape: foreground pixels on no horizontal run of at least this many foreground
  /// pixels (the foreground mask opened by a horizontal line of this length) are depth-edge
  /// slivers, misclassified (fast_relearn_rate, not salient): a depth edge that moved or
  /// flickered by a column or two, many rows tall (a thin table leg under mount vibration, a
  /// post edge under a turn). So is every component whose bounding box is narrower, and a
  /// sliver attached to something wider (a leg under a flickering table edge) is cut off it
  /// (and put back if that is an accepted object: slivers_attach). Components smaller than
  /// min_component_pixels are noise before this test (size before shape). Columns, default 3
  /// (0.6 deg on the default grid: a 0.5 m wide object stays wider out to 45 m; a thin arm link
  /// seen along its length has long runs), allowed [1, 1e6]; 1 disables.
  int min_component_cols = 3;
  /// Step 5, shape: the same along columns (vertical runs, applied after the horizontal test),
  /// rows, default 1 (disabled: one row is already 0.78 deg on the default grid, the height of
  /// a thin arm link at 3 m; measured, 2 rejects parts of the manipulator's arm), allowed
  /// [1, 1e6].
  int min_component_rows = 1;
  /// Step 5, default true: slivers 8-connected (directly or through other sliver pixels) to an
  /// accepted component are part of that object and accepted with it. A robot's 0.04 m mast
  /// seen at 5 m is 2 columns wide, as a table leg is, but it stands on a solid moving body;
  /// the leg usually hangs on nothing accepted. The price: a sliver hanging on an accepted
  /// false positive goes with it. Measured on the five built-in scenes: attaching keeps the
  /// robots' masts in the planned band (robot-crossing's guaranteed increase 3.6 -> 6.9,
  /// object saliency +0.01 to +0.02 everywhere) for 2 points of share of potential on the two
  /// moving-sensor scenes. false: every sliver is misclassified.
  bool slivers_attach = true;
  /// Step 5: slivers attach only to accepted components at least this many rows tall. Rows,
  /// default 3, allowed [1, 1e6]; 1: to any. A horizontal depth edge flickering between two
  /// surfaces (the manipulator's table front edge, sampled by one row of 76) is a one-row
  /// component that passes the size test; with 1, the table legs hang on it and the band goes
  /// to the table on about half the zoomed frames. Measured with 2 ms flyback: 1 -> 2 took the
  /// manipulator 47 -> 86% of potential, the other four scenes and two-robots unchanged;
  /// without flyback (Table 2) only robot-approach-moving changed (91 -> 93%, IoU 0.51 -> 0.54,
  /// guaranteed increase 2.1 -> 1.3). Where three leg tops side by side sit under the edge
  /// (a run three columns wide, not a sliver), the edge is two rows tall: 2 -> 3 (README,
  /// "Ablation") takes those frames back too.
  int min_attach_rows = 3;
  /// Step 5: learning rate of misclassified regions. Per frame, default 0.5, allowed (0, 1].
  double fast_relearn_rate = 0.5;
  /// Step 6, default false: pixels of noise components (step 5, too small) learn their mean at
  /// the default rate, but not their variance. A deviation beyond match_sigmas is not range
  /// noise of the pixel's Gaussian; teaching it to the variance (one 2.6 m step at rate 1/50
  /// raises sigma from 0.02 to 0.37 m) blinds the pixel, and a slowly moving object, whose
  /// advancing edge gives a few such pixels per frame, is absorbed pixel by pixel (measured:
  /// the manipulator's arm, and the robots' edges). The flicker of static depth edges under
  /// vibration, which that absorption used to hide, is left to the sliver test. true: noise
  /// teaches the variance too (the plain update, as before).
  bool noise_teaches_variance = false;

  // --- motion compensation (issue 6; "background-mc" turns it on) ---

  /// Step 2 by warping, default false (the paper's "background" keeps its per-pixel test).
  /// true: with odometry, before step 1 the whole model (mean, variance, samples, and the
  /// previous frame's labels) is carried into the new viewpoint by ModelWarp
  /// (fovea/attention/model_warp.hpp: each model pixel a 3D point, moved by
  /// current_from_previous, projected into the grid, nearest surface wins); pixels the motion
  /// uncovers have no model and are learnt, never salient. Steps 1-7 then run against the
  /// warped model as for a still sensor (the camera-motion test of step 2 with the identity
  /// motion, i.e. odometry_tolerance_m absorbs the odometry's error, and the neighbourhood test
  /// with the residual window below). Needs heuristics and use_odometry; otherwise ignored.
  bool motion_compensation = false;
  /// Motion compensation, default true: the odometry is checked against the image before the
  /// warped model is used. Of the valid pixels, those matching the model (|r - mean| <=
  /// match_sigmas * sigma + odometry_tolerance_m) are counted against the warped and the
  /// unwarped model; when the warped one matches fewer, the odometry is taken as wrong for
  /// this frame: the model is not warped and step 2 is skipped (as without odometry), and the
  /// frame is counted (BackgroundModelStats::compensation_rejected_frames). false: always warp.
  bool motion_compensation_check = true;
  /// Motion compensation: half-width of step 2's neighbourhood window after the warp, columns,
  /// default 0 (none), allowed [0, 64]. The odometry's error (scenes: a random walk of 0.05 deg
  /// and 3 mm per frame) can leave depth edges misregistered by a pixel; with a window, a
  /// candidate matching a warped model pixel this close is camera motion. Measured (on an
  /// earlier build of the warp, nearest-pixel coverage): 1 x 1 explained the advancing edges of
  /// the moving robots too (object saliency on robot-crossing-moving 0.92 -> 0.61), so it is off
  /// by default.
  int motion_compensation_search_cols = 0;
  /// Motion compensation: half-height of that window, rows, default 0, allowed [0, 64].
  int motion_compensation_search_rows = 0;
  /// Motion compensation: step 5's min_component_rows on frames whose model was warped (the
  /// larger of the two applies), rows, default 2, allowed [1, 1e6]. A horizontal depth edge
  /// that the motion moves by a fraction of a row (0.78 deg on the default grid) crosses a row
  /// centre now and then; the warped model, a sample of the surface, then holds the far
  /// surface in a one-row line along the edge, which the new frame sees as "closer": a line a
  /// single row high, which this removes as a sliver (and slivers_attach puts back where it
  /// hangs on an accepted object). Measured: a box 3 m away under 0.024 m of forward motion
  /// per frame scored 22,676 pixels in 35 frames with 1, none with 2.
  int motion_compensation_min_rows = 2;
  /// Motion compensation: step 5's min_component_cols on frames whose model was warped (the
  /// larger of the two applies), columns, default 4, allowed [1, 1e6]. The same along rows: the
  /// odometry's error and the sampling leave a vertical depth edge misregistered by a fraction of
  /// a column, and the warped model holds the far surface in strips up to three columns wide
  /// along thin structures. Measured with a 2 ms flyback: robot-approach-moving 77 -> 87% of
  /// potential (a 12-pixel component at the right-hand table, columns 428-434 on uniform frames
  /// 16-32, won the band from the robot 8 m away; object saliency 0.69 -> 0.68, guaranteed
  /// increase 2.6 -> 2.3), robot-crossing-moving 93% either way. A still sensor's model is never
  /// warped, so static scenes keep min_component_cols: 4 there would cut small objects (the
  /// drone of two-robots loses parts).
  int motion_compensation_min_cols = 4;

  // --- implementation ---

  /// Which build of the per-pixel row kernels runs. On x86-64 with GCC they are compiled three
  /// times, by function attributes (the project's compile flags are unchanged, no intrinsics):
  /// the SSE2 baseline, AVX2 (8 float lanes) and AVX-512 (F, VL, BW, DQ: 16 float lanes, 32
  /// vector registers, mask registers), chosen at run time. Results are bit-identical in every
  /// build (no fused multiply-add; tests/attention/test_parity.cpp checks each build this CPU
  /// runs against a scalar reference): this only changes speed (README "Performance").
  /// widest (default): the widest build this CPU runs; avx512 / avx2: at most that build
  /// (narrower when the CPU lacks it); baseline: the SSE2 build. Other CPUs and compilers
  /// have one build. stats().kernels names the build in use.
  KernelBuild kernels = KernelBuild::widest;

  /// The parameters: names, ranges and meanings (validate(), --set and the docs list).
  static ParamTable<BackgroundModelConfig> params();
  /// Throws ConfigError("attention.background.<field>", ...) naming the field and its allowed
  /// range when a value is outside it (never replaces a bad value).
  void validate() const;
};

}  // namespace fovea::attention
