#include "fovea/loop/methods.hpp"

#include "fovea/core/errors.hpp"

namespace fovea::loop {

std::vector<std::string> method_names() { return {"paper", "motion"}; }

LoopConfig apply_method(const std::string& name, LoopConfig c) {
  c.planner.algorithm = "wta";
  c.pipeline_depth = 1;
  if (name == "paper") {
    c.attention.algorithm = "background";
    c.steering = Steering::pipelined;
    c.refine.enabled = false;
    c.ego_motion.mode = odometry::EgoMotionMode::off;
    c.planner.wta.merge_runs = false;
  } else if (name == "motion") {
    c.attention.algorithm = "background-mc";
    c.steering = Steering::immediate;
    c.refine.enabled = true;
    // Objects close in elevation share one band when it puts more lines on them.
    c.planner.wta.merge_runs = true;
    // The scan estimate where a source has no odometry (replays without poses); sources with
    // odometry are untouched and pay nothing.
    c.ego_motion.mode = odometry::EgoMotionMode::automatic;
  } else {
    throw ConfigError("method", "unknown method '" + name + "', must be paper or motion");
  }
  return c;
}

}  // namespace fovea::loop
