#include "fovea/runtime/user_input.hpp"

#include <cmath>
#include <string_view>

#include "fovea/core/errors.hpp"
#include "fovea/core/param_table.hpp"
#include "fovea/core/units.hpp"
#include "fovea/loop/foveation_step.hpp"

namespace fovea::runtime {
namespace {

// The settings' sections a client may set, each a config's parameter table under a prefix.
template <typename Config>
struct Section {
  std::string_view prefix;
  Config& (*of)(SteeringSettings&);
  ParamTable<Config> table;
};

template <typename F>
void for_each_section(F&& f) {
  f(Section<attention::BackgroundModelConfig>{
      "attention.background.", [](SteeringSettings& s) -> auto& { return s.attention.background; },
      attention::BackgroundModelConfig::params()});
  f(Section<attention::CompletionConfig>{
      "attention.completion.", [](SteeringSettings& s) -> auto& { return s.attention.completion; },
      attention::CompletionConfig::params()});
  f(Section<planner::WtaConfig>{"planner.wta.",
                                [](SteeringSettings& s) -> auto& { return s.planner.wta; },
                                planner::WtaConfig::params()});
  f(Section<planner::MultiConfig>{"planner.multi.",
                                  [](SteeringSettings& s) -> auto& { return s.planner.multi; },
                                  planner::MultiConfig::params()});
  f(Section<planner::PredictConfig>{"planner.predict.",
                                    [](SteeringSettings& s) -> auto& { return s.planner.predict; },
                                    planner::PredictConfig::params()});
}

std::string degrees(double rad) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.2f", rad_to_deg(rad));
  return buf;
}

SteeringDecision refuse(const SteeringSettings& current, std::string reason) {
  return SteeringDecision{false, std::move(reason), current};
}

}  // namespace

std::string set_parameter(SteeringSettings& settings, const std::string& name, double value) {
  std::string problem = "unknown parameter \"" + name +
                        "\" (see docs/protocol.md, user_input, for the names)";
  for_each_section([&](const auto& section) {
    if (!name.starts_with(section.prefix)) return;
    const std::string_view field = std::string_view(name).substr(section.prefix.size());
    if (find_param(section.table, field) == nullptr) return;
    auto& config = section.of(settings);
    auto changed = config;
    const std::string why = set_by_name(section.table, changed, field, value);
    if (why.empty()) config = changed;
    problem = why.empty() ? why : name + " " + why;
  });
  return problem;
}

std::vector<std::string> steering_parameter_names() {
  std::vector<std::string> names;
  for_each_section([&](const auto& section) {
    for (const auto& p : section.table) names.push_back(std::string(section.prefix) + std::string(p.name));
  });
  return names;
}

std::string steering_parameters_markdown() {
  std::string out = "| name | range | default | meaning |\n|---|---|---|---|\n";
  for_each_section([&](const auto& section) { out += param_markdown_rows(section.table, section.prefix); });
  return out;
}

SteeringDecision decide_steering(const SteeringSettings& current, const SteeringSettings& startup,
                                 const protocol::UserInput& input, const ScanGeometry& geometry) {
  using protocol::UserInputKind;
  SteeringSettings next = current;
  switch (input.kind) {
    case UserInputKind::set_attention: {
      next.attention.algorithm = input.algorithm;
      for (const protocol::Parameter& p : input.parameters) {
        std::string problem = set_parameter(next, p.name, p.value);
        if (!problem.empty()) return refuse(current, std::move(problem));
      }
      try {
        next.attention.validate();
        next.planner.validate();
      } catch (const ConfigError& e) {
        return refuse(current, e.what());
      }
      return {true,
              "attention \"" + next.attention.algorithm + "\" with " +
                  std::to_string(input.parameters.size()) +
                  " parameter(s), from the next uniform frame (the model restarts)",
              next};
    }
    case UserInputKind::set_heuristics:
      next.attention.background.heuristics = input.heuristics;
      return {true,
              std::string("heuristics ") + (input.heuristics ? "on" : "off") +
                  " from the next uniform frame (the model restarts)",
              next};
    case UserInputKind::roi_band: {
      // The field is el_center +- fov_v / 2 (an off-centre mount's field is not centred on 0).
      const ElevationInterval field = geometry.field_band();
      const double optical = deg_to_rad(geometry.config().optical_resolution_deg);
      const auto& b = input.band;
      if (!(std::isfinite(b.top_rad) && std::isfinite(b.bottom_rad) && b.top_rad > b.bottom_rad)) {
        return refuse(current, "band: top must be above bottom");
      }
      if (b.top_rad > field.top_rad + 1e-12 || b.bottom_rad < field.bottom_rad - 1e-12) {
        return refuse(current, "band " + degrees(b.top_rad) + ".." + degrees(b.bottom_rad) +
                                   " deg leaves the vertical field " + degrees(field.top_rad) +
                                   ".." + degrees(field.bottom_rad) + " deg");
      }
      if (b.extent_rad() < optical) {
        return refuse(current, "band of " + degrees(b.extent_rad()) +
                                   " deg is below the optical resolution " + degrees(optical) +
                                   " deg");
      }
      if (input.frames > 1000000u) return refuse(current, "frames must be at most 1000000");
      next.roi_active = true;
      next.roi = b;
      next.roi_frames = input.frames;
      return {true,
              "band " + degrees(b.top_rad) + ".." + degrees(b.bottom_rad) + " deg " +
                  (input.frames == 0 ? std::string("until withdrawn")
                                     : "for " + std::to_string(input.frames) + " uniform frames") +
                  ", from the next uniform frame",
              next};
    }
    case UserInputKind::withdraw: {
      return {true, "back to the start-up settings from the next uniform frame", startup};
    }
  }
  return refuse(current, "unknown input kind");
}

MirrorPlan roi_band_plan(const ElevationInterval& band, const ScanGeometry& geometry,
                         std::uint64_t sequence, std::int64_t source_uniform_frame) {
  return loop::band_plan(band, geometry, sequence, source_uniform_frame);
}

}  // namespace fovea::runtime
