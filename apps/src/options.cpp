#include "options.hpp"

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <mutex>
#include <set>
#include <sstream>

#include <spdlog/spdlog.h>

#include "fovea/core/errors.hpp"
#include "fovea/runtime/user_input.hpp"

namespace fovea::app {

void add_loop_options(CLI::App* command, LoopOptions& options) {
  auto& c = options.config;
  command
      ->add_option("--method", options.method,
                   "paper (background + wta, pipelined depth 1) or motion (background-mc, "
                   "immediate steering, zoom refinement, nearby runs in one band, ego-motion "
                   "auto); the options below override its choices")
      ->capture_default_str();
  options.attention =
      command->add_option("--attention", c.attention.algorithm,
                          "attention algorithm (method's: paper background, motion background-mc)");
  options.planner =
      command->add_option("--planner", c.planner.algorithm, "planner algorithm (method's: wta)");
  options.steering_option = command->add_option(
      "--steering", options.steering,
      "pipelined (the paper's) or immediate (when the plan fits the flyback window; method's: "
      "paper pipelined, motion immediate)");
  command->add_flag("--no-heuristics", options.no_heuristics,
                    "plain per-pixel Gaussian model (paper's 'without heuristics')");
  options.depth = command->add_option(
      "--pipeline-depth", c.pipeline_depth,
      "plan from uniform frame 2k steers zoomed frame 2(k+depth)+1 (method's: 1)");
  command->add_option("--outside-share", c.planner.wta.outside_share,
                      "share of zoomed lines kept outside the region of interest")
      ->capture_default_str();
  command->add_option("--margin-deg", c.planner.wta.margin_deg,
                      "region of interest grown by this at each end, degrees")
      ->capture_default_str();
  command->add_option("--threshold", c.planner.wta.threshold,
                      "per-row saliency threshold of the winner-takes-all planner")
      ->capture_default_str();
  command->add_flag("--complete", c.attention.completion.enabled,
                    "surface completion: grow salient regions over the smooth surface they are "
                    "on (fovea; attention.completion.* with --set)");
  options.refine = command->add_flag(
      "--refine,!--no-refine", c.refine.enabled,
      "zoom refinement: band ends where the last zoomed frame saw the edges (method's: paper "
      "off, motion on)");
  command
      ->add_option("--refine-margin-deg", c.refine.margin_deg,
                   "zoom refinement: band grown by this beyond the first line off the object")
      ->capture_default_str();
  command
      ->add_option("--refine-tolerance-m", c.refine.range_tolerance_m,
                   "zoom refinement: a zoomed sample this close to the object's range sees it")
      ->capture_default_str();
  options.ego_motion_option =
      command
          ->add_option("--ego-motion", options.ego_motion,
                       "sensor motion from the scans, where odometry goes: off, auto (when the "
                       "source has none), scan (always), refine (the odometry's delta as "
                       "prediction) (method's: paper off, motion auto)")
          ->check(CLI::IsMember({"off", "auto", "scan", "refine"}));
  command
      ->add_option("--set", options.set,
                   "NAME=VALUE: any steering parameter (docs/protocol.md, user_input), "
                   "e.g. attention.background.min_component_cols=4; repeatable")
      ->allow_extra_args(false);
}

loop::LoopConfig loop_config(const LoopOptions& options) {
  const loop::LoopConfig& given = options.config;
  loop::LoopConfig config = apply_method(options.method, given);
  const auto overrides = [](const CLI::Option* option) {
    return option != nullptr && option->count() > 0;
  };
  if (overrides(options.attention)) config.attention.algorithm = given.attention.algorithm;
  if (overrides(options.planner)) config.planner.algorithm = given.planner.algorithm;
  if (overrides(options.depth)) config.pipeline_depth = given.pipeline_depth;
  if (overrides(options.refine)) config.refine.enabled = given.refine.enabled;
  if (overrides(options.steering_option)) {
    if (options.steering == "immediate") {
      config.steering = loop::Steering::immediate;
    } else if (options.steering == "pipelined") {
      config.steering = loop::Steering::pipelined;
    } else {
      throw ConfigError("loop.steering", "unknown steering '" + options.steering +
                                             "', must be pipelined or immediate");
    }
  }
  runtime::SteeringSettings settings;
  settings.attention = config.attention;
  settings.planner = config.planner;
  for (const std::string& item : options.set) {
    const auto eq = item.find('=');
    const std::string name = item.substr(0, eq);
    const std::string text = eq == std::string::npos ? "" : item.substr(eq + 1);
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    if (eq == std::string::npos || text.empty() || end != text.c_str() + text.size()) {
      throw CLI::ValidationError("--set", "'" + item + "' is not NAME=VALUE with a number");
    }
    const std::string problem = runtime::set_parameter(settings, name, value);
    if (problem.empty()) continue;
    // A known parameter with a bad value is a configuration error; an unknown name is usage.
    const std::vector<std::string> names = runtime::steering_parameter_names();
    if (std::find(names.begin(), names.end(), name) != names.end()) {
      throw ConfigError(name, problem.substr(name.size() + 1));  // problem is "name why"
    }
    throw CLI::ValidationError("--set", problem);
  }
  config.attention = settings.attention;
  config.planner = settings.planner;
  if (options.no_heuristics) config.attention.background.heuristics = false;
  if (overrides(options.ego_motion_option)) {
    const auto ego_motion = odometry::parse_ego_motion_mode(options.ego_motion);
    if (!ego_motion) {
      throw CLI::ValidationError("--ego-motion",
                                 "'" + options.ego_motion + "' is not off|auto|scan|refine");
    }
    config.ego_motion.mode = *ego_motion;
  }
  config.validate();
  return config;
}

std::vector<std::uint64_t> parse_frame_list(const std::string& text) {
  std::vector<std::uint64_t> frames;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::uint64_t value = 0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), value);
    if (item.empty() || ec != std::errc{} || end != item.data() + item.size()) {
      throw CLI::ValidationError("--frames", "'" + item + "' is not a frame number");
    }
    frames.push_back(value);
  }
  if (frames.empty()) throw CLI::ValidationError("--frames", "no frame numbers given");
  return frames;
}

bool warn_if_motion_unknown(const loop::SourceSpec& spec, const loop::LoopConfig& config) {
  const sensor::WorldInfo& info = spec.world->info();
  if (!info.camera_moving || config.ego_motion.mode != odometry::EgoMotionMode::off ||
      spec.world->true_pose(0.0, 0).has_value())
    return false;
  // Once per source: demo and eval run a source with several methods, some in parallel.
  static std::mutex mutex;
  static std::set<std::string> warned;
  {
    const std::lock_guard lock(mutex);
    if (!warned.insert(spec.name).second) return false;
  }
  spdlog::warn("{}: the sensor moves but the source reports no pose, so the background model "
               "takes it as still; --ego-motion auto estimates its motion from the scans",
               spec.name);
  return true;
}

}  // namespace fovea::app
