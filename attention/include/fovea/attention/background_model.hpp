#pragma once

#include <string_view>

#include "fovea/core/param_table.hpp"

// Parameters of the background-model motion attention (paper Section 4): a per-pixel Gaussian
// model of range (Stauffer and Grimson [19]) with the paper's heuristics for a moving sensor.
// `heuristics = false` runs the plain model (steps 1, 6, 7 only: the paper's "without
// heuristics" column); the heuristics' fixed constants are in background_attention.cpp.
//
// The steps, as numbered below and in the implementation (paper Section 4, in its order):
//   1 initial motion detection      a valid pixel deviating from its model is a candidate
//   2 camera vs object motion       odometry predicts the model's range from the new viewpoint
//   3 closer / farther              closer halts learning, farther relearns fast (with
//                                   motion compensation, a farther surface standing in front
//                                   of what is beside it is an object moving away)
//   4 overall scene motion          too many candidates: relearn the whole image (with
//                                   motion compensation, only when they are spread over
//                                   the field, not in one span of azimuth)
//   5 connected components          filter candidate regions by size and shape
//   6 model update                  per-pixel learning rates chosen by steps 1-5 (with
//                                   motion compensation, a match closer than its model on
//                                   three frames in a row is a closer candidate instead)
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

  /// Step 1: |r - mean| > match_sigmas * sigma makes a pixel a motion candidate (Stauffer's
  /// match test; MOG2's varThreshold is its square).
  double match_sigmas = 3.0;
  /// Floor of the model's sigma, metres: a well-learnt pixel still tolerates range noise.
  double min_sigma_m = 0.02;
  /// Sigma of a freshly learnt pixel, metres (MOG2's fVarInit, as a standard deviation).
  double initial_sigma_m = 0.10;
  /// Memory, frames: a pixel with n samples learns at rate 1 / min(n, history_frames).
  double history_frames = 50.0;
  /// Step 7: saliency ramps from 0 at match_sigmas to 1 this many sigmas further out.
  double saliency_scale_sigmas = 3.0;

  // --- the heuristics (steps 2-5) ---

  /// Steps 2-5 on; false runs the plain model (the paper's "without heuristics" column).
  bool heuristics = true;
  /// Step 2: odometry error allowed on top of the match band, metres.
  double odometry_tolerance_m = 0.10;
  /// Step 4: when more than this share of the modelled pixels are candidates after step 2,
  /// the whole image is relearnt (a jolt, a fast turn). With motion compensation, on a frame
  /// whose model is in its viewpoint (warped, or a still sensor), the share must also hold
  /// outside the densest half of the field by azimuth: one big close object is not scene motion.
  double scene_motion_share = 0.35;
  /// Step 5: components with fewer pixels are noise.
  int min_component_pixels = 12;
  /// Step 5: foreground on no horizontal run this many columns long is a depth-edge sliver.
  int min_component_cols = 3;

  /// The model warped into each new viewpoint by the odometry before step 1 (ModelWarp,
  /// model_warp.hpp), and on a still sensor's frames step 2's edge match (unreported mount
  /// vibration; background_attention.cpp): "background-mc". false keeps the paper's step 2.
  bool motion_compensation = false;

  /// Which build of the row kernels runs (widest: the widest this CPU has); results are
  /// bit-identical in every build, only speed differs.
  KernelBuild kernels = KernelBuild::widest;

  /// The parameters: names, ranges and meanings (validate(), --set and the docs list).
  static ParamTable<BackgroundModelConfig> params();
  /// Throws ConfigError("attention.background.<field>", ...) naming the field and its allowed
  /// range when a value is outside it (never replaces a bad value).
  void validate() const;
};

}  // namespace fovea::attention
