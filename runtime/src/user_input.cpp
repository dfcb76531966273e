#include "fovea/runtime/user_input.hpp"

#include <cmath>
#include <functional>
#include <map>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"
#include "fovea/loop/foveation_step.hpp"

namespace fovea::runtime {
namespace {

/// How a parameter value lands in the settings; returns an error text or "".
using Setter = std::function<std::string(SteeringSettings&, double)>;

// The settings' sections a parameter lives in.
attention::BackgroundModelConfig& background(SteeringSettings& s) { return s.attention.background; }
attention::CompletionConfig& completion(SteeringSettings& s) { return s.attention.completion; }
planner::WtaConfig& wta(SteeringSettings& s) { return s.planner.wta; }
planner::MultiConfig& multi(SteeringSettings& s) { return s.planner.multi; }
planner::PredictConfig& predict(SteeringSettings& s) { return s.planner.predict; }

template <auto Section, typename Config>
Setter real(double Config::*field) {
  return [field](SteeringSettings& s, double v) {
    Section(s).*field = v;
    return std::string();
  };
}
template <auto Section, typename Config>
Setter flag(bool Config::*field) {
  return [field](SteeringSettings& s, double v) {
    if (v != 0.0 && v != 1.0) return std::string("must be 0 or 1");
    Section(s).*field = v == 1.0;
    return std::string();
  };
}
template <auto Section = background, typename Config>
Setter integer(int Config::*field) {
  return [field](SteeringSettings& s, double v) {
    if (v != std::floor(v) || std::abs(v) > 1e9) return std::string("must be an integer");
    Section(s).*field = static_cast<int>(v);
    return std::string();
  };
}

const std::map<std::string, Setter>& setters() {
  using B = attention::BackgroundModelConfig;
  static const std::map<std::string, Setter> table = {
      {"attention.background.match_sigmas", real<background>(&B::match_sigmas)},
      {"attention.background.min_sigma_m", real<background>(&B::min_sigma_m)},
      {"attention.background.initial_sigma_m", real<background>(&B::initial_sigma_m)},
      {"attention.background.history_frames", real<background>(&B::history_frames)},
      {"attention.background.saliency_scale_sigmas", real<background>(&B::saliency_scale_sigmas)},
      {"attention.background.heuristics", flag<background>(&B::heuristics)},
      {"attention.background.use_odometry", flag<background>(&B::use_odometry)},
      {"attention.background.odometry_tolerance_m", real<background>(&B::odometry_tolerance_m)},
      {"attention.background.closer_farther", flag<background>(&B::closer_farther)},
      {"attention.background.farther_rate", real<background>(&B::farther_rate)},
      {"attention.background.scene_motion", flag<background>(&B::scene_motion)},
      {"attention.background.scene_motion_share", real<background>(&B::scene_motion_share)},
      {"attention.background.component_filter", flag<background>(&B::component_filter)},
      {"attention.background.min_component_pixels", integer(&B::min_component_pixels)},
      {"attention.background.min_persistent_pixels", integer(&B::min_persistent_pixels)},
      {"attention.background.max_component_share", real<background>(&B::max_component_share)},
      {"attention.background.min_fill", real<background>(&B::min_fill)},
      {"attention.background.fast_relearn_rate", real<background>(&B::fast_relearn_rate)},
      {"attention.background.min_component_cols", integer(&B::min_component_cols)},
      {"attention.background.min_component_rows", integer(&B::min_component_rows)},
      {"attention.background.slivers_attach", flag<background>(&B::slivers_attach)},
      {"attention.background.min_attach_rows", integer(&B::min_attach_rows)},
      {"attention.background.noise_teaches_variance", flag<background>(&B::noise_teaches_variance)},
      {"attention.background.motion_compensation", flag<background>(&B::motion_compensation)},
      {"attention.background.motion_compensation_check",
       flag<background>(&B::motion_compensation_check)},
      {"attention.background.motion_compensation_search_cols",
       integer(&B::motion_compensation_search_cols)},
      {"attention.background.motion_compensation_search_rows",
       integer(&B::motion_compensation_search_rows)},
      {"attention.background.motion_compensation_min_rows",
       integer(&B::motion_compensation_min_rows)},
      {"attention.background.motion_compensation_min_cols",
       integer(&B::motion_compensation_min_cols)},
      {"attention.completion.enabled", flag<completion>(&attention::CompletionConfig::enabled)},
      {"attention.completion.min_seed_saliency",
       real<completion>(&attention::CompletionConfig::min_seed_saliency)},
      {"attention.completion.max_slope", real<completion>(&attention::CompletionConfig::max_slope)},
      {"attention.completion.step_noise_m",
       real<completion>(&attention::CompletionConfig::step_noise_m)},
      {"attention.completion.max_range_spread_m",
       real<completion>(&attention::CompletionConfig::max_range_spread_m)},
      {"attention.completion.max_growth",
       real<completion>(&attention::CompletionConfig::max_growth)},
      {"attention.completion.min_seed_rows",
       integer<completion>(&attention::CompletionConfig::min_seed_rows)},
      {"attention.completion.column_pad",
       integer<completion>(&attention::CompletionConfig::column_pad)},
      {"planner.wta.row_filter_sigma_deg", real<wta>(&planner::WtaConfig::row_filter_sigma_deg)},
      {"planner.wta.threshold", real<wta>(&planner::WtaConfig::threshold)},
      {"planner.wta.margin_deg", real<wta>(&planner::WtaConfig::margin_deg)},
      {"planner.wta.outside_share", real<wta>(&planner::WtaConfig::outside_share)},
      {"planner.wta.winner_by_mass", flag<wta>(&planner::WtaConfig::winner_by_mass)},
      {"planner.multi.min_weight_share", real<multi>(&planner::MultiConfig::min_weight_share)},
      {"planner.multi.min_outside_share", real<multi>(&planner::MultiConfig::min_outside_share)},
      {"planner.predict.accel_sigma_deg_s2",
       real<predict>(&planner::PredictConfig::accel_sigma_deg_s2)},
      {"planner.predict.measurement_sigma_deg",
       real<predict>(&planner::PredictConfig::measurement_sigma_deg)},
      {"planner.predict.widen_sigmas", real<predict>(&planner::PredictConfig::widen_sigmas)},
      {"planner.predict.max_widen_deg", real<predict>(&planner::PredictConfig::max_widen_deg)},
      {"planner.predict.gate_deg", real<predict>(&planner::PredictConfig::gate_deg)},
  };
  return table;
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
  const auto it = setters().find(name);
  if (it == setters().end()) {
    return "unknown parameter \"" + name + "\" (see docs/protocol.md, user_input, for the names)";
  }
  if (!std::isfinite(value)) return name + " is not finite";
  const std::string problem = it->second(settings, value);
  return problem.empty() ? problem : name + " " + problem;
}

std::vector<std::string> steering_parameter_names() {
  std::vector<std::string> names;
  for (const auto& [name, setter] : setters()) names.push_back(name);
  return names;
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
      const double half = 0.5 * geometry.fov_v_rad();
      const double optical = deg_to_rad(geometry.config().optical_resolution_deg);
      const auto& b = input.band;
      if (!(std::isfinite(b.top_rad) && std::isfinite(b.bottom_rad) && b.top_rad > b.bottom_rad)) {
        return refuse(current, "band: top must be above bottom");
      }
      if (b.top_rad > half + 1e-12 || b.bottom_rad < -half - 1e-12) {
        return refuse(current, "band " + degrees(b.top_rad) + ".." + degrees(b.bottom_rad) +
                                   " deg leaves the vertical field " + degrees(half) + ".." +
                                   degrees(-half) + " deg");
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
