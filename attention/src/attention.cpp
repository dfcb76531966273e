// The attention factory and configuration checks.

#include "fovea/attention/attention.hpp"

#include "fovea/attention/background_attention.hpp"
#include "fovea/core/errors.hpp"

namespace fovea::attention {
namespace {

// Every algorithm make_attention knows: one entry each, the single source of truth for the
// names, the descriptions, the configuration check and the construction.
struct Algorithm {
  const char* name;
  const char* description;
  void (*validate)(const AttentionConfig&);
  std::unique_ptr<Attention> (*make)(const AttentionConfig&);
};

constexpr Algorithm kAlgorithms[] = {
    {"background",
     "per-pixel Gaussian background model of range with camera-motion heuristics "
     "(paper Section 4)",
     [](const AttentionConfig& c) { c.background.validate(); },
     [](const AttentionConfig& c) -> std::unique_ptr<Attention> {
       return make_background_attention(c.background);
     }},
};

// The entry named config.algorithm; throws ConfigError("attention.algorithm") listing the names.
const Algorithm& find_algorithm(const AttentionConfig& config) {
  std::string names;
  for (const Algorithm& a : kAlgorithms) {
    if (config.algorithm == a.name) return a;
    names += std::string(names.empty() ? "" : ", ") + '"' + a.name + '"';
  }
  throw ConfigError(
      "attention.algorithm",
      "\"" + config.algorithm + "\" is not an attention algorithm; use one of " + names);
}

}  // namespace

void BackgroundModelConfig::validate() const {
  const std::string p = "attention.background.";
  require_in_half_open(p + "match_sigmas", match_sigmas, 0.0, 100.0);
  require_in_half_open(p + "min_sigma_m", min_sigma_m, 0.0, 100.0);
  require_in_half_open(p + "initial_sigma_m", initial_sigma_m, 0.0, 100.0);
  require_in_range(p + "history_frames", history_frames, 1.0, 1e6);
  require_in_half_open(p + "saliency_scale_sigmas", saliency_scale_sigmas, 0.0, 100.0);
  require_in_range(p + "odometry_tolerance_m", odometry_tolerance_m, 0.0, 100.0);
  require_in_range(p + "odometry_search_max_cols", odometry_search_max_cols, 0.0, 64.0);
  require_in_range(p + "odometry_search_max_rows", odometry_search_max_rows, 0.0, 64.0);
  require_in_half_open(p + "farther_rate", farther_rate, 0.0, 1.0);
  require_in_half_open(p + "scene_motion_share", scene_motion_share, 0.0, 1.0);
  require_in_half_open(p + "scene_relearn_rate", scene_relearn_rate, 0.0, 1.0);
  require_in_range(p + "min_component_pixels", min_component_pixels, 1.0, 1e8);
  require_in_half_open(p + "max_component_share", max_component_share, 0.0, 1.0);
  require_in_range(p + "min_fill", min_fill, 0.0, 1.0);
  require_in_range(p + "min_component_cols", min_component_cols, 1.0, 1e6);
  require_in_range(p + "min_component_rows", min_component_rows, 1.0, 1e6);
  require_in_half_open(p + "fast_relearn_rate", fast_relearn_rate, 0.0, 1.0);
}

void AttentionConfig::validate() const { find_algorithm(*this).validate(*this); }

std::vector<AttentionAlgorithmInfo> attention_algorithms() {
  std::vector<AttentionAlgorithmInfo> out;
  for (const Algorithm& a : kAlgorithms) out.push_back({a.name, a.description});
  return out;
}

std::unique_ptr<Attention> make_attention(const AttentionConfig& config) {
  const Algorithm& algorithm = find_algorithm(config);
  algorithm.validate(config);
  return algorithm.make(config);
}

}  // namespace fovea::attention
