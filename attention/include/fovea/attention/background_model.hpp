#pragma once
// Parameters of the background-model motion attention (paper Section 4): a per-pixel Gaussian
// model of range (Stauffer and Grimson [19]) with the paper's heuristics for a moving sensor.
// Each heuristic is switchable so its effect can be measured; `heuristics = false` runs the
// plain model (steps 1, 6, 7 only: the paper's "without heuristics" column).

namespace fovea::attention {

struct BackgroundModelConfig {
  // --- the plain model (steps 1, 6, 7) ---
  double match_sigmas = 3.0;        ///< step 1: |r - mean| > match_sigmas * sigma is a candidate
  double min_sigma_m = 0.02;        ///< floor of the model's standard deviation, metres
  double initial_sigma_m = 0.10;    ///< sigma of a freshly learnt pixel, metres
  double history_frames = 50.0;     ///< steady-state learning rate 1 / history (MOG2's rule:
                                    ///< 1 / min(n, history) while the pixel is young)
  double saliency_scale_sigmas = 3.0;  ///< step 7: saliency ramps from match_sigmas to
                                       ///< match_sigmas + this many sigmas of deviation

  // --- the heuristics (steps 2-5) ---
  bool heuristics = true;           ///< master switch; false = plain model
  bool use_odometry = true;         ///< step 2: odometry-explained change is camera motion
  double odometry_tolerance_m = 0.10;  ///< step 2: |r - predicted| below this is camera motion
  bool closer_farther = true;       ///< step 3: closer halts learning, farther relearns fast
  double farther_rate = 0.5;        ///< step 3: learning rate where the background moved away
  bool scene_motion = true;         ///< step 4: overall scene motion triggers relearning
  double scene_motion_share = 0.35; ///< step 4: share of valid pixels in motion that counts
  bool component_filter = true;     ///< step 5: connected components by size and shape
  int min_component_pixels = 12;    ///< step 5: smaller components are noise
  double max_component_share = 0.25;  ///< step 5: larger than this share of the image: relearn
  double min_fill = 0.15;           ///< step 5: component area / bounding box below: relearn
  double fast_relearn_rate = 0.5;   ///< step 5: learning rate for misclassified regions

  void validate() const;  ///< throws ConfigError("attention.background.<field>", ...)
};

}  // namespace fovea::attention
