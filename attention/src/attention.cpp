// The attention factory and configuration checks.

#include "fovea/attention/attention.hpp"

#include "fovea/attention/background_attention.hpp"
#include "fovea/core/errors.hpp"
#include "stage_support.hpp"

namespace fovea::attention {
namespace {

// Every algorithm make_attention knows: one entry each, the single source of truth for the
// names, the descriptions, the configuration check and the construction.
void validate_fusion(const AttentionConfig& config);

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
    {"background-mc",
     "\"background\" with motion compensation: the model is warped into each new viewpoint "
     "by the odometry (3D points, z-buffer), checked against the image; for a moving sensor",
     [](const AttentionConfig& c) { c.background.validate(); },
     [](const AttentionConfig& c) -> std::unique_ptr<Attention> {
       BackgroundModelConfig b = c.background;
       b.motion_compensation = true;
       return make_background_attention(b);
     }},
    {"depth-edges",
     "range discontinuities (near side of each depth edge, smooth slopes cancelled); for "
     "grasping and obstacle outlines, a single frame, no motion needed",
     [](const AttentionConfig& c) { c.depth_edges.validate(); },
     [](const AttentionConfig& c) { return make_depth_edge_attention(c.depth_edges); }},
    {"normals",
     "surface normals from the 3D points: creases (normals turning fast: box and table edges) "
     "or horizontal surfaces (mode); for grasping and placing",
     [](const AttentionConfig& c) { c.normals.validate(); },
     [](const AttentionConfig& c) { return make_normals_attention(c.normals); }},
    {"fusion", "several algorithms combined per pixel with weights (weighted max or clipped sum)",
     [](const AttentionConfig& c) { validate_fusion(c); },
     [](const AttentionConfig& c) { return make_fusion_attention(c); }},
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

const Algorithm* algorithm_named(const std::string& name) {
  for (const Algorithm& a : kAlgorithms) {
    if (name == a.name) return &a;
  }
  return nullptr;
}

// The fusion's own fields, then each member's configuration.
void validate_fusion(const AttentionConfig& config) {
  config.fusion.validate();
  for (const FusionTerm& term : config.fusion.terms) {
    algorithm_named(term.algorithm)->validate(config);
  }
}

// An algorithm followed by surface completion of its map.
class CompletedAttention final : public Attention {
 public:
  CompletedAttention(std::unique_ptr<Attention> inner, const CompletionConfig& config)
      : inner_(std::move(inner)), completion_(config) {}
  std::string_view name() const override { return inner_->name(); }
  SaliencyMap process(const Frame& frame) override {
    SaliencyMap out;
    process_into(frame, out);
    return out;
  }
  void process_into(const Frame& frame, SaliencyMap& out) override {
    inner_->process_into(frame, out);
    const Stopwatch watch;
    completion_.apply(frame, out.saliency);
    out.compute_ms += watch.ms();
  }
  void reset() override { inner_->reset(); }

 private:
  std::unique_ptr<Attention> inner_;
  SurfaceCompletion completion_;
};

}  // namespace

void DepthEdgeConfig::validate() const {
  const std::string p = "attention.depth_edges.";
  require_in_range(p + "min_excess", min_excess, 0.0, 10.0);
  require_in_half_open(p + "full_excess", full_excess, min_excess, 10.0);
}

void NormalsConfig::validate() const {
  const std::string p = "attention.normals.";
  if (mode != "creases" && mode != "horizontal") {
    throw ConfigError(p + "mode",
                      "\"" + mode + "\" is not a mode; use \"creases\" or \"horizontal\"");
  }
  require_in_half_open(p + "max_relative_jump", max_relative_jump, 0.0, 10.0);
  require_in_range(p + "crease_min_deg", crease_min_deg, 0.0, 180.0);
  require_in_half_open(p + "crease_full_deg", crease_full_deg, crease_min_deg, 180.0);
  require_in_range(p + "horizontal_full_deg", horizontal_full_deg, 0.0, 90.0);
  require_in_half_open(p + "horizontal_min_deg", horizontal_min_deg, horizontal_full_deg, 90.0);
}

void FusionConfig::validate() const {
  const std::string p = "attention.fusion.";
  if (terms.empty())
    throw ConfigError(p + "terms", "no terms; give at least one {algorithm, weight}");
  for (std::size_t i = 0; i < terms.size(); ++i) {
    const std::string field = p + "terms[" + std::to_string(i) + "]";
    const std::string& name = terms[i].algorithm;
    if (name == "fusion") {
      throw ConfigError(field + ".algorithm", "a fusion cannot contain \"fusion\"");
    }
    if (algorithm_named(name) == nullptr) {
      std::string names;
      for (const Algorithm& a : kAlgorithms) {
        if (std::string(a.name) == "fusion") continue;
        names += std::string(names.empty() ? "" : ", ") + '"' + a.name + '"';
      }
      throw ConfigError(field + ".algorithm",
                        "\"" + name + "\" is not an attention algorithm; use one of " + names);
    }
    require_in_range(field + ".weight", terms[i].weight, 0.0, 10.0);
  }
  if (combine != "max" && combine != "sum") {
    throw ConfigError(p + "combine",
                      "\"" + combine + "\" is not a combination; use \"max\" or \"sum\"");
  }
}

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
  require_in_range(p + "min_persistent_pixels", min_persistent_pixels, 0.0, 1e8);
  require_in_half_open(p + "max_component_share", max_component_share, 0.0, 1.0);
  require_in_range(p + "min_fill", min_fill, 0.0, 1.0);
  require_in_range(p + "min_component_cols", min_component_cols, 1.0, 1e6);
  require_in_range(p + "min_component_rows", min_component_rows, 1.0, 1e6);
  require_in_range(p + "min_attach_rows", min_attach_rows, 1.0, 1e6);
  require_in_half_open(p + "fast_relearn_rate", fast_relearn_rate, 0.0, 1.0);
  require_in_range(p + "motion_compensation_search_cols", motion_compensation_search_cols, 0.0,
                   64.0);
  require_in_range(p + "motion_compensation_search_rows", motion_compensation_search_rows, 0.0,
                   64.0);
  require_in_range(p + "motion_compensation_min_rows", motion_compensation_min_rows, 1.0, 1e6);
  require_in_range(p + "motion_compensation_min_cols", motion_compensation_min_cols, 1.0, 1e6);
}

void AttentionConfig::validate() const {
  find_algorithm(*this).validate(*this);
  if (completion.enabled) completion.validate();
}

std::vector<AttentionAlgorithmInfo> attention_algorithms() {
  std::vector<AttentionAlgorithmInfo> out;
  for (const Algorithm& a : kAlgorithms) out.push_back({a.name, a.description});
  return out;
}

std::unique_ptr<Attention> make_attention(const AttentionConfig& config) {
  config.validate();
  std::unique_ptr<Attention> made = find_algorithm(config).make(config);
  if (!config.completion.enabled) return made;
  return std::make_unique<CompletedAttention>(std::move(made), config.completion);
}

}  // namespace fovea::attention
