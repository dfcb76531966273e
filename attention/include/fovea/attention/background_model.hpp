#pragma once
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
  /// Step 2's neighbourhood test, default true: a candidate the odometry does not explain at its
  /// own pixel is still camera motion when its range matches (the same test, against that
  /// pixel's own sigma) the predicted range of ANY model pixel in a window around it. Under
  /// rotation and translation the image slides by a pixel or more per frame near a depth edge,
  /// so the pixel now sees the surface its neighbour's model holds (a box edge moved into
  /// pixels whose model is the wall behind it). The window's half-size is, per candidate, the
  /// image displacement the odometry's motion causes for the nearer of the observed and the
  /// model range, rounded up, per axis (columns from the horizontal part, rows from the
  /// vertical part; formula in background_attention.cpp), capped at odometry_search_max_cols
  /// and odometry_search_max_rows. No motion (a static sensor) gives a window of 0: static
  /// scenes are unchanged. Only candidates are searched. false: the paper's per-pixel test only.
  bool odometry_search = true;
  /// Step 2: largest half-width of the neighbourhood window, columns, default 4, allowed
  /// [0, 64]. 4 columns (0.8 deg on the default grid) covers a 0.4 deg turn plus 0.025 m of
  /// travel seen at 2.5 m; a larger displacement is not a small-window matter (step 4 and
  /// step 5 handle it) and a wider window would start explaining objects beside furniture.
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
  /// Step 5: components with fewer pixels are noise (learn at the default rate, not salient).
  /// Pixels, default 12, allowed [1, 1e8].
  int min_component_pixels = 12;
  /// Step 5: components covering more than this share of the image are misclassified
  /// background (relearnt at fast_relearn_rate, not salient). Unitless, default 0.25, allowed
  /// (0, 1].
  double max_component_share = 0.25;
  /// Step 5: components whose fill (area / bounding-box area) is below this are misclassified
  /// (thin slivers: moving depth edges under camera motion). Unitless, default 0.15, allowed
  /// [0, 1].
  double min_fill = 0.15;
  /// Step 5: components whose bounding box is narrower than this are misclassified (a depth
  /// edge that moved or flickered by a column or two: a thin table leg under mount vibration,
  /// a post edge under a turn). Columns, default 3 (0.6 deg on the default grid: an object
  /// 0.5 m wide stays wider than that out to 45 m), allowed [1, 1e6]; 1 disables the test.
  int min_component_cols = 3;
  /// Step 5: components whose bounding box is shorter than this are misclassified (the same for
  /// horizontal edges). Rows, default 1 (disabled: one row is already 0.78 deg on the default
  /// grid, the height of a thin arm link at 3 m), allowed [1, 1e6].
  int min_component_rows = 1;
  /// Step 5: learning rate of misclassified regions. Per frame, default 0.5, allowed (0, 1].
  double fast_relearn_rate = 0.5;

  /// Throws ConfigError("attention.background.<field>", ...) naming the field and its allowed
  /// range when a value is outside it (never replaces a bad value).
  void validate() const;
};

}  // namespace fovea::attention
