// The attention factory and configuration checks.

#include "fovea/attention/attention.hpp"

#include "fovea/attention/background_attention.hpp"
#include "fovea/core/errors.hpp"
#include "fovea/core/param_table.hpp"
#include "stage_support.hpp"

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

ParamTable<BackgroundModelConfig> BackgroundModelConfig::params() {
  using C = BackgroundModelConfig;
  static const Param<C> table[] = {
      real("match_sigmas", &C::match_sigmas, above(0, 100),
           "step 1: a deviation beyond this many sigmas is a motion candidate"),
      real("min_sigma_m", &C::min_sigma_m, above(0, 100), "floor of the model's sigma, metres"),
      real("initial_sigma_m", &C::initial_sigma_m, above(0, 100),
           "sigma of a freshly learnt pixel, metres"),
      real("history_frames", &C::history_frames, closed(1, 1e6),
           "steady-state memory: learning rate 1 / min(samples, this), frames"),
      real("saliency_scale_sigmas", &C::saliency_scale_sigmas, above(0, 100),
           "step 7: saliency ramps to 1 over this many sigmas beyond match_sigmas"),
      flag("heuristics", &C::heuristics, "steps 2-5 on; 0 = the plain per-pixel model"),
      real("odometry_tolerance_m", &C::odometry_tolerance_m, closed(0, 100),
           "step 2: odometry error allowed on top of the match band, metres"),
      real("scene_motion_share", &C::scene_motion_share, above(0, 1),
           "step 4: share of modelled pixels moving that is overall scene motion"),
      integer("min_component_pixels", &C::min_component_pixels, closed(1, 1e8),
              "step 5: smaller components are noise, pixels"),
      integer("min_component_cols", &C::min_component_cols, closed(1, 1e6),
              "step 5: foreground on no horizontal run this long is a sliver, columns"),
      flag("motion_compensation", &C::motion_compensation,
           "the model warped into each new viewpoint by the odometry (background-mc)"),
  };
  return table;
}

void BackgroundModelConfig::validate() const {
  validate_all(params(), *this, "attention.background.");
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
