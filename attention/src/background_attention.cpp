// Background-model motion attention (paper Section 4): a per-pixel Gaussian model of range
// with the paper's heuristics for a moving sensor. The step numbers (1-7) are those of
// background_model.hpp, which follow the paper's order.
//
// Data layout. The per-pixel model is struct-of-arrays in one contiguous buffer: three planes of
// width * height floats (mean, variance, samples learnt). With a single Gaussian per pixel every
// plane is read and written with unit stride, so the row loops map straight onto SIMD lanes;
// array-of-structs (MOG2's layout, which suits its variable number of mixture components) would
// need strided loads and shuffles here. The frame's decisions live in one byte per pixel (a
// Label), plus the foreground mask step 5 hands to OpenCV, so a frame streams the model twice
// (classify reads it, and carries the means when the odometry is used; update_and_score reads
// and writes it) and little else. The neighbourhood test recomputes the predicted range and
// match band of the model pixels in its windows, row by row and only for the rows it needs,
// rather than classify storing two more planes for every pixel (those stores were a quarter of
// the frame's time: the frame is bound by memory traffic, not arithmetic); it also reads the
// previous frame's labels (two label planes, swapped per frame).
//
// Per frame:
//   classify             steps 1-3, writes a Label per pixel, the mask and the band of rows
//                        holding foreground
//   search_neighbourhood step 2's neighbourhood test on the candidates classify left
//                        unexplained (with odometry)
//   (step 4)             counts of classify decide overall scene motion
//   filter_components    step 5 on the mask's band (cut_slivers, then connected components),
//                        rewrites the labels of foreground pixels
//   update_and_score     steps 6-7, turns each Label into a learning rate, updates, scores the
//                        band (elsewhere nothing is accepted, saliency 0)
// classify and update_and_score are branch-free row loops over restrict pointers that GCC
// vectorises, their arithmetic at one 32-bit lane per pixel (bytes are widened and narrowed in
// separate loops over an L1 row scratch), built three times: SSE2 baseline, AVX2 and AVX-512,
// chosen at run time, bit-identical (RowKernels). search_neighbourhood visits only the
// candidates classify left (found eight labels at a time); step 5 walks the labeller's runs,
// not the band's pixels. Nothing is allocated
// after the first frame of a grid (step 5's labeller keeps its buffers; they grow only for a
// frame with more components than any before).
//
// Float arithmetic: the kernels work in float, in a fixed order of operations, without
// fast-math, so a scalar per-pixel reference that follows the same formulas gives bit-identical
// results (tests/attention/test_parity.cpp holds one).

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "fovea/attention/background_attention.hpp"
#include "fovea/attention/components.hpp"
#include "fovea/attention/model_warp.hpp"
#include "fovea/core/geometry.hpp"

#include "byte_scan.hpp"
#include "isa_builds.hpp"
#include "lanes.hpp"

namespace fovea::attention {
namespace {

// What steps 1-5 decided for a pixel (the label plane).
using Label = std::uint8_t;
constexpr Label kInvalid = 0;        // not valid: no update, never salient
constexpr Label kLearnt = 1;         // first valid range of the pixel: the model starts here
constexpr Label kMatch = 2;          // fits the model: default rate (step 6)
constexpr Label kCamera = 3;         // step 2: explained by odometry, mean := r
constexpr Label kForeground = 4;     // step 3: foreground candidate, awaiting step 5
constexpr Label kFarther = 5;        // step 3: background moved away, relearnt at kFartherRate
constexpr Label kAccepted = 6;       // step 5: in an accepted component, salient
constexpr Label kNoise = 7;          // step 5: too small a component, default rate
constexpr Label kMisclassified = 8;  // step 5: too large or too thin a component, fast relearn
constexpr Label kCarried = 9;  // step 2: a match moved by the odometry: default rate, no variance
constexpr Label kSliver = 10;  // step 5, transient: on too narrow a run, misclassified unless it
                               // hangs on an accepted component
constexpr Label kEdgeMatch = 11;  // step 2: matches a neighbour's model (match_edges): held
constexpr Label kReceding = 12;   // step 3: farther, in a region that still occludes what is
                                  // beside it (an object moving away): salient, relearnt at
                                  // kFartherRate
// Step 6, motion compensation (hold_trends): a match closer than its model by more than
// kTrendSigmas sigma on this frame (kCloserOnce) or on two frames in a row (kCloserTwice); both
// learn as kMatch. On the third it is a closer candidate.
constexpr Label kCloserOnce = 13;
constexpr Label kCloserTwice = 14;

constexpr double kAngleTolerance = 1e-9;

// The heuristics' fixed parts (the paper's steps at the values fovea always ran them with).
constexpr int kSearchMaxCols = 4;   // step 2: the neighbourhood window's largest half-width
constexpr int kSearchMaxRows = 2;   // and half-height (rows are about 4 times coarser)
// Step 2's edge match (motion compensation, a still sensor): unreported mount vibration of a
// few tenths of a degree moves a depth edge by up to two columns of 0.2 deg.
constexpr int kEdgeMatchCols = 2;
constexpr double kFartherRate = 0.5;        // step 3: where the background moved away
constexpr double kSceneRelearnRate = 1.0;   // step 4: the model restarts from the new view
// Step 4 with motion compensation: on a frame whose model is in its viewpoint, the candidates
// must exceed scene_motion_share also outside the densest azimuth span holding this share of the
// modelled pixels (one object, however close, fills a compact span; missed motion moves it all).
constexpr double kSceneObjectSpan = 0.5;
constexpr double kMaxComponentShare = 0.25;  // step 5: larger components are background
constexpr double kMinFill = 0.15;           // step 5: sparser components are slivers
constexpr int kMinAttachRows = 3;  // step 5: slivers attach only to objects this tall
// Step 5, with motion compensation: a sliver pixel attaches through a neighbour whose range is
// within this share of the nearer of the two (one surface); a thin post behind an object's edge,
// where a warp misregisters it, does not.
constexpr float kAttachRangeShare = 0.1f;
constexpr double kFastRelearnRate = 0.5;    // step 5: misclassified regions
// Motion compensation: a warped model misregisters depth edges by a fraction of a pixel, so
// warped frames ask for components at least this tall and wide (the larger test applies).
constexpr int kWarpedMinRows = 2;
constexpr int kWarpedMinCols = 4;
// Step 5 on warped frames, small distant objects: an object's size in pixels falls with its
// range (a pedestrian at 40 m is 3 columns wide), so the size and width tests also pass in
// metres, at the nearest range of the component (of the run). A component is not noise when
// its pixels cover kMinObjectAreaM2 there (and number at least kMinFarPixels); a run is not a
// sliver when it is kMinObjectWidthM wide there (and at least kMinFarCols long). Either only
// when most of its pixels are unexplained by the model beside them (edge_match: no model within
// kEdgeMatchCols in the row holds their range): a depth edge the warp misregisters by a pixel
// or two has its own surface's model next to it, at any range; a new object in front does not.
// And only for a component at most kMaxSmallObjectM tall there: a strip many metres tall is a
// misregistered vertical edge (a facade seen at grazing incidence, a post), not a small object.
constexpr double kMinObjectAreaM2 = 0.05;
constexpr double kMinObjectWidthM = 0.15;
constexpr double kMaxSmallObjectM = 3.0;
constexpr int kMinFarPixels = 4;
constexpr int kMinFarCols = 2;
// Step 3 on warped frames, receding objects: neighbouring farther pixels are one surface when
// their ranges differ by at most kSurfaceSlope (a surface within 45 deg of facing the sensor)
// times the range times the angle between their rays, plus kSurfaceNoiseM; such a surface is
// an object when, on its left and on its right, more than kOccludingShare of its neighbours
// outside it are farther than that (or return nothing).
constexpr double kSurfaceSlope = 1.0;
constexpr double kSurfaceNoiseM = 0.05;
constexpr double kOccludingShare = 0.5;
// Step 3, receding: beside a farther pixel the object may go on with pixels of another label
// (rejected candidates, uncovered pixels); the side test looks across at most kSideWalkCols more
// such pixels of one surface for where it ends, and past them asks the scene to be
// kSideBehindShare of the range farther (a post's edge is a few centimetres in front of its
// wall).
constexpr int kSideWalkCols = 4;
constexpr double kSideBehindShare = 0.05;
// Step 6's trend rule (motion compensation): a match closer than mean - kTrendSigmas sigma on
// kTrendFrames frames in a row is approaching, not noise (Gaussian noise does that with odds of
// 0.16^3).
constexpr double kTrendSigmas = 1.0;
constexpr int kTrendFrames = 3;
// Step 6's trend rule, holes: a run of at most kMaxTrendHole pixels closer than mean -
// kTrendSigmas sigma on this frame, between two closer candidates along a row or a column, is
// a candidate (fill_trend_holes).
constexpr int kMaxTrendHole = 3;
// Step 6's trend rule: the sensor is in place (still, or turning about itself) when it moved by
// at most this since the previous frame: a carried model then has no range error from the
// odometry (a pan head's optical centre a few centimetres off its axis moves about 1 mm).
constexpr double kInPlaceStepM = 0.01;
constexpr float kMaxRange = std::numeric_limits<float>::max();

// Per-frame constants of the kernels, in float.
struct KernelParams {
  float match_sigmas = 0, min_sigma_m = 0, initial_var = 0, history = 0, inv_scale = 0;
  float inv_history = 0;  // 1 / history, in float (the default rate of a mature pixel)
  float tolerance_m = 0, farther_rate = 0, fast_rate = 0, scene_rate = 0;
  bool halting = false;      // accepted foreground stops learning (heuristics on)
  bool two_sided = false;    // foreground on both sides of the model (heuristics off)
  bool components = false;   // step 5 runs; otherwise every foreground pixel is accepted
  bool scene = false;        // step 4 fired on this frame
  float carry_noise_m = 0;   // a carry larger than this keeps the variance from learning
};

// current_from_previous in float. Its first two rotation columns are pre-applied to the column
// rays (ClassifyRow::ray_*); the third column and the translation are here.
struct MotionParams {
  float r02 = 0, r12 = 0, r22 = 0, tx = 0, ty = 0, tz = 0;
};

// Step 2's neighbourhood window, in float: the motion as a rotation vector
// (angle times axis, radians) and a translation (metres), the grid's pitch as pixels per
// radian, and the caps.
struct SearchParams {
  float wx = 0, wy = 0, wz = 0, tx = 0, ty = 0, tz = 0;
  float rows_per_rad = 0;  // 1 / row pitch (0: a single row, no vertical search)
  int max_cols = 0, max_rows = 0;
};

// Pixel counts accumulated by classify_row.
struct ClassifyCounts {
  int valid = 0, learnt = 0, candidates = 0, camera = 0, foreground = 0, farther = 0;
};

// One row of every plane classify_row reads or writes. The planes never overlap (restrict),
// which lets the compiler vectorise without run-time alias checks.
struct ClassifyRow {
  const float* __restrict range;
  const std::uint8_t* __restrict valid;
  const std::uint8_t* __restrict missing;
  float* __restrict mean;  // written only when step 2 carries the model
  const float* __restrict variance;
  const float* __restrict samples;
  const float* __restrict ray_x;  // per column: R (cos az, sin az, 0), step 2 only
  const float* __restrict ray_y;
  const float* __restrict ray_z;
  std::uint8_t* __restrict label;
  std::uint8_t* __restrict mask;
  std::int32_t* __restrict ok;    // row scratch: valid and not missing, as 32-bit lanes
  std::int32_t* __restrict code;  // row scratch: the labels as 32-bit lanes
  float cos_el, sin_el;           // the row's elevation
};

// One row of the model for predict_row (the neighbourhood test's predictions).
struct PredictRow {
  const float* __restrict mean;
  const float* __restrict variance;
  const float* __restrict samples;
  const std::uint8_t* __restrict label;  // as classify wrote them
  const float* __restrict ray_x;
  const float* __restrict ray_y;
  const float* __restrict ray_z;
  float* __restrict predicted;
  float* __restrict band;
  std::int32_t* __restrict code;  // row scratch
  float cos_el, sin_el;
};

struct UpdateRow {
  const float* __restrict range;
  const std::uint8_t* __restrict label;
  float* __restrict mean;
  float* __restrict variance;
  float* __restrict samples;
  float* __restrict saliency;
  std::int32_t* __restrict code;  // row scratch: the labels as 32-bit lanes
};


using detail::select;

// Step 2's prediction for a model pixel with mean m on a ray of the row (cos_el ce) and column
// (ray_* = R (cos az, sin az, 0)), s* = sin_el R e_z, t the translation: |m R ray + t|. The
// one formula classify_row and predict_row share, so the neighbourhood test sees bit for bit
// what the per-pixel test saw.
FOVEA_ISA_INLINE float predicted_range(float m, float ce, float rx, float ry, float rz, float sx,
                                          float sy, float sz, float tx, float ty, float tz) {
  const float px = m * (ce * rx + sx) + tx;
  const float py = m * (ce * ry + sy) + ty;
  const float pz = m * (ce * rz + sz) + tz;
  return std::sqrt(px * px + py * py + pz * pz);
}

// Step 1's match threshold, match_sigmas * sigma.
FOVEA_ISA_INLINE float match_threshold(float variance, const KernelParams& p) {
  return p.match_sigmas * std::max(std::sqrt(variance), p.min_sigma_m);
}

// The row kernels below keep their arithmetic loop free of 8-bit data: GCC vectorises a loop at
// the lane count of its narrowest type, so one loop mixing the frame's and the labels' bytes
// with float arithmetic ran 16 pixels per iteration, every float operation four times over and
// every byte flag widened again for each use (about 900 instructions per 16 pixels in
// classify). Each kernel therefore widens its bytes into a 32-bit row scratch first, does the
// arithmetic at 4 lanes (SSE2) with one 32-bit lane per pixel, and narrows its labels in a last
// byte loop; the scratch rows stay in L1.

// Steps 1-3 for one row (formulas in BackgroundAttentionImpl::classify).
template <bool kOdometry>
FOVEA_ISA_INLINE void classify_row(int width, ClassifyRow q, KernelParams p, MotionParams motion,
                                      ClassifyCounts& counts) {
  for (int x = 0; x < width; ++x) {
    q.ok[x] = (q.valid[x] != 0) & (q.missing[x] == 0);
  }
  const float ce = q.cos_el;
  const float sx = q.sin_el * motion.r02, sy = q.sin_el * motion.r12, sz = q.sin_el * motion.r22;
  const float tx = motion.tx, ty = motion.ty, tz = motion.tz;
  const std::int32_t foreground_label = p.components ? kForeground : kAccepted;
  int valid = 0, learnt = 0, candidates = 0, camera = 0, foreground = 0, farther = 0;
  for (int x = 0; x < width; ++x) {
    const float r = q.range[x], m = q.mean[x], v = q.variance[x], n = q.samples[x];
    const bool ok = (q.ok[x] != 0) & (r > 0.0f) & (r <= kMaxRange);
    const bool modelled = n > 0.0f;
    // Step 1: deviation beyond match_sigmas * sigma.
    const float d = r - m;
    const float threshold = match_threshold(v, p);
    const bool candidate = ok & modelled & (std::fabs(d) > threshold);
    // Step 2: explained by the sensor's own motion.
    bool explained = false;
    bool carried = false;
    if constexpr (kOdometry) {
      const float predicted =
          predicted_range(m, ce, q.ray_x[x], q.ray_y[x], q.ray_z[x], sx, sy, sz, tx, ty, tz);
      explained = candidate & (std::fabs(r - predicted) < p.tolerance_m + threshold);
      // The pixel's background is carried to the new viewpoint before it learns.
      const bool carry = ok & modelled & !explained;
      q.mean[x] = select(carry, predicted, m);
      carried = carry & !candidate & (std::fabs(predicted - m) > p.carry_noise_m);
    }
    // Step 3: closer is foreground, farther is background change.
    const bool moving = candidate & !explained;
    const bool fg = moving & (p.two_sided | (d < 0.0f));
    const bool far = moving & !fg;
    const bool learn = ok & !modelled;

    std::int32_t l = ok ? kMatch : kInvalid;
    l = learn ? kLearnt : l;
    l = carried ? kCarried : l;
    l = explained ? kCamera : l;
    l = far ? kFarther : l;
    l = fg ? foreground_label : l;
    q.code[x] = l;

    valid += ok;
    learnt += learn;
    candidates += candidate;
    camera += explained;
    foreground += fg;
    farther += far;
  }
  for (int x = 0; x < width; ++x) {
    const std::int32_t l = q.code[x];
    q.label[x] = static_cast<Label>(l);
    q.mask[x] = l == foreground_label ? 255 : 0;
  }
  counts.valid += valid;
  counts.learnt += learnt;
  counts.candidates += candidates;
  counts.camera += camera;
  counts.foreground += foreground;
  counts.farther += farther;
}

// Steps 6-7 for one row (formulas in BackgroundAttentionImpl::update_and_score). kScore false:
// the row holds no accepted pixel, so only the model is updated and the saliency row is zero.
// kYoung false: no valid pixel of the row with a model (among them every one that learns at the
// default rate 1 / min(n + 1, history)) has n + 1 < history, so that rate is 1 / history for
// all of them and the per-pixel division (a tenth of the frame's time) is not done; the same
// value, so the same bits. After the first history_frames frames most rows are such rows.
template <bool kScore, bool kYoung>
FOVEA_ISA_INLINE void update_pixels(int width, UpdateRow q, KernelParams p) {
  // q.code holds the labels (update_row). deviation = max(-e, k e): |e| when two-sided (k = 1),
  // max(-e, 0) on the closer side (k = 0).
  const float k = p.two_sided ? 1.0f : 0.0f;
  const float accepted_factor = p.halting ? 0.0f : 1.0f;
  const bool accepted_gain = !p.halting;
  const bool scene = p.scene;
  for (int x = 0; x < width; ++x) {
    const std::int32_t l = q.code[x];
    const float m = q.mean[x], v = q.variance[x], n = q.samples[x];
    const bool valid = l != kInvalid;
    const float r = select(valid, q.range[x], m);  // an invalid range never enters the sums
    const bool learn = l == kLearnt;
    const bool camera = l == kCamera;
    const bool carried = l == kCarried;
    // kCloserOnce and kCloserTwice are the last labels: one comparison keeps the loop
    // vectorised (GCC turns five equality tests into a scalar bit test).
    const bool normal = (l == kMatch) | (l == kNoise) | carried | (l >= kCloserOnce);
    const bool accepted = l == kAccepted;
    const bool receding = l == kReceding;
    const bool relearn = scene & valid & !learn & !camera;
    // Step 6: the learning rate the steps decided.
    const float default_rate = kYoung ? 1.0f / std::min(n + 1.0f, p.history) : p.inv_history;
    float a = select(normal, default_rate, 0.0f);
    a = select(accepted, accepted_factor * default_rate, a);
    a = select((l == kFarther) | receding, p.farther_rate, a);
    a = select(l == kMisclassified, p.fast_rate, a);
    a = select(relearn, p.scene_rate, a);
    a = select(camera, 1.0f, a);
    const bool noise = l == kNoise;
    const bool gain =
        ((normal & !carried & !noise) | (accepted & accepted_gain)) & !relearn;
    const float d = r - m;
    const float m2 = select(learn, r, m + a * d);
    const float v2 = select(learn, p.initial_var, v + select(gain, a, 0.0f) * (d * d - v));
    const float n2 = select(learn, 1.0f, std::min(n + select(a > 0.0f, 1.0f, 0.0f), p.history));
    q.mean[x] = m2;
    q.variance[x] = v2;
    q.samples[x] = n2;
    if constexpr (kScore) {
      // Step 7: the new range against the updated model.
      const float e = r - m2;
      const float deviation = std::max(-e, select(receding, 1.0f, k) * e);
      const float z = deviation / std::max(std::sqrt(v2), p.min_sigma_m);
      const float s = std::min(std::max((z - p.match_sigmas) * p.inv_scale, 0.0f), 1.0f);
      q.saliency[x] = select((accepted | receding) & !scene, s, 0.0f);
    } else {
      q.saliency[x] = 0.0f;
    }
  }
}

template <bool kScore>
FOVEA_ISA_INLINE void update_row(int width, UpdateRow q, KernelParams p) {
  for (int x = 0; x < width; ++x) q.code[x] = q.label[x];
  // Every label that learns at the default rate (kMatch, kNoise, kCarried, kAccepted) is above
  // kLearnt: one comparison, so the loop vectorises (GCC turns a test of the four labels into a
  // scalar bit test), and an int reduction (a bool one it does not vectorise).
  static_assert(kInvalid == 0 && kLearnt == 1 && kMatch > kLearnt && kNoise > kLearnt &&
                kCarried > kLearnt && kAccepted > kLearnt && kReceding > kLearnt &&
                kCloserOnce > kReceding && kCloserTwice == kCloserOnce + 1);
  // And a row without an accepted pixel has no saliency: it need not be scored.
  std::int32_t young = 0, accepted = 0;
  for (int x = 0; x < width; ++x) {
    const std::int32_t l = q.code[x];
    young |= static_cast<std::int32_t>((l > kLearnt) & (q.samples[x] + 1.0f < p.history));
    accepted |= static_cast<std::int32_t>((l == kAccepted) | (l == kReceding));
  }
  const bool score = kScore && accepted != 0;
  if (score && young != 0) {
    update_pixels<true, true>(width, q, p);
  } else if (score) {
    update_pixels<true, false>(width, q, p);
  } else if (young != 0) {
    update_pixels<false, true>(width, q, p);
  } else {
    update_pixels<false, false>(width, q, p);
  }
}

// Step 2's neighbourhood test input for one row of model pixels (search_neighbourhood): each
// pixel's predicted range and match band as classify_row computed them, recomputed from the
// model as classify left it. A pixel whose mean classify carried (valid, modelled, not
// explained: its label is neither kInvalid nor kCamera) holds its prediction already; any other
// still holds the mean the prediction came from. band < 0 where there is no model.
FOVEA_ISA_INLINE void predict_row(int width, PredictRow q, KernelParams p, MotionParams motion) {
  for (int x = 0; x < width; ++x) q.code[x] = q.label[x];
  const float ce = q.cos_el;
  const float sx = q.sin_el * motion.r02, sy = q.sin_el * motion.r12, sz = q.sin_el * motion.r22;
  for (int x = 0; x < width; ++x) {
    const std::int32_t l = q.code[x];
    const float m = q.mean[x];
    const bool modelled = q.samples[x] > 0.0f;
    const bool carried = modelled & (l != kInvalid) & (l != kCamera);
    const float predicted = predicted_range(m, ce, q.ray_x[x], q.ray_y[x], q.ray_z[x], sx, sy, sz,
                                            motion.tx, motion.ty, motion.tz);
    q.predicted[x] = select(carried, m, predicted);
    q.band[x] = select(modelled, p.tolerance_m + match_threshold(q.variance[x], p), -1.0f);
  }
}

// The row kernels as the background model calls them, compiled three times on x86-64 with
// GCC: for the project's SSE2 baseline and, by function attributes, for AVX2 (8 float lanes,
// three-operand encoding, blends) and AVX-512 F/VL/BW/DQ preferring 512-bit vectors (16 float
// lanes, 32 registers, so the classify loop's values no longer spill to the stack, and mask
// registers for its comparisons and selects). No FMA is enabled in any of them, so no product
// is fused into a sum: every operation rounds as in the baseline build (sqrt, division, min and
// max are correctly rounded IEEE operations in each), and the builds give bit-identical results
// (tests/attention/test_parity.cpp runs each against a scalar reference). The build is chosen
// per instance from BackgroundModelConfig::kernels and the CPU; the project-wide flags are
// unchanged and no intrinsics are used.
struct RowKernels {
  void (*classify_odometry)(int, const ClassifyRow&, const KernelParams&, const MotionParams&,
                            ClassifyCounts&);
  void (*classify_still)(int, const ClassifyRow&, const KernelParams&, const MotionParams&,
                         ClassifyCounts&);
  void (*update_scored)(int, const UpdateRow&, const KernelParams&);
  void (*update_unscored)(int, const UpdateRow&, const KernelParams&);
  void (*predict)(int, const PredictRow&, const KernelParams&, const MotionParams&);
  std::string_view name;
};

#define FOVEA_ROW_KERNELS(prefix, attributes)                                                      \
  attributes void prefix##_classify_odometry(int width, const ClassifyRow& q,                      \
                                             const KernelParams& p, const MotionParams& motion,    \
                                             ClassifyCounts& counts) {                             \
    classify_row<true>(width, q, p, motion, counts);                                               \
  }                                                                                                \
  attributes void prefix##_classify_still(int width, const ClassifyRow& q, const KernelParams& p,  \
                                          const MotionParams& motion, ClassifyCounts& counts) {    \
    classify_row<false>(width, q, p, motion, counts);                                              \
  }                                                                                                \
  attributes void prefix##_update_scored(int width, const UpdateRow& q, const KernelParams& p) {   \
    update_row<true>(width, q, p);                                                                 \
  }                                                                                                \
  attributes void prefix##_update_unscored(int width, const UpdateRow& q, const KernelParams& p) { \
    update_row<false>(width, q, p);                                                                \
  }                                                                                                \
  attributes void prefix##_predict(int width, const PredictRow& q, const KernelParams& p,          \
                                   const MotionParams& motion) {                                   \
    predict_row(width, q, p, motion);                                                              \
  }                                                                                                \
  constexpr RowKernels prefix##_kernels{prefix##_classify_odometry, prefix##_classify_still,       \
                                        prefix##_update_scored,     prefix##_update_unscored,      \
                                        prefix##_predict,           #prefix};

FOVEA_ROW_KERNELS(baseline, )
#if FOVEA_ISA_BUILDS
FOVEA_ROW_KERNELS(avx2, FOVEA_TARGET_AVX2)
FOVEA_ROW_KERNELS(avx512, FOVEA_TARGET_AVX512)
#endif
#undef FOVEA_ROW_KERNELS

// The build of the row kernels for this CPU: the widest it runs, at most `build`.
RowKernels row_kernels(KernelBuild build) {
#if FOVEA_ISA_BUILDS
  const bool up_to_avx512 = build == KernelBuild::widest || build == KernelBuild::avx512;
  const bool up_to_avx2 = up_to_avx512 || build == KernelBuild::avx2;
  if (up_to_avx512 && detail::cpu_runs_avx512()) return avx512_kernels;
  if (up_to_avx2 && detail::cpu_runs_avx2()) return avx2_kernels;
#else
  (void)build;
#endif
  return baseline_kernels;
}

class BackgroundAttentionImpl final : public BackgroundAttention {
 public:
  explicit BackgroundAttentionImpl(const BackgroundModelConfig& config)
      : config_(config), kernels_(row_kernels(config.kernels)) {
    config_.validate();
    stats_.kernels = kernels_.name;
  }

  std::string_view name() const override {
    return config_.motion_compensation ? "background-mc" : "background";
  }

  SaliencyMap process(const Frame& frame) override {
    SaliencyMap out;
    process_into(frame, out);
    return out;
  }

  void process_into(const Frame& frame, SaliencyMap& out) override;

  void reset() override {
    std::fill(model_.begin(), model_.end(), 0.0f);
    // The next frame swaps this plane in as its previous labels: nothing was accepted before.
    std::fill(label_.begin(), label_.end(), kInvalid);
    previous_pose_.reset();
  }

  BackgroundModelStats stats() const override { return stats_; }
  cv::Mat1f background_range_m() const override { return plane_copy(0, false); }
  cv::Mat1f background_sigma_m() const override { return plane_copy(1, true); }

 private:
  std::size_t pixels() const { return static_cast<std::size_t>(width_) * height_; }
  float* mean() { return model_.data(); }
  float* variance() { return model_.data() + pixels(); }
  float* samples() { return model_.data() + 2 * pixels(); }

  static bool well_formed(const Frame& frame);
  bool same_grid(const Frame& frame) const;
  void adopt_grid(const Frame& frame);
  std::optional<Pose> motion_since_previous(const Frame& frame);
  KernelParams kernel_params() const;
  template <bool kOdometry>
  void classify(const Frame& frame, const KernelParams& p, const MotionParams& motion,
                BackgroundFrameCounts& counts);
  SearchParams search_params(const Pose& motion) const;
  bool compensate(const Frame& frame, const Pose& motion, BackgroundFrameCounts& counts);
  int count_matches(const Frame& frame, const float* mean, const float* variance,
                    const float* samples) const;
  void search_neighbourhood(const Frame& frame, const KernelParams& p, const MotionParams& motion,
                            const SearchParams& s, BackgroundFrameCounts& counts);
  void predict_rows(int first, int last, const KernelParams& p, const MotionParams& motion);
  void match_edges(const Frame& frame, const KernelParams& p, BackgroundFrameCounts& counts);
  bool edge_match(int y, int x, float r, const KernelParams& p) const;
  void refresh_foreground_rows(Label foreground_label);
  int cut_slivers(const cv::Range& band);
  float pixel_width_m(int y, float range) const;
  bool wide_at_range(int y, int begin, int end, int component) const;
  bool small_at_range(int component) const;
  int explained_pixels(int y, int begin, int end) const;
  void size_at_range(int count, const cv::Range& band);
  int attach_slivers(const Frame& frame, const cv::Range& band);
  void filter_components(const Frame& frame, BackgroundFrameCounts& counts);
  void mark_sized(int count, const cv::Range& band);
  void accept_receding(const Frame& frame, BackgroundFrameCounts& counts);
  void hold_trends(const Frame& frame, const KernelParams& p, bool in_place,
                   BackgroundFrameCounts& counts);
  void fill_trend_holes(const KernelParams& p, BackgroundFrameCounts& counts);
  bool scene_motion_spread();
  bool sized(int component) const { return sized_[static_cast<std::size_t>(component)] != 0; }
  void update_and_score(const Frame& frame, const KernelParams& p, cv::Mat1f& saliency);
  cv::Mat1f plane_copy(int plane, bool square_root) const;

  BackgroundModelConfig config_;
  RowKernels kernels_;  // the row kernels' build for this CPU
  int width_ = 0;
  int height_ = 0;
  std::vector<double> row_elevation_rad_, col_azimuth_rad_;  // the grid the model lives on
  std::vector<float> row_cos_, row_sin_, col_cos_, col_sin_;
  std::vector<float> ray_x_, ray_y_, ray_z_;  // per column: R (cos az, sin az, 0), this frame
  std::vector<float> row_cols_per_rad_;       // per row: 1 / (column pitch cos el); 0: one column
  float rows_per_rad_ = 0.0f;                 // 1 / row pitch; 0: one row

  std::vector<float> model_;           // [mean | variance | samples], each width * height (see top)
  std::vector<Label> label_;           // this frame's decision per pixel
  std::vector<Label> previous_label_;  // the previous processed frame's (kInvalid after a reset)
  std::vector<float> predicted_, band_;      // step 2: model pixels' prediction and band (by row)
  std::vector<std::uint8_t> row_predicted_;  // per row: predicted_ and band_ hold this frame's
  std::vector<int> explained_;  // scratch pixel list: step 2's candidates the neighbourhood
                                // test explained; step 6's matches joining an approaching object
  std::vector<std::uint8_t> no_missing_;     // a row of zeros for frames without a missing mask
  std::vector<std::int32_t> row_ok_, row_code_;  // the kernels' 32-bit row scratch
  std::vector<std::uint8_t> row_moving_;  // per row: classify left foreground or farther there
  cv::Mat1b foreground_mask_;
  ComponentLabeller labeller_;                   // step 5: allocation-free labelling
  std::vector<ComponentStats> component_stats_;  // step 5: per component of the last labelling
  std::vector<Label> component_label_;
  std::vector<std::uint8_t> sized_;  // step 5: per component of the last labelling: not noise
  std::vector<float> component_near_;  // step 5: per component, its nearest range (metres)
  std::vector<int> component_explained_;  // step 5: per component, pixels edge_match explains
  const Frame* sizing_frame_ = nullptr;  // step 5: the frame whose sizes count in metres, if any
  std::vector<int> flood_;           // step 5: pixels to visit while attaching slivers
  std::vector<int> surface_id_;  // step 3, receding: per pixel, the farther surface it is in (0:
                                 // none; all 0 between frames)
  std::vector<int> surface_;     // step 3, receding: the pixels of the surface being grouped
  std::vector<int> scene_columns_;  // step 4, spread: per-column prefix sums (scene_motion_spread)
  bool full_turn_ = false;          // the columns make a full turn of azimuth (a 360 deg sweep)
  int first_foreground_row_ = -1;    // rows [first, last] hold every foreground pixel; -1: none
  int last_foreground_row_ = -1;

  std::optional<Pose> previous_pose_;
  BackgroundModelStats stats_;
  ModelWarp warp_;           // motion compensation (sized by adopt_grid when it is on)
  bool warp_ready_ = false;  // the grid can be warped
  int min_rows_ = 1;         // step 5's least run height on this frame (1: no test)
  int min_cols_ = 3;         // step 5's min_component_cols on this frame
};

bool BackgroundAttentionImpl::well_formed(const Frame& frame) {
  const cv::Size size = frame.range_m.size();
  if (frame.range_m.empty() || frame.valid.size() != size) return false;
  if (!frame.missing.empty() && frame.missing.size() != size) return false;
  if (frame.row_elevation_rad.size() != static_cast<std::size_t>(size.height) ||
      frame.col_azimuth_rad.size() != static_cast<std::size_t>(size.width)) {
    return false;
  }
  const auto finite = [](double a) { return std::isfinite(a); };
  return std::all_of(frame.row_elevation_rad.begin(), frame.row_elevation_rad.end(), finite) &&
         std::all_of(frame.col_azimuth_rad.begin(), frame.col_azimuth_rad.end(), finite);
}

bool BackgroundAttentionImpl::same_grid(const Frame& frame) const {
  if (frame.width() != width_ || frame.height() != height_) return false;
  const auto close = [](double a, double b) { return std::abs(a - b) <= kAngleTolerance; };
  return std::equal(row_elevation_rad_.begin(), row_elevation_rad_.end(),
                    frame.row_elevation_rad.begin(), close) &&
         std::equal(col_azimuth_rad_.begin(), col_azimuth_rad_.end(), frame.col_azimuth_rad.begin(),
                    close);
}

// A new grid (the first frame, or a size / angle change): allocates the model and scratch
// (the only allocations of the algorithm) and forgets everything learnt.
void BackgroundAttentionImpl::adopt_grid(const Frame& frame) {
  if (width_ != 0) ++stats_.model_resets;
  width_ = frame.width();
  height_ = frame.height();
  row_elevation_rad_ = frame.row_elevation_rad;
  col_azimuth_rad_ = frame.col_azimuth_rad;
  const auto h = static_cast<std::size_t>(height_);
  const auto w = static_cast<std::size_t>(width_);
  // Step 5's buffers, for the most components an 8-connected mask of this size can hold
  // (every other pixel of every other row), so that no frame makes them grow.
  labeller_.reserve(height_, width_);
  const std::size_t most_components = ((h + 1) / 2) * ((w + 1) / 2) + 1;
  component_stats_.reserve(most_components);
  sized_.reserve(most_components);
  component_near_.reserve(most_components);
  component_explained_.reserve(most_components);
  row_cos_.resize(h);
  row_sin_.resize(h);
  for (std::size_t i = 0; i < h; ++i) {
    row_cos_[i] = static_cast<float>(std::cos(row_elevation_rad_[i]));
    row_sin_[i] = static_cast<float>(std::sin(row_elevation_rad_[i]));
  }
  col_cos_.resize(w);
  col_sin_.resize(w);
  for (std::size_t j = 0; j < w; ++j) {
    col_cos_[j] = static_cast<float>(std::cos(col_azimuth_rad_[j]));
    col_sin_[j] = static_cast<float>(std::sin(col_azimuth_rad_[j]));
  }
  ray_x_.assign(w, 0.0f);
  ray_y_.assign(w, 0.0f);
  ray_z_.assign(w, 0.0f);
  // The grid's mean pitch, signed (columns per radian of azimuth, rows per radian of
  // elevation: negative on the usual grids, whose azimuth and elevation decrease with the
  // index). Uniform frames are evenly spaced in both axes.
  const double col_pitch_rad =
      w > 1 ? (col_azimuth_rad_.back() - col_azimuth_rad_.front()) / (w - 1.0) : 0.0;
  const double row_pitch_rad =
      h > 1 ? (row_elevation_rad_.back() - row_elevation_rad_.front()) / (h - 1.0) : 0.0;
  row_cols_per_rad_.resize(h);
  for (std::size_t i = 0; i < h; ++i) {
    const double across = col_pitch_rad * std::cos(row_elevation_rad_[i]);
    row_cols_per_rad_[i] = across != 0.0 ? static_cast<float>(1.0 / across) : 0.0f;
  }
  rows_per_rad_ = row_pitch_rad != 0.0 ? static_cast<float>(1.0 / row_pitch_rad) : 0.0f;
  const double col_step = std::abs(col_pitch_rad);
  full_turn_ =
      w > 1 && static_cast<double>(w) * col_step >= 2.0 * std::numbers::pi - 0.5 * col_step;
  no_missing_.assign(w, 0);
  row_ok_.assign(w, 0);
  row_moving_.assign(h, 0);
  row_code_.assign(w, 0);
  model_.assign(3 * pixels(), 0.0f);
  label_.assign(pixels(), kInvalid);
  previous_label_.assign(pixels(), kInvalid);
  predicted_.assign(pixels(), 0.0f);
  band_.assign(pixels(), -1.0f);
  row_predicted_.assign(h, 0);
  explained_.clear();
  explained_.reserve(pixels());
  foreground_mask_.create(height_, width_);
  // At most one 8-connected component per 2 x 2 block, plus the background label.
  component_label_.reserve((h + 1) / 2 * ((w + 1) / 2) + 1);
  flood_.reserve(pixels());
  surface_id_.assign(pixels(), 0);
  surface_.clear();
  surface_.reserve(pixels());
  scene_columns_.assign(4 * w + 2, 0);
  previous_pose_.reset();
  warp_ready_ = false;
  if (config_.motion_compensation) {
    try {
      warp_.set_grid(row_elevation_rad_, col_azimuth_rad_);
      warp_ready_ = true;
    } catch (const std::invalid_argument&) {
      // Not strictly monotonic angles: no warp on this grid (counted per frame).
    }
  }
}

// Step 2's input: the sensor's motion since the previous processed frame, current_from_previous
// = current^-1 * previous (both world_from_sensor). Invalid poses count as no odometry, and
// the frame after one has no previous pose.
std::optional<Pose> BackgroundAttentionImpl::motion_since_previous(const Frame& frame) {
  std::optional<Pose> current;
  if (frame.odometry) {
    if (is_valid_pose(frame.odometry->world_from_sensor)) {
      current = frame.odometry->world_from_sensor;
    } else {
      ++stats_.invalid_odometry_frames;
    }
  }
  std::optional<Pose> motion;
  if (current && previous_pose_) motion = current->inverse() * *previous_pose_;
  previous_pose_ = current;
  return motion;
}

KernelParams BackgroundAttentionImpl::kernel_params() const {
  const BackgroundModelConfig& c = config_;
  KernelParams p;
  p.match_sigmas = static_cast<float>(c.match_sigmas);
  p.min_sigma_m = static_cast<float>(c.min_sigma_m);
  p.initial_var = static_cast<float>(c.initial_sigma_m * c.initial_sigma_m);
  p.history = static_cast<float>(c.history_frames);
  p.inv_history = 1.0f / p.history;
  p.inv_scale = static_cast<float>(1.0 / c.saliency_scale_sigmas);
  p.tolerance_m = static_cast<float>(c.odometry_tolerance_m);
  p.farther_rate = static_cast<float>(kFartherRate);
  p.fast_rate = static_cast<float>(kFastRelearnRate);
  p.scene_rate = static_cast<float>(kSceneRelearnRate);
  p.halting = c.heuristics;
  p.two_sided = !p.halting;
  p.components = c.heuristics;
  p.carry_noise_m = static_cast<float>(0.1 * c.min_sigma_m);
  return p;
}

// Steps 1-3 for every pixel, one row at a time; writes the pixel's Label and the foreground
// mask of step 5. A pixel is valid when frame.valid != 0, it is not missing, and its range is
// finite and > 0; anything else is kInvalid and leaves the model alone.
//
// Step 1 (paper: "per-pixel differencing of range measurements, and comparison with the
// underlying statistical distribution"): a valid pixel with a model is a candidate when
// |r - mean| > match_sigmas * sigma, sigma = max(sqrt(variance), min_sigma_m). A valid pixel
// without a model (never valid before) is learnt, not a candidate.
//
// Step 2 (paper: "disregarding motion estimates being close to the speed suggested by the
// odometry, and instantly relearn the background"): the model's background point in the
// previous sensor frame is p = mean * ray, ray = (ce ca, ce sa, se) for the row's elevation
// (ce, se) and the column's azimuth (ca, sa). In the current frame it is p' = R p + t
// (current_from_previous), its predicted range |p'|; R ray = ce R (ca, sa, 0) + se R e_z, the
// first term tabled per column for the frame. A candidate with |r - |p'|| < odometry_tolerance_m
// + match_sigmas * sigma is camera motion. This per-pixel approximation keeps the point on its
// old ray instead of re-projecting it into the new image (a later improvement). |p'| and its
// band are also written, for every pixel with a model (valid this frame or not), into the
// planes search_neighbourhood reads (the same test against neighbours).
// Beyond the paper's text, every valid pixel with a model
// that the odometry does not explain has its mean replaced by |p'| before step 6 learns, so the
// model moves with the sensor: camera motion smaller than the match band (a slow sensor, or a
// young model with its wide initial sigma) no longer piles up as lag, and the background kept
// behind a halted foreground object follows the sensor too (otherwise the object leaves a
// trail of "closer" pixels behind it). Candidates are still found against the uncarried mean
// (steps 1 and 3 as in the paper). Where the carry moved a match's mean by more than
// min_sigma_m / 10 the frame teaches the mean only (kCarried): the residual then holds the
// approximation's own error (at the field's edges up to the motion itself: a forward move t
// leaves t (1 / cos - cos) of the off-axis angle), and feeding a drift into the variance runs
// away (each sawtooth of lag up to 3 sigma raises sigma). Measured without the carry: 40
// frames at 0.1 m per frame from a fresh model left sigma 0.9 m at the centre and 1.9 m in the
// corners; with it sigma stays at its initial 0.1 m until the sensor stops. With identity
// motion |p'| = mean to float rounding (relative 1e-7), so a still sensor learns as before.
// Invalid pixels are not carried (they are not touched at all).
//
// Step 3 (paper: closer "can be expected to be foreground objects", farther "suggest actual
// change in background"): the remaining candidates split by the sign of r - mean. With
// closer/farther off, or without heuristics, every candidate is foreground.
template <bool kOdometry>
void BackgroundAttentionImpl::classify(const Frame& frame, const KernelParams& p,
                                       const MotionParams& motion, BackgroundFrameCounts& counts) {
  const bool has_missing = !frame.missing.empty();
  ClassifyCounts c;
  first_foreground_row_ = -1;
  last_foreground_row_ = -1;
  for (int y = 0; y < height_; ++y) {
    const std::size_t o = static_cast<std::size_t>(y) * width_;
    const ClassifyRow row{frame.range_m.ptr<float>(y),
                          frame.valid.ptr<std::uint8_t>(y),
                          has_missing ? frame.missing.ptr<std::uint8_t>(y) : no_missing_.data(),
                          mean() + o,
                          variance() + o,
                          samples() + o,
                          ray_x_.data(),
                          ray_y_.data(),
                          ray_z_.data(),
                          label_.data() + o,
                          foreground_mask_.ptr<std::uint8_t>(y),
                          row_ok_.data(),
                          row_code_.data(),
                          row_cos_[static_cast<std::size_t>(y)],
                          row_sin_[static_cast<std::size_t>(y)]};
    const int before = c.foreground, before_moving = c.foreground + c.farther;
    if constexpr (kOdometry) {
      kernels_.classify_odometry(width_, row, p, motion, c);
    } else {
      kernels_.classify_still(width_, row, p, motion, c);
    }
    if (c.foreground > before) {
      if (first_foreground_row_ < 0) first_foreground_row_ = y;
      last_foreground_row_ = y;
    }
    row_moving_[static_cast<std::size_t>(y)] = c.foreground + c.farther > before_moving;
  }
  counts.valid = c.valid;
  counts.learnt = c.learnt;
  counts.candidates = c.candidates;
  counts.camera_motion = c.camera;
  counts.foreground = c.foreground;
  counts.farther = c.farther;
  if (!p.components) counts.accepted = c.foreground;
}

// Step 2's neighbourhood window from current_from_previous: its rotation vector and
// translation in float, with the grid's pitch and the caps.
SearchParams BackgroundAttentionImpl::search_params(const Pose& motion) const {
  const Eigen::AngleAxisd rotation(motion.linear());
  const Eigen::Vector3d w = rotation.angle() * rotation.axis();
  const Eigen::Vector3d t = motion.translation();
  SearchParams s;
  s.wx = static_cast<float>(w.x());
  s.wy = static_cast<float>(w.y());
  s.wz = static_cast<float>(w.z());
  s.tx = static_cast<float>(t.x());
  s.ty = static_cast<float>(t.y());
  s.tz = static_cast<float>(t.z());
  s.rows_per_rad = rows_per_rad_;
  s.max_cols = kSearchMaxCols;
  s.max_rows = kSearchMaxRows;
  return s;
}

// Half-size of the window for a displacement of `pixels` (>= 0): rounded up, since an edge
// that moves by any fraction of a pixel may cross into the next one, and capped. Below a
// thousandth of a pixel (a still pose's float rounding) it is none. NaN gives the cap.
inline int window_half_size(float pixels, int cap) noexcept {
  if (pixels < 1e-3f) return 0;
  return pixels < static_cast<float>(cap) ? static_cast<int>(std::ceil(pixels)) : cap;
}

// The window's extent along one axis, as offsets [lo, hi] (lo <= 0 <= hi) from the candidate,
// for a signed displacement of `shift` pixels (the content moved by +shift, so it came from
// -shift). Directed: from the source -shift to the pixel itself, not beyond it (a moving
// object's own advancing edge is not explained by its pixels already in the model).
inline void window_extent(float shift, int cap, int& lo, int& hi) noexcept {
  const int reach = window_half_size(std::fabs(shift), cap);
  lo = shift < 0.0f ? 0 : -reach;
  hi = shift > 0.0f ? 0 : reach;
}

// Fills predicted_ and band_ for rows [first, last] not yet filled in this search (predict_row:
// what classify computed for each model pixel).
void BackgroundAttentionImpl::predict_rows(int first, int last, const KernelParams& p,
                                           const MotionParams& motion) {
  for (int y = first; y <= last; ++y) {
    std::uint8_t& done = row_predicted_[static_cast<std::size_t>(y)];
    if (done) continue;
    done = 1;
    const std::size_t o = static_cast<std::size_t>(y) * width_;
    const PredictRow row{mean() + o,
                         variance() + o,
                         samples() + o,
                         label_.data() + o,
                         ray_x_.data(),
                         ray_y_.data(),
                         ray_z_.data(),
                         predicted_.data() + o,
                         band_.data() + o,
                         row_code_.data(),
                         row_cos_[static_cast<std::size_t>(y)],
                         row_sin_[static_cast<std::size_t>(y)]};
    kernels_.predict(width_, row, p, motion);
  }
}

// Step 2's neighbourhood test (beyond the paper's per-pixel test, in its
// spirit: still each pixel against model pixels, nothing re-projected). Under rotation and
// translation the image slides, so near a depth edge a pixel may now see the surface that its
// neighbour's model holds: the per-pixel test compares it with the wrong surface, calls it
// "closer", halts learning there (step 3), and frame after frame the region grows. So a
// candidate the per-pixel test left unexplained is camera motion when |r - predicted_k| <
// band_k for ANY model pixel k in a window around it, predicted_k and band_k being what
// classify computed for pixel k (its model point moved by the odometry, and
// odometry_tolerance_m + match_sigmas * sigma_k; recomputed by predict_row for the rows the
// windows reach, bit-identical). Such a pixel is labelled like any camera
// motion (relearnt at once, mean := r). Candidates (closer or farther) are searched, except,
// those accepted as a moving object on the previous frame.
//
// The window. For a point at range rho seen along the unit ray d of the candidate, the motion
// (rotation vector w, translation t: p' = R p + t) moves its direction, to first order, by
// w x d + t_perp / rho. Along the unit vectors of increasing azimuth e_az = (-sin az, cos az,
// 0) and elevation e_el = (-sin el cos az, -sin el sin az, cos el) (d, e_az, e_el right-
// handed, so (w x d).e_az = w.e_el and (w x d).e_el = -w.e_az) that is
//   horizontal = w.e_el + t.e_az / rho,    vertical = t.e_el / rho - w.e_az   (radians),
// i.e. a shift of horizontal / (column pitch cos el) columns and vertical / row pitch rows, the
// pitches signed as the grid's angles run (on the usual grids azimuth and elevation decrease
// with the index). rho is the nearer of the observed range and the model's (carried) mean: the
// surface whose edge moved is the near one (an edge that moved in is observed, one that moved
// away is in the model). Each reach is rounded up and capped (window_half_size); the directed
// window spans from the pixel to where its content came from (minus the shift), the symmetric
// one +-the reach. With no motion the reach is 0 and the window is the pixel itself, which
// already failed, so a still sensor is unchanged.
//
// Cost: only candidates are searched, at most (cols + 1)(rows + 1) comparisons each directed,
// (2 cols + 1)(2 rows + 1) symmetric, plus predict_row once per row a window reaches (none on
// a still sensor, where every window is the pixel itself); nothing is allocated. The pixels it
// explains are relabelled after the search, so every prediction sees classify's labels.
void BackgroundAttentionImpl::search_neighbourhood(const Frame& frame, const KernelParams& p,
                                                   const MotionParams& motion,
                                                   const SearchParams& s,
                                                   BackgroundFrameCounts& counts) {
  const Label foreground_label = p.components ? kForeground : kAccepted;
  const float* predicted = predicted_.data();
  const float* band = band_.data();
  std::fill(row_predicted_.begin(), row_predicted_.end(), 0);
  explained_.clear();  // relabelled after the search: predict_row reads classify's labels
  int explained_foreground = 0, explained_farther = 0;
  for (int y = 0; y < height_; ++y) {
    if (!row_moving_[static_cast<std::size_t>(y)]) continue;  // no candidate left in the row
    const std::size_t o = static_cast<std::size_t>(y) * width_;
    const float* range = frame.range_m.ptr<float>(y);
    const float* mean_row = mean() + o;
    Label* label = label_.data() + o;
    const Label* previous = previous_label_.data() + o;
    std::uint8_t* mask = foreground_mask_.ptr<std::uint8_t>(y);
    const float ce = row_cos_[static_cast<std::size_t>(y)];
    const float se = row_sin_[static_cast<std::size_t>(y)];
    const float cols_per_rad = row_cols_per_rad_[static_cast<std::size_t>(y)];
    for (int x = detail::next_either(label, 0, width_, foreground_label, kFarther); x < width_;
         x = detail::next_either(label, x + 1, width_, foreground_label, kFarther)) {
      const bool foreground = label[x] == foreground_label;
      if (previous[x] == kAccepted) continue;
      const float r = range[x];
      const float rho = std::min(r, mean_row[x]);
      const float ca = col_cos_[static_cast<std::size_t>(x)];
      const float sa = col_sin_[static_cast<std::size_t>(x)];
      const float w_az = -s.wx * sa + s.wy * ca;
      const float w_el = -s.wx * se * ca - s.wy * se * sa + s.wz * ce;
      const float t_az = -s.tx * sa + s.ty * ca;
      const float t_el = -s.tx * se * ca - s.ty * se * sa + s.tz * ce;
      const float horizontal = w_el + t_az / rho;
      const float vertical = t_el / rho - w_az;
      int c_lo, c_hi, r_lo, r_hi;
      window_extent(horizontal * cols_per_rad, s.max_cols, c_lo, c_hi);
      window_extent(vertical * s.rows_per_rad, s.max_rows, r_lo, r_hi);
      counts.search_cols = std::max(counts.search_cols, std::max(-c_lo, c_hi));
      counts.search_rows = std::max(counts.search_rows, std::max(-r_lo, r_hi));
      // The pixel alone already failed its own test in classify.
      if (c_lo == 0 && c_hi == 0 && r_lo == 0 && r_hi == 0) continue;
      const int y0 = std::max(0, y + r_lo), y1 = std::min(height_ - 1, y + r_hi);
      const int x0 = std::max(0, x + c_lo), x1 = std::min(width_ - 1, x + c_hi);
      predict_rows(y0, y1, p, motion);
      bool match = false;
      for (int yy = y0; yy <= y1; ++yy) {
        const std::size_t k = static_cast<std::size_t>(yy) * width_;
        for (int xx = x0; xx <= x1; ++xx) {
          match |= std::fabs(r - predicted[k + xx]) < band[k + xx];
        }
      }
      if (!match) continue;
      explained_.push_back(static_cast<int>(o) + x);
      mask[x] = 0;
      explained_foreground += foreground;
      explained_farther += !foreground;
    }
  }
  for (const int i : explained_) label_[static_cast<std::size_t>(i)] = kCamera;
  const int explained = explained_foreground + explained_farther;
  counts.camera_motion += explained;
  counts.neighbourhood = explained;
  counts.foreground -= explained_foreground;
  counts.farther -= explained_farther;
  if (!p.components) counts.accepted = counts.foreground;
  if (explained_foreground > 0) refresh_foreground_rows(foreground_label);
}

// The band of rows holding foreground, after a test took foreground pixels out of it.
void BackgroundAttentionImpl::refresh_foreground_rows(Label foreground_label) {
  const int first = first_foreground_row_, last = last_foreground_row_;
  first_foreground_row_ = -1;
  last_foreground_row_ = -1;
  for (int y = first; y <= last; ++y) {
    const Label* label = label_.data() + static_cast<std::size_t>(y) * width_;
    if (std::find(label, label + width_, foreground_label) == label + width_) continue;
    if (first_foreground_row_ < 0) first_foreground_row_ = y;
    last_foreground_row_ = y;
  }
}

// Step 2's edge match (beyond the paper; motion compensation on a still sensor's frames, so
// that "background" and every moving-sensor frame are unchanged). Mount vibration the odometry
// does not report turns the sensor by a few tenths of a degree from line to line, so every
// depth edge moves by a pixel or two and the pixels beside it see the surface across the edge:
// against their own model "closer" (halted, then accepted as an object) or "farther" (relearnt
// towards the far surface, so the near one is "closer" again a frame later). A candidate is
// background when its range matches (|r - mean_k| < odometry_tolerance_m + match_sigmas
// sigma_k, as step 2 explains a pixel by its own model) the model of a pixel k in its row
// within kEdgeMatchCols columns. Pitch moves horizontal edges across a row boundary: a candidate
// also matches the models of the rows above and below (within those columns: pitch and roll)
// when no candidate of its own side (closer or farther) is directly above or below it, and it
// was neither matched nor accepted on the previous frame. Isolated: an object's foot and the
// floor a row nearer, or an arm beside its base, have candidates of their side above them; a
// one-row shelf shifted by a row leaves a closer row over a farther one, which both match.
// Not twice: a surface that moved by a row and stays (an object learnt at rest that starts to
// move) is an object on the next frame.
// Its model is held (rate 0): it saw a neighbour's surface, not its own, so it neither halts as
// an object nor relearns towards the other surface; each pixel's model keeps the surface it
// sees when the mount is at rest (learning at the default rate instead blends the two surfaces
// of an edge into a mean that matches neither).
//
// The object's own pixels. A moving object's pixels may match a neighbour's model where part
// of it was learnt into the model (where it passes at the background's range, a pixel first
// valid on the object, the sensor's first frames). So a closer candidate that matches stays a
// candidate when the same window (its row, kEdgeMatchCols columns, and the rows above and
// below) holds a pixel accepted on the previous frame that is an unmatched closer candidate
// now: the core of a tracked object keeps its edges. A sliver along a depth edge has no such
// core, so its matching pixels go however long it was accepted.
//
// Cost: only candidates are tested, 2 kEdgeMatchCols + 1 comparisons each (3 times that when
// tested across rows), and the matched closer ones 3 (2 kEdgeMatchCols + 1) more for the core;
// nothing is allocated.
bool BackgroundAttentionImpl::edge_match(int y, int x, float r, const KernelParams& p) const {
  const std::size_t o = static_cast<std::size_t>(y) * width_;
  const float* m = model_.data() + o;
  const float* v = m + pixels();
  const float* n = m + 2 * pixels();
  bool match = false;
  for (int xx = std::max(0, x - kEdgeMatchCols); xx <= std::min(width_ - 1, x + kEdgeMatchCols);
       ++xx) {
    match |= (n[xx] > 0.0f) & (std::fabs(r - m[xx]) < p.tolerance_m + match_threshold(v[xx], p));
  }
  return match;
}

void BackgroundAttentionImpl::match_edges(const Frame& frame, const KernelParams& p,
                                          BackgroundFrameCounts& counts) {
  const Label foreground_label = p.components ? kForeground : kAccepted;
  const auto window = [&](int y, int x, auto&& visit) {
    const int y0 = std::max(0, y - 1), y1 = std::min(height_ - 1, y + 1);
    const int x0 = std::max(0, x - kEdgeMatchCols), x1 = std::min(width_ - 1, x + kEdgeMatchCols);
    bool any = false;
    for (int yy = y0; yy <= y1; ++yy) {
      const std::size_t k = static_cast<std::size_t>(yy) * width_;
      for (int xx = x0; xx <= x1; ++xx) any |= visit(k + static_cast<std::size_t>(xx));
    }
    return any;
  };
  // Matching: kEdgeMatch marks the matched candidates; closer ones stay in the mask for now, so
  // that the core test below sees every candidate as this frame's classification left it.
  // A candidate of the same side (closer: in the mask; farther: labelled so, or matched and out
  // of the mask) at row yy, column x.
  const auto same_side = [&](int yy, int x, bool closer) {
    const bool in_mask = foreground_mask_.ptr<std::uint8_t>(yy)[x] != 0;
    const Label l = label_[static_cast<std::size_t>(yy) * width_ + static_cast<std::size_t>(x)];
    return closer ? in_mask : (l == kFarther) | ((l == kEdgeMatch) & !in_mask);
  };
  int matched_farther = 0;
  for (int y = 0; y < height_; ++y) {
    if (!row_moving_[static_cast<std::size_t>(y)]) continue;
    const std::size_t o = static_cast<std::size_t>(y) * width_;
    const float* range = frame.range_m.ptr<float>(y);
    Label* label = label_.data() + o;
    for (int x = detail::next_either(label, 0, width_, foreground_label, kFarther); x < width_;
         x = detail::next_either(label, x + 1, width_, foreground_label, kFarther)) {
      bool match = edge_match(y, x, range[x], p);
      // Across a row boundary (pitch): a candidate with no candidate of its own side directly
      // above or below it, neither matched nor accepted on the previous frame, against the
      // models of the rows above and below.
      const Label before = previous_label_[o + static_cast<std::size_t>(x)];
      if (!match && before != kEdgeMatch && before != kAccepted) {
        const bool closer = label[x] != kFarther;
        const bool above = y > 0, below = y + 1 < height_;
        const bool isolated =
            !(above && same_side(y - 1, x, closer)) && !(below && same_side(y + 1, x, closer));
        match = isolated && ((above && edge_match(y - 1, x, range[x], p)) ||
                             (below && edge_match(y + 1, x, range[x], p)));
      }
      if (!match) continue;
      matched_farther += label[x] == kFarther;
      label[x] = kEdgeMatch;
    }
  }
  // The object's core keeps its matched closer candidates (collected first, so that a kept
  // pixel does not keep its own neighbours in turn).
  explained_.clear();
  for (int y = 0; y < height_; ++y) {
    if (!row_moving_[static_cast<std::size_t>(y)]) continue;
    const std::size_t o = static_cast<std::size_t>(y) * width_;
    const Label* label = label_.data() + o;
    const std::uint8_t* mask = foreground_mask_.ptr<std::uint8_t>(y);
    for (int x = detail::next_either(label, 0, width_, kEdgeMatch, kEdgeMatch); x < width_;
         x = detail::next_either(label, x + 1, width_, kEdgeMatch, kEdgeMatch)) {
      if (mask[x] == 0) continue;  // a farther candidate: not in the mask, never kept
      const bool core = window(y, x, [&](std::size_t k) {
        return (previous_label_[k] == kAccepted) & (label_[k] == foreground_label);
      });
      if (core) explained_.push_back(static_cast<int>(o) + x);
    }
  }
  for (const int i : explained_) label_[static_cast<std::size_t>(i)] = foreground_label;
  // The rest are background: out of the mask, their models held.
  int matched_closer = 0;
  for (int y = 0; y < height_; ++y) {
    if (!row_moving_[static_cast<std::size_t>(y)]) continue;
    const Label* label = label_.data() + static_cast<std::size_t>(y) * width_;
    std::uint8_t* mask = foreground_mask_.ptr<std::uint8_t>(y);
    for (int x = detail::next_either(label, 0, width_, kEdgeMatch, kEdgeMatch); x < width_;
         x = detail::next_either(label, x + 1, width_, kEdgeMatch, kEdgeMatch)) {
      matched_closer += mask[x] != 0;
      mask[x] = 0;
    }
  }
  counts.edge_matches = matched_closer + matched_farther;
  counts.foreground -= matched_closer;
  counts.farther -= matched_farther;
  if (!p.components) counts.accepted = counts.foreground;
  if (matched_closer > 0) refresh_foreground_rows(foreground_label);
}

// Step 5's shape test for slivers (min_component_cols; on warped frames kWarpedMinCols and kWarpedMinRows), on the band of
// rows holding foreground: a foreground pixel on no horizontal run of at least
// min_component_cols foreground pixels, or (then, on what is left) on no vertical run of at
// least the least run height, is a depth-edge sliver: taken out of the mask and labelled
// misclassified. This is the opening of the mask by a line of that length, written as a run
// scan (exact for any length, where OpenCV's morphologyEx anchors an even-length line off
// centre, and no scratch image). The horizontal runs are the labeller's runs of the size
// labelling (filter_components), less those of noise components (already out of the mask).
// Returns the number of pixels cut.
int BackgroundAttentionImpl::cut_slivers(const cv::Range& band) {
  const int min_cols = min_cols_;
  const int min_rows = min_rows_;
  int cut = 0;
  const auto cut_run = [&](std::uint8_t* m, Label* l, int length, std::ptrdiff_t stride) {
    for (int k = 0; k < length; ++k) {
      m[k * stride] = 0;
      l[k * stride] = kSliver;
    }
    cut += length;
  };
  if (min_cols > 1) {
    for (const ComponentRun& run : labeller_.runs()) {
      const int length = run.end - run.begin;
      if (length >= min_cols || !sized(run.component)) continue;
      const int y = band.start + run.row;
      if (wide_at_range(y, run.begin, run.end, run.component)) continue;
      cut_run(foreground_mask_.ptr<std::uint8_t>(y) + run.begin,
              label_.data() + static_cast<std::size_t>(y) * width_ + run.begin, length, 1);
    }
  }
  if (min_rows > 1) {
    const std::ptrdiff_t stride = width_;
    for (int x = 0; x < width_; ++x) {
      for (int y = band.start; y < band.end;) {
        if (foreground_mask_(y, x) == 0) {
          ++y;
          continue;
        }
        const int start = y;
        while (y < band.end && foreground_mask_(y, x) != 0) ++y;
        if (y - start < min_rows) {
          cut_run(foreground_mask_.ptr<std::uint8_t>(start) + x,
                  label_.data() + static_cast<std::size_t>(start) * width_ + x, y - start, stride);
        }
      }
    }
  }
  return cut;
}

// Step 5's size test for the last labelling (`count` labels): sized_[c] when component c has
// min_component_pixels.
void BackgroundAttentionImpl::mark_sized(int count, const cv::Range& band) {
  sized_.assign(static_cast<std::size_t>(std::max(count, 1)), 0);  // capacity reserved
  const int min_pixels = config_.min_component_pixels;
  for (int c = 1; c < count; ++c) {
    sized_[static_cast<std::size_t>(c)] =
        component_stats_[static_cast<std::size_t>(c)].area >= min_pixels;
  }
  if (sizing_frame_ != nullptr) size_at_range(count, band);
}

// The width of one column of row y at `range`, metres.
float BackgroundAttentionImpl::pixel_width_m(int y, float range) const {
  const float cols_per_rad = std::fabs(row_cols_per_rad_[static_cast<std::size_t>(y)]);
  return cols_per_rad != 0.0f ? range / cols_per_rad : 0.0f;
}

// Step 5 on warped frames: whether the run [begin, end) of row y, too short in pixels, is
// kMinObjectWidthM wide at its nearest range (small distant objects; see kMinObjectWidthM).
bool BackgroundAttentionImpl::wide_at_range(int y, int begin, int end, int component) const {
  if (sizing_frame_ == nullptr || end - begin < kMinFarCols) return false;
  if (!small_at_range(component)) return false;
  const float* r = sizing_frame_->range_m.ptr<float>(y);
  const float nearest = *std::min_element(r + begin, r + end);
  if (static_cast<double>(pixel_width_m(y, nearest)) * (end - begin) < kMinObjectWidthM) {
    return false;
  }
  return 2 * explained_pixels(y, begin, end) < end - begin;
}

// Whether component c of the last labelling is at most kMaxSmallObjectM tall at its nearest
// range (size_at_range's component_near_).
bool BackgroundAttentionImpl::small_at_range(int c) const {
  const auto k = static_cast<std::size_t>(c);
  const float row_height_rad = rows_per_rad_ != 0.0f ? 1.0f / std::fabs(rows_per_rad_) : 0.0f;
  return static_cast<double>(component_near_[k] * row_height_rad) * component_stats_[k].height <=
         kMaxSmallObjectM;
}

// How many pixels of the run [begin, end) of row y the model beside them explains (edge_match
// with this frame's ranges).
int BackgroundAttentionImpl::explained_pixels(int y, int begin, int end) const {
  const KernelParams p = kernel_params();
  const float* r = sizing_frame_->range_m.ptr<float>(y);
  int explained = 0;
  for (int x = begin; x < end; ++x) explained += edge_match(y, x, r[x], p) ? 1 : 0;
  return explained;
}

// Step 5 on warped frames: a component below min_component_pixels is sized when its pixels,
// at its nearest range, cover kMinObjectAreaM2 (and number at least kMinFarPixels).
void BackgroundAttentionImpl::size_at_range(int count, const cv::Range& band) {
  component_near_.assign(static_cast<std::size_t>(std::max(count, 1)), kMaxRange);
  component_explained_.assign(static_cast<std::size_t>(std::max(count, 1)), 0);
  for (const ComponentRun& run : labeller_.runs()) {
    const auto c = static_cast<std::size_t>(run.component);
    const float* r = sizing_frame_->range_m.ptr<float>(band.start + run.row);
    component_near_[c] = std::min(component_near_[c], *std::min_element(r + run.begin, r + run.end));
    if (sized_[c] != 0 || component_stats_[c].area < kMinFarPixels) continue;
    component_explained_[c] += explained_pixels(band.start + run.row, run.begin, run.end);
  }
  const float row_height_rad = rows_per_rad_ != 0.0f ? 1.0f / std::fabs(rows_per_rad_) : 0.0f;
  for (int c = 1; c < count; ++c) {
    const auto k = static_cast<std::size_t>(c);
    const ComponentStats& s = component_stats_[k];
    if (sized_[k] != 0 || s.area < kMinFarPixels) continue;
    const float r = component_near_[k];
    const double pixel_m2 = static_cast<double>(pixel_width_m(s.top + band.start, r)) *
                            static_cast<double>(r * row_height_rad);
    sized_[k] = pixel_m2 * s.area >= kMinObjectAreaM2 && 2 * component_explained_[k] < s.area &&
                small_at_range(c);
  }
}

// Step 5 (paper: "We remove these artifacts by filtering connected components by size and
// shape. These pixels are marked for fast relearning"): 8-connected components of the
// foreground mask. Size first: fewer than min_component_pixels is noise (not salient; default
// rate for the mean, not the variance: a deviation beyond the match band is not range noise). Then shape: cut_slivers
// takes the pixels of runs too narrow (or too short) out of the rest, and the components are
// labelled again (a remnant below min_component_pixels is noise too). More than
// kMaxComponentShare of the image, or fill = area / bounding-box area below kMinFill (the
// diagonal slivers a moving depth edge leaves): misclassified (kFastRelearnRate, not salient).
// The rest are accepted: salient, learning as step 3 decided (halted when closer/farther is on).
// Last, slivers hanging on an accepted component join it (attach_slivers).
// Labelling: ComponentLabeller (components.hpp), which gives cv::connectedComponentsWithStats'
// answer (tests/attention/test_components.cpp) without its per-call scratch allocations. Its
// runs are walked instead of a label image: the mask's nonzero pixels are exactly the pixels
// labelled kForeground (classify and search_neighbourhood keep the two in step, and every
// relabelling below takes the pixel out of the mask), so a run is a run of kForeground pixels.
void BackgroundAttentionImpl::filter_components(const Frame& frame, BackgroundFrameCounts& counts) {
  // Only the band of rows holding foreground is labelled (area, bounding box and fill do not
  // change); the band's mask is a view into the preallocated one, so nothing reallocates.
  const cv::Range band(first_foreground_row_, last_foreground_row_ + 1);
  cv::Mat1b mask = foreground_mask_.rowRange(band);
  // Sizes also count in metres on warped frames (small distant objects, kMinObjectAreaM2).
  sizing_frame_ = counts.warped ? &frame : nullptr;
  const auto fill_run = [&](const ComponentRun& run, Label l) {
    const std::size_t o = static_cast<std::size_t>(band.start + run.row) * width_;
    std::fill(label_.begin() + static_cast<std::ptrdiff_t>(o + run.begin),
              label_.begin() + static_cast<std::ptrdiff_t>(o + run.end), l);
  };
  int slivers = 0;
  if (min_cols_ > 1 || min_rows_ > 1) {
    // Size before shape: a component too small is noise whatever its shape. Its pixels leave
    // the mask, then the slivers are cut from what is left.
    mark_sized(labeller_.label_runs(mask, component_stats_), band);
    for (const ComponentRun& run : labeller_.runs()) {
      if (sized(run.component)) continue;
      fill_run(run, kNoise);
      std::fill(mask.ptr<std::uint8_t>(run.row) + run.begin,
                mask.ptr<std::uint8_t>(run.row) + run.end, std::uint8_t{0});
      counts.noise += run.end - run.begin;
    }
    slivers = cut_slivers(band);
    counts.slivers = slivers;
    counts.misclassified += slivers;
  }
  const int count = labeller_.label_runs(mask, component_stats_);
  mark_sized(count, band);
  const double max_area = kMaxComponentShare * static_cast<double>(pixels());
  component_label_.assign(static_cast<std::size_t>(count), kInvalid);
  for (int c = 1; c < count; ++c) {
    const ComponentStats& s = component_stats_[static_cast<std::size_t>(c)];
    const double area = s.area;
    const double box = static_cast<double>(s.width) * s.height;
    Label l = kAccepted;
    if (!sized(c)) {
      l = kNoise;
    } else if (area > max_area || area < kMinFill * box) {
      l = kMisclassified;
    } else {
      ++counts.accepted_components;
    }
    component_label_[static_cast<std::size_t>(c)] = l;
  }
  for (const ComponentRun& run : labeller_.runs()) {
    const Label l = component_label_[static_cast<std::size_t>(run.component)];
    fill_run(run, l);
    const int length = run.end - run.begin;
    counts.accepted += l == kAccepted ? length : 0;
    counts.noise += l == kNoise ? length : 0;
    counts.misclassified += l == kMisclassified ? length : 0;
  }
  if (slivers == 0) return;
  const int attached = attach_slivers(frame, band);
  counts.accepted += attached;
  counts.slivers_attached = attached;
  counts.slivers -= attached;
  counts.misclassified -= attached;
  const std::size_t begin = static_cast<std::size_t>(band.start) * width_;
  const std::size_t end = static_cast<std::size_t>(band.end) * width_;
  for (std::size_t i = begin; i < end; ++i) {
    label_[i] = label_[i] == kSliver ? kMisclassified : label_[i];
  }
}

// Step 5: slivers 8-connected to an accepted component at least kMinAttachRows tall, directly
// or through other slivers (with motion compensation, each step between pixels on one surface:
// ranges within kAttachRangeShare), are part of that object (a thin post on a robot, an arm's
// thin gripper): accepted. Returns how many. A flood fill over the sliver pixels of the band,
// seeded from the pixels of the accepted components' runs (the last labelling's): the sliver
// pixels touching a pixel are those of the three rows around it, from one column before to one
// after.
int BackgroundAttentionImpl::attach_slivers(const Frame& frame, const cv::Range& band) {
  flood_.clear();
  int attached = 0;
  const bool same_surface = config_.motion_compensation;
  const auto range_at = [&](int y, int x) { return frame.range_m.ptr<float>(y)[x]; };
  // Columns [x0, x1] of rows y-1..y+1, reached from a pixel at range `from`.
  const auto visit_rows = [&](int y, int x0, int x1, float from) {
    x0 = std::max(0, x0);
    x1 = std::min(width_ - 1, x1);
    for (int yy = std::max(band.start, y - 1); yy <= std::min(band.end - 1, y + 1); ++yy) {
      const std::size_t o = static_cast<std::size_t>(yy) * width_;
      for (int xx = x0; xx <= x1; ++xx) {
        if (label_[o + xx] != kSliver) continue;
        const float r = range_at(yy, xx);
        if (same_surface && !(std::abs(r - from) <= kAttachRangeShare * std::min(r, from))) {
          continue;
        }
        label_[o + xx] = kAccepted;
        flood_.push_back(static_cast<int>(o + xx));
        ++attached;
      }
    }
  };
  for (const ComponentRun& run : labeller_.runs()) {
    const auto c = static_cast<std::size_t>(run.component);
    if (component_label_[c] != kAccepted || component_stats_[c].height < kMinAttachRows) {
      continue;
    }
    const int y = band.start + run.row;
    for (int x = run.begin; x < run.end; ++x) visit_rows(y, x - 1, x + 1, range_at(y, x));
  }
  while (!flood_.empty()) {
    const int i = flood_.back();
    flood_.pop_back();
    const int y = i / width_, x = i % width_;
    visit_rows(y, x - 1, x + 1, range_at(y, x));
  }
  return attached;
}

// Step 3 on warped frames (beyond the paper): receding objects. The paper reads every farther
// candidate as background change, which holds where something in front has gone and the surface
// behind it shows. From a moving sensor an object moving away (a car ahead), once in the model, is
// also farther than the carried model predicts, frame after frame, and would be relearnt as
// background. The two differ in what is beside them: a revealed surface joins the scene around it,
// an object moving away still stands in front of it. So the farther pixels are grouped into
// surfaces (8-neighbours whose ranges differ by at most kSurfaceSlope x range x the angle between
// their rays + kSurfaceNoiseM), and a surface is an object (kReceding: salient on its farther side,
// learning at kFartherRate, so its model trails it by a bounded amount and it stays farther while
// it moves away) when it passes step 5's size and shape tests (min_component_pixels, the warped
// frames' least width, kMinFill, kMaxComponentShare), is at least kMinAttachRows tall (a band one
// or two rows high is what a horizontal edge leaves when the mount jitters vertically), and, on
// its left and on its right, more than kOccludingShare of its neighbours outside it are farther
// than a surface step or return nothing. Horizontal neighbours only: a band of ground seen at
// grazing incidence has a farther neighbour above and a nearer one below whatever moved, but the
// same surface to its sides. Missing neighbours do not count. A neighbour on the surface itself
// that deviates from its model too (a rejected candidate, an uncovered or relearnt pixel: the
// object's own pixels with another label) is looked past, across at most kSideWalkCols more
// such pixels, to where the surface ends; a match stops the walk (the model holds that surface:
// it is the scene, as along a shelf's edge). A surface that ends, past such pixels, less than
// kSideBehindShare of the range behind is one structure's relief, not the scene behind.
void BackgroundAttentionImpl::accept_receding(const Frame& frame, BackgroundFrameCounts& counts) {
  const float row_angle = rows_per_rad_ != 0.0f ? 1.0f / std::fabs(rows_per_rad_) : 0.0f;
  const auto col_angle = [&](int y) {
    const float c = row_cols_per_rad_[static_cast<std::size_t>(y)];
    return c != 0.0f ? 1.0f / std::fabs(c) : 0.0f;
  };
  const auto step = [](float r, float angle) {
    return static_cast<float>(kSurfaceSlope) * r * angle + static_cast<float>(kSurfaceNoiseM);
  };
  const bool has_missing = !frame.missing.empty();
  const auto matched = [](Label l) {
    return l == kMatch || l == kCarried || l == kEdgeMatch || l == kCloserOnce ||
           l == kCloserTwice;
  };
  const double max_area = kMaxComponentShare * static_cast<double>(pixels());
  int id = 0, receding = 0, components = 0, first_row = -1, last_row = -1;
  for (int y0 = 0; y0 < height_; ++y0) {
    if (!row_moving_[static_cast<std::size_t>(y0)]) continue;
    const Label* row = label_.data() + static_cast<std::size_t>(y0) * width_;
    for (int x0 = detail::next_either(row, 0, width_, kFarther, kFarther); x0 < width_;
         x0 = detail::next_either(row, x0 + 1, width_, kFarther, kFarther)) {
      const int seed = y0 * width_ + x0;
      if (surface_id_[static_cast<std::size_t>(seed)] != 0) continue;
      ++id;
      surface_.clear();
      surface_.push_back(seed);
      surface_id_[static_cast<std::size_t>(seed)] = id;
      int top = y0, bottom = y0, left = x0, right = x0;
      for (std::size_t k = 0; k < surface_.size(); ++k) {
        const int y = surface_[k] / width_, x = surface_[k] % width_;
        const float r = frame.range_m(y, x);
        const float across = col_angle(y);
        top = std::min(top, y);
        bottom = std::max(bottom, y);
        left = std::min(left, x);
        right = std::max(right, x);
        for (int yy = std::max(0, y - 1); yy <= std::min(height_ - 1, y + 1); ++yy) {
          const float* range_row = frame.range_m.ptr<float>(yy);
          const std::size_t o = static_cast<std::size_t>(yy) * width_;
          for (int xx = std::max(0, x - 1); xx <= std::min(width_ - 1, x + 1); ++xx) {
            const std::size_t j = o + static_cast<std::size_t>(xx);
            if (label_[j] != kFarther || surface_id_[j] != 0) continue;
            const float rq = range_row[xx];
            const float angle = static_cast<float>(std::abs(yy - y)) * row_angle +
                                static_cast<float>(std::abs(xx - x)) * across;
            if (std::fabs(rq - r) > step(std::min(r, rq), angle)) continue;
            surface_id_[j] = id;
            surface_.push_back(static_cast<int>(j));
          }
        }
      }
      const double area = static_cast<double>(surface_.size());
      const int rows = bottom - top + 1, cols = right - left + 1;
      if (area < config_.min_component_pixels || rows < std::max(min_rows_, kMinAttachRows) ||
          cols < min_cols_ ||
          area < kMinFill * rows * cols || area > max_area) {
        continue;
      }
      int sides[2] = {0, 0}, behind[2] = {0, 0};  // [0] left neighbours, [1] right ones
      for (const int i : surface_) {
        const int y = i / width_, x = i % width_;
        const float across = col_angle(y);
        for (const int side : {0, 1}) {
          const int dx = side == 0 ? -1 : 1;
          if (x + dx < 0 || x + dx >= width_) continue;
          const std::size_t o = static_cast<std::size_t>(y) * width_;
          if (surface_id_[o + static_cast<std::size_t>(x + dx)] == id) continue;
          // Past the neighbour, while it continues the surface with the object's own
          // deviating pixels (rejected candidates, uncovered or relearnt ones), to where the
          // surface ends: at most kSideWalkCols pixels more.
          float r = frame.range_m(y, x);
          int xx = x + dx, walked = 0;
          bool ends = false, returned = true;
          float rq = 0.0f;
          for (; xx >= 0 && xx < width_; xx += dx, ++walked) {
            if (has_missing && frame.missing(y, xx) != 0) break;
            rq = frame.range_m(y, xx);
            returned = frame.valid(y, xx) != 0 && rq > 0.0f && rq <= kMaxRange;
            if (!returned || std::fabs(rq - r) > step(std::min(r, rq), across)) {
              ends = true;
              break;
            }
            // A match is the scene the model already holds there, not the object.
            if (walked == kSideWalkCols || matched(label_[o + static_cast<std::size_t>(xx)])) {
              break;
            }
            r = rq;
          }
          if (has_missing && xx >= 0 && xx < width_ && frame.missing(y, xx) != 0) continue;
          if (!ends) {
            if (xx >= 0 && xx < width_) ++sides[side];  // the surface goes on: not in front
            continue;
          }
          ++sides[side];
          // Past the object's own pixels, a surface only a little farther is the relief of one
          // structure (a post's edge against its wall), not the scene behind an object.
          const float margin = walked > 0 ? static_cast<float>(kSideBehindShare) * r : 0.0f;
          behind[side] += !returned || rq - r > margin;
        }
      }
      // In front of the scene on both sides: the edge of a static surface (misregistered by a
      // fraction of a pixel) has the scene behind it on one side only.
      if (sides[0] == 0 || sides[1] == 0 || behind[0] <= kOccludingShare * sides[0] ||
          behind[1] <= kOccludingShare * sides[1]) {
        continue;
      }
      for (const int i : surface_) label_[static_cast<std::size_t>(i)] = kReceding;
      receding += static_cast<int>(surface_.size());
      ++components;
      if (first_row < 0 || top < first_row) first_row = top;
      last_row = std::max(last_row, bottom);
    }
  }
  // Only farther pixels were given an id, and they lie in the rows classify flagged: clear
  // those rows for the next frame.
  for (int y = 0; y < height_; ++y) {
    if (!row_moving_[static_cast<std::size_t>(y)]) continue;
    const auto o = static_cast<std::ptrdiff_t>(y) * width_;
    std::fill(surface_id_.begin() + o, surface_id_.begin() + o + width_, 0);
  }
  if (receding == 0) return;
  counts.farther -= receding;
  counts.receding = receding;
  counts.accepted += receding;
  counts.accepted_components += components;
  // Step 7 scores the band of rows holding accepted pixels.
  first_foreground_row_ =
      first_foreground_row_ < 0 ? first_row : std::min(first_foreground_row_, first_row);
  last_foreground_row_ = std::max(last_foreground_row_, last_row);
}

// Step 6's trend rule (motion compensation, beyond the paper). A Gaussian model that learns at
// 1 / n absorbs a steady approach into its variance: the mean lags a surface closing in by v
// per frame by about v n / 2 while sigma grows to about v n / 3.5, so the lag stays within the
// match band (under 2 sigma) and the surface is learnt as background for as long as it
// approaches (a robot closing in by 8 cm per frame on a young model). Noise changes sign; a
// trend does not. So:
//  - a match closer than mean - kTrendSigmas sigma is counted in its label (kCloserOnce,
//    kCloserTwice; the previous labels move with the warped model), and on the kTrendFrames-th
//    frame in a row it is a closer candidate (foreground: step 5 decides, and an accepted pixel
//    halts, so its lag grows until it is salient);
//  - on a sensor that stays in place (in_place: still, or turning about itself, as a pan head),
//    such a match on a pixel accepted on the previous frame stays a candidate: its model has
//    halted, and the object would otherwise be dropped for two frames each time it is found,
//    relearnt and never salient (saliency starts at match_sigmas sigma). A translating
//    sensor's odometry error moves whole surfaces closer by a sigma or so (parallax), which
//    this would hold as objects; a turning one's moves them sideways only;
//  - a closer candidate that only step 2's tolerance explained (odometry_tolerance_m beyond the
//    band: on a compensated frame the model is already in this viewpoint) stays a candidate
//    when its pixel was accepted on the previous frame: an object closing in
//    slowly is not relearnt the moment it leaves the band;
//  - a match on its second such frame next to a candidate (8-neighbours, one step, no chains)
//    joins it, so that the approaching object's pixels whose run is one frame short do not cut
//    it into slivers (step 5's least width and height on warped frames).
// Cost: one pass over the rows; a pixel is tested further only when r - mean < -kTrendSigmas
// min_sigma_m (no square root otherwise); the joining pass visits the kCloserTwice pixels.
void BackgroundAttentionImpl::hold_trends(const Frame& frame, const KernelParams& p,
                                          bool in_place, BackgroundFrameCounts& counts) {
  static_assert(kTrendFrames == 3, "the labels count a run of three frames");
  const float k = static_cast<float>(kTrendSigmas);
  const float least = -k * p.min_sigma_m;
  const Label foreground_label = p.components ? kForeground : kAccepted;
  int held = 0, resumed = 0, twice = 0;
  const auto add_row = [&](int y) {
    row_moving_[static_cast<std::size_t>(y)] = 1;
    if (first_foreground_row_ < 0 || y < first_foreground_row_) first_foreground_row_ = y;
    last_foreground_row_ = std::max(last_foreground_row_, y);
  };
  for (int y = 0; y < height_; ++y) {
    const std::size_t o = static_cast<std::size_t>(y) * width_;
    const float* range = frame.range_m.ptr<float>(y);
    const float* m = mean() + o;
    const float* v = variance() + o;
    Label* label = label_.data() + o;
    const Label* previous = previous_label_.data() + o;
    std::uint8_t* mask = foreground_mask_.ptr<std::uint8_t>(y);
    int row_foreground = 0;
    for (int x = 0; x < width_; ++x) {
      const Label l = label[x];
      if (l != kMatch && l != kCamera) continue;
      const float d = range[x] - m[x];
      if (!(d < least)) continue;
      const Label before = previous[x];
      if (l == kCamera) {
        if (before != kAccepted) continue;
        label[x] = foreground_label;
        mask[x] = 255;
        ++resumed;
        ++row_foreground;
        continue;
      }
      const float sigma = std::max(std::sqrt(v[x]), p.min_sigma_m);
      if (!(d < -k * sigma)) continue;
      if (before == kCloserTwice || (in_place && before == kAccepted)) {
        label[x] = foreground_label;
        mask[x] = 255;
        ++held;
        ++row_foreground;
      } else if (before == kCloserOnce) {
        label[x] = kCloserTwice;
        ++twice;
      } else {
        label[x] = kCloserOnce;
      }
    }
    if (row_foreground > 0) add_row(y);
  }
  // Second-frame matches next to a candidate join it (collected first: no chains).
  explained_.clear();
  if (twice > 0 && first_foreground_row_ >= 0) {
    const int y0 = std::max(0, first_foreground_row_ - 1);
    const int y1 = std::min(height_ - 1, last_foreground_row_ + 1);
    for (int y = y0; y <= y1; ++y) {
      const Label* label = label_.data() + static_cast<std::size_t>(y) * width_;
      for (int x = detail::next_either(label, 0, width_, kCloserTwice, kCloserTwice); x < width_;
           x = detail::next_either(label, x + 1, width_, kCloserTwice, kCloserTwice)) {
        bool touches = false;
        for (int yy = std::max(0, y - 1); yy <= std::min(height_ - 1, y + 1); ++yy) {
          const std::uint8_t* mask = foreground_mask_.ptr<std::uint8_t>(yy);
          for (int xx = std::max(0, x - 1); xx <= std::min(width_ - 1, x + 1); ++xx) {
            touches |= mask[xx] != 0;
          }
        }
        if (touches) explained_.push_back(y * width_ + x);
      }
    }
  }
  for (const int i : explained_) {
    label_[static_cast<std::size_t>(i)] = foreground_label;
    foreground_mask_.ptr<std::uint8_t>(i / width_)[i % width_] = 255;
    add_row(i / width_);
  }
  const int joined = static_cast<int>(explained_.size());
  counts.approaching = held + joined;
  counts.approach_resumed = resumed;
  counts.camera_motion -= resumed;
  counts.foreground += held + joined + resumed;
  if (!p.components) counts.accepted = counts.foreground;
}

// Step 6's trend rule, holes (motion compensation, after hold_trends, on a sensor in place as
// for the previous-frame rule there). An object closing in on
// a model that has absorbed part of its approach is a patchwork: candidates, with matches
// between them that are closer than their model too but whose run of such frames is short.
// Step 5 then cuts the patchwork into slivers and noise and relearns them, so the object
// never builds the lag that would make it a whole. A run of at most kMaxTrendHole pixels
// closer than mean - kTrendSigmas sigma (kCloserOnce, kCloserTwice) with a closer candidate
// at both ends, along a row or along a column, is a hole in one approaching surface: a
// candidate (step 5 decides). Both ends are required, so a candidate's edge never grows
// outwards (a one-column sliver stays one column) and noise alone, whose closer matches are
// scattered, fills a hole only between candidates already there. Rows, then columns, then
// rows again: a hole may end at one filled in the pass before, never outside the candidates.
void BackgroundAttentionImpl::fill_trend_holes(const KernelParams& p,
                                               BackgroundFrameCounts& counts) {
  if (first_foreground_row_ < 0) return;
  const Label foreground_label = p.components ? kForeground : kAccepted;
  const auto closer = [&](int y, int x) {
    const Label l = label_[static_cast<std::size_t>(y) * width_ + x];
    return l == kCloserOnce || l == kCloserTwice;
  };
  const auto candidate = [&](int y, int x) { return foreground_mask_(y, x) != 0; };
  int filled = 0;
  const auto fill = [&](int y, int x) {
    label_[static_cast<std::size_t>(y) * width_ + x] = foreground_label;
    foreground_mask_(y, x) = 255;
    row_moving_[static_cast<std::size_t>(y)] = 1;
    ++filled;
  };
  const int y0 = first_foreground_row_, y1 = last_foreground_row_;
  const auto along_rows = [&] {
    for (int y = y0; y <= y1; ++y) {
      for (int x = 1; x + 1 < width_; ++x) {
        if (!closer(y, x) || !candidate(y, x - 1)) continue;
        int end = x;
        while (end < width_ && end - x < kMaxTrendHole && closer(y, end)) ++end;
        if (end < width_ && candidate(y, end)) {
          for (int k = x; k < end; ++k) fill(y, k);
        }
        x = end - 1;
      }
    }
  };
  const auto along_columns = [&] {
    for (int x = 0; x < width_; ++x) {
      for (int y = y0 + 1; y < y1; ++y) {
        if (!closer(y, x) || !candidate(y - 1, x)) continue;
        int end = y;
        while (end <= y1 && end - y < kMaxTrendHole && closer(end, x)) ++end;
        if (end <= y1 && candidate(end, x)) {
          for (int k = y; k < end; ++k) fill(k, x);
        }
        y = end - 1;
      }
    }
  };
  along_rows();
  along_columns();
  along_rows();
  counts.approaching += filled;
  counts.foreground += filled;
  if (!p.components) counts.accepted = counts.foreground;
}

// Steps 6 and 7, one row at a time.
//
// Step 6 (paper: "updated according to a per-pixel learning-rate"): with the rate a the label
// gives, mean += a (r - mean) and variance += a ((r - mean)^2 - variance), r - mean taken
// before the update (as MOG2 does), and one more sample where a > 0 (saturating at the history,
// which is all the default rate needs). Rates: default 1 / min(n, history) for matches and noise
// components, n counting this sample; 0 for accepted foreground with the heuristics on
// (default otherwise); kFartherRate, kFastRelearnRate, kSceneRelearnRate (every valid
// modelled pixel on a scene-motion frame, step 4) and 1 (odometry-explained, mean := r) where a
// heuristic relearns. Where a heuristic relearns or halts, the variance is left alone: the
// deviation there is a change of surface, not range noise, and feeding it into the variance
// would blind the pixel for many frames (a 1 m jump at rate 0.5 makes sigma 0.7 m). The same
// holds for noise components (a too small group of candidates: mean at the default rate,
// variance not) and for kCarried matches (see classify). This
// departs from the plain update on purpose; without heuristics every candidate updates both.
// A learnt pixel starts at mean = r, variance = initial_sigma_m^2, one sample.
//
// Step 7 (paper: "comparing the newly acquired range measurements with the now updated
// background model"): z = deviation / sigma of the updated model, the deviation taken on the
// closer side only when closer/farther is on (|r - mean| otherwise); saliency =
// clamp((z - match_sigmas) / saliency_scale_sigmas, 0, 1) on accepted pixels, 0 elsewhere and
// on a scene-motion frame. No smoothing: it would spread saliency onto the background around an
// object (the paper's background saliency, Table 2), and the planner already filters its
// per-row maxima (Section 4.1).
void BackgroundAttentionImpl::update_and_score(const Frame& frame, const KernelParams& p,
                                               cv::Mat1f& saliency) {
  for (int y = 0; y < height_; ++y) {
    const std::size_t o = static_cast<std::size_t>(y) * width_;
    const UpdateRow row{
        frame.range_m.ptr<float>(y), label_.data() + o, mean() + o, variance() + o, samples() + o,
        saliency.ptr<float>(y),      row_code_.data()};
    // Accepted pixels are foreground pixels, which lie in the band classify found.
    const bool score = !p.scene && y >= first_foreground_row_ && y <= last_foreground_row_;
    if (score) {
      kernels_.update_scored(width_, row, p);
    } else {
      kernels_.update_unscored(width_, row, p);
    }
  }
}

// Step 4 with motion compensation: whether the candidates (foreground and farther) exceed
// scene_motion_share of the modelled pixels also outside the contiguous span of columns that
// holds kSceneObjectSpan of the modelled pixels and the most candidates. The span is searched
// with two pointers over per-column prefix sums, round the seam when the columns make a full
// turn. Missed sensor motion moves depth edges and slopes over the whole field; an object
// passing close covers one span of azimuth, and what it uncovers lies beside it.
bool BackgroundAttentionImpl::scene_motion_spread() {
  const int columns = full_turn_ ? 2 * width_ : width_;
  int* modelled = scene_columns_.data();                 // [0, columns]
  int* moving = scene_columns_.data() + 2 * width_ + 1;  // [0, columns]
  std::fill(modelled, modelled + columns + 1, 0);
  std::fill(moving, moving + columns + 1, 0);
  for (int y = 0; y < height_; ++y) {
    const Label* label = label_.data() + static_cast<std::size_t>(y) * width_;
    for (int x = 0; x < width_; ++x) {
      const Label l = label[x];
      modelled[x + 1] += (l != kInvalid) & (l != kLearnt);
      moving[x + 1] += (l == kForeground) | (l == kFarther);
    }
  }
  for (int x = 0; x < width_; ++x) {
    modelled[x + 1] += modelled[x];
    moving[x + 1] += moving[x];
  }
  const int all_modelled = modelled[width_];
  const int all_moving = moving[width_];
  for (int x = width_ + 1; x <= columns; ++x) {  // the second turn
    modelled[x] = all_modelled + modelled[x - width_];
    moving[x] = all_moving + moving[x - width_];
  }
  const double span = kSceneObjectSpan * all_modelled;
  int densest = 0, densest_modelled = 0;  // the whole field is such a span: one is found
  for (int begin = 0, end = 0; begin < width_; ++begin) {
    end = std::max(end, begin);
    while (end < columns && end - begin < width_ && modelled[end] - modelled[begin] < span) ++end;
    if (modelled[end] - modelled[begin] < span) break;
    if (moving[end] - moving[begin] > densest) {
      densest = moving[end] - moving[begin];
      densest_modelled = modelled[end] - modelled[begin];
    }
  }
  return all_moving - densest > config_.scene_motion_share * (all_modelled - densest_modelled);
}

void BackgroundAttentionImpl::process_into(const Frame& frame, SaliencyMap& out) {
  const auto start = std::chrono::steady_clock::now();
  const auto finish = [&] {
    const auto elapsed = std::chrono::steady_clock::now() - start;
    out.compute_ms = std::chrono::duration<double, std::milli>(elapsed).count();
  };
  out.frame = frame.number;
  out.row_elevation_rad.assign(frame.row_elevation_rad.begin(), frame.row_elevation_rad.end());
  if (!well_formed(frame)) {
    ++stats_.malformed_frames;
    out.saliency.create(frame.range_m.rows, frame.range_m.cols);
    out.saliency.setTo(0.0f);
    finish();
    return;
  }
  if (!same_grid(frame)) adopt_grid(frame);
  label_.swap(previous_label_);  // classify writes every label of the frame
  out.saliency.create(height_, width_);

  const std::optional<Pose> motion = motion_since_previous(frame);
  KernelParams p = kernel_params();
  BackgroundFrameCounts counts;
  const bool compensating =
      motion && config_.heuristics && config_.motion_compensation;
  min_rows_ = 1;
  min_cols_ = config_.min_component_cols;
  if (compensating && compensate(frame, *motion, counts)) {
    // The model now looks from this frame's viewpoint: step 2 with the identity motion (the
    // tolerance absorbs the odometry's error), and the neighbourhood test with the residual
    // window only.
    std::copy(col_cos_.begin(), col_cos_.end(), ray_x_.begin());
    std::copy(col_sin_.begin(), col_sin_.end(), ray_y_.begin());
    std::fill(ray_z_.begin(), ray_z_.end(), 0.0f);
    const MotionParams still{0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f};
    classify<true>(frame, p, still, counts);
    counts.odometry_used = true;
    if (counts.warped) {
      min_rows_ = std::max(min_rows_, kWarpedMinRows);
      min_cols_ = std::max(min_cols_, kWarpedMinCols);
    }
  } else if (compensating) {
    // The odometry is unusable for this frame (rejected by the image, or a grid the warp
    // cannot map): the model stays where it is and step 2 takes the sensor as still (the
    // tolerance still explains small camera motion).
    std::copy(col_cos_.begin(), col_cos_.end(), ray_x_.begin());
    std::copy(col_sin_.begin(), col_sin_.end(), ray_y_.begin());
    std::fill(ray_z_.begin(), ray_z_.end(), 0.0f);
    classify<true>(frame, p, MotionParams{0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f}, counts);
  } else if (motion && config_.heuristics) {
    const Eigen::Matrix3f r = motion->linear().cast<float>();
    const Eigen::Vector3f t = motion->translation().cast<float>();
    for (std::size_t j = 0; j < col_cos_.size(); ++j) {
      ray_x_[j] = r(0, 0) * col_cos_[j] + r(0, 1) * col_sin_[j];
      ray_y_[j] = r(1, 0) * col_cos_[j] + r(1, 1) * col_sin_[j];
      ray_z_[j] = r(2, 0) * col_cos_[j] + r(2, 1) * col_sin_[j];
    }
    const MotionParams m{r(0, 2), r(1, 2), r(2, 2), t.x(), t.y(), t.z()};
    classify<true>(frame, p, m, counts);
    counts.odometry_used = true;
    if (counts.foreground + counts.farther > 0) {
      search_neighbourhood(frame, p, m, search_params(*motion), counts);
    }
  } else {
    classify<false>(frame, p, MotionParams{}, counts);
  }

  // A still sensor's unreported motion (its mount's vibration) moves depth edges past the
  // pixels of the model: candidates a neighbour's model explains (motion compensation only).
  if (counts.compensated && !counts.warped && counts.foreground + counts.farther > 0) {
    match_edges(frame, p, counts);
  }

  // An object closing in within the match band (motion compensation, on frames whose model is
  // in this viewpoint: without odometry a moving sensor's whole scene closes in).
  if (config_.heuristics && counts.compensated) {
    const bool in_place = motion && motion->translation().norm() <= kInPlaceStepM;
    hold_trends(frame, p, in_place, counts);
    if (in_place) fill_trend_holes(p, counts);
  }

  // Step 4 (paper: "detection of overall scene motion"): the share of the valid pixels with a
  // model that are still candidates after step 2.
  // With motion compensation, on a frame whose model is in this viewpoint (warped, or a still
  // sensor), the candidates must also be spread over the field (scene_motion_spread): one big
  // close object is not scene motion.
  const int moving = counts.foreground + counts.farther;
  const int modelled = counts.valid - counts.learnt;
  bool scene = config_.heuristics && modelled > 0 && moving > config_.scene_motion_share * modelled;
  if (scene && config_.motion_compensation && counts.compensated && !scene_motion_spread()) {
    scene = false;
    counts.scene_motion_compact = true;
  }
  if (scene) {
    p.scene = true;
    counts.scene_motion = true;
    counts.accepted = 0;
    ++stats_.scene_motion_events;
  } else {
    if (p.components && counts.foreground > 0) filter_components(frame, counts);
    sizing_frame_ = nullptr;  // set by filter_components for this frame only
    if (p.components && counts.warped && counts.farther > 0) accept_receding(frame, counts);
  }
  update_and_score(frame, p, out.saliency);

  ++stats_.frames;
  stats_.last = counts;
  finish();
}

// Motion compensation: warps the model (and the previous labels, which the neighbourhood test
// reads) to this frame's viewpoint, unless the image contradicts the odometry
// (fewer valid pixels match the warped model than the unwarped
// one). Returns whether the warped model is now the model.
bool BackgroundAttentionImpl::compensate(const Frame& frame, const Pose& motion,
                                         BackgroundFrameCounts& counts) {
  if (!warp_ready_) {
    ++stats_.compensation_unavailable_frames;
    return false;
  }
  // A still sensor (a static one's exact odometry): the model is already in place, nothing to
  // warp or check (and "background-mc" behaves exactly as "background").
  if (motion.translation().norm() < 1e-9 &&
      (motion.linear() - Eigen::Matrix3d::Identity()).norm() < 1e-9) {
    counts.compensated = true;
    ++stats_.compensated_frames;
    return true;
  }
  const ModelWarpCounts w =
      warp_.warp(motion, mean(), variance(), samples(), previous_label_.data());
  counts.warp_uncovered = w.uncovered;
  counts.warp_cracks = w.cracks;
  {
    const std::vector<float>& warped = warp_.model();
    counts.matches_warped =
        count_matches(frame, warped.data(), warped.data() + pixels(), warped.data() + 2 * pixels());
    counts.matches_unwarped = count_matches(frame, mean(), variance(), samples());
    // Near a still pose both models match about equally (the motion is smaller than the match
    // band); only a clear loss, more than 1% of the valid pixels, says the odometry is wrong.
    int valid = 0;
    for (int y = 0; y < height_; ++y) valid += cv::countNonZero(frame.valid.row(y));
    if (counts.matches_warped < counts.matches_unwarped - valid / 100) {
      counts.compensation_rejected = true;
      ++stats_.compensation_rejected_frames;
      return false;
    }
  }
  model_.swap(warp_.model());
  previous_label_.swap(warp_.label());
  counts.compensated = true;
  counts.warped = true;
  ++stats_.compensated_frames;
  return true;
}

// Valid pixels of `frame` whose range matches the model given by the three planes:
// |r - mean| <= match_sigmas * sigma + odometry_tolerance_m, with a model (samples > 0).
int BackgroundAttentionImpl::count_matches(const Frame& frame, const float* mean_plane,
                                           const float* variance_plane,
                                           const float* samples_plane) const {
  const bool has_missing = !frame.missing.empty();
  const float k = static_cast<float>(config_.match_sigmas);
  const float floor = static_cast<float>(config_.min_sigma_m);
  const float tolerance = static_cast<float>(config_.odometry_tolerance_m);
  int matches = 0;
  for (int y = 0; y < height_; ++y) {
    const std::size_t o = static_cast<std::size_t>(y) * width_;
    const float* range = frame.range_m.ptr<float>(y);
    const std::uint8_t* valid = frame.valid.ptr<std::uint8_t>(y);
    // No missing plane reads as a row of zeros, so that the loop has no branch and vectorises.
    const std::uint8_t* __restrict missing =
        has_missing ? frame.missing.ptr<std::uint8_t>(y) : no_missing_.data();
    const float* __restrict m = mean_plane + o;
    const float* __restrict v = variance_plane + o;
    const float* __restrict n = samples_plane + o;
    for (int x = 0; x < width_; ++x) {
      const float r = range[x];
      const bool ok = (valid[x] != 0) & (missing[x] == 0) & (r > 0.0f) & (r <= kMaxRange) &
                      (n[x] > 0.0f);
      const float band = k * std::max(std::sqrt(v[x]), floor) + tolerance;
      matches += ok & (std::fabs(r - m[x]) <= band);
    }
  }
  return matches;
}

cv::Mat1f BackgroundAttentionImpl::plane_copy(int plane, bool square_root) const {
  cv::Mat1f out(height_, width_);
  const float* src = model_.data() + static_cast<std::size_t>(plane) * pixels();
  for (int y = 0; y < height_; ++y) {
    float* row = out.ptr<float>(y);
    const float* in = src + static_cast<std::size_t>(y) * width_;
    for (int x = 0; x < width_; ++x) row[x] = square_root ? std::sqrt(in[x]) : in[x];
  }
  return out;
}

}  // namespace

std::unique_ptr<BackgroundAttention> make_background_attention(
    const BackgroundModelConfig& config) {
  return std::make_unique<BackgroundAttentionImpl>(config);
}

bool kernel_build_available(KernelBuild build) {
  switch (build) {
    case KernelBuild::widest:
    case KernelBuild::baseline:
      return true;
    case KernelBuild::avx2:
      return detail::cpu_runs_avx2();
    case KernelBuild::avx512:
      return detail::cpu_runs_avx512();
  }
  return false;
}

std::string_view to_string(KernelBuild build) {
  switch (build) {
    case KernelBuild::widest:
      return "widest";
    case KernelBuild::avx512:
      return "avx512";
    case KernelBuild::avx2:
      return "avx2";
    case KernelBuild::baseline:
      return "baseline";
  }
  return "unknown";
}

}  // namespace fovea::attention
