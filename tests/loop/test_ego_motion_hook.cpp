// The loop's ego-motion hook: uniform frames get the scan estimate where odometry goes.

#include <gtest/gtest.h>

#include "fovea/core/errors.hpp"
#include "fovea/loop/source.hpp"
#include "fovea/loop/foveation_loop.hpp"

namespace fovea::loop {
namespace {

TEST(EgoMotionHook, ScanModeReplacesTheOdometryOfUniformFrames) {
  LoopConfig config;
  config.ego_motion.mode = odometry::EgoMotionMode::scan;
  FoveationLoop fl(make_source(resolve_source("robot-crossing-moving")), config);
  for (int i = 0; i < 6; ++i) {
    const StepResult r = fl.step();
    if (r.frame.kind == FrameKind::zoomed) {
      EXPECT_FALSE(r.ego_motion);
      continue;
    }
    ASSERT_TRUE(r.ego_motion);
    ASSERT_TRUE(r.ego_motion->pose) << odometry::to_string(r.ego_motion->status);
    ASSERT_TRUE(r.frame.odometry);
    // The first uniform frame starts the scan's world: identity, not the scene's odometry.
    if (i == 0) {
      EXPECT_TRUE(r.frame.odometry->world_from_sensor.isApprox(Pose::Identity()));
    }
    EXPECT_TRUE(
        r.frame.odometry->world_from_sensor.isApprox(r.ego_motion->pose->world_from_sensor));
    EXPECT_GT(r.times.ego_motion_ms, 0.0);
  }
}

TEST(EgoMotionHook, OffAndAutoLeaveASourceWithOdometryAlone) {
  for (odometry::EgoMotionMode mode :
       {odometry::EgoMotionMode::off, odometry::EgoMotionMode::automatic}) {
    LoopConfig config;
    config.ego_motion.mode = mode;
    FoveationLoop fl(make_source(resolve_source("robot-crossing-moving")), config);
    const StepResult r = fl.step();
    EXPECT_FALSE(r.ego_motion);
    ASSERT_TRUE(r.frame.odometry);
    EXPECT_FALSE(r.frame.odometry->world_from_sensor.isApprox(Pose::Identity()));
  }
}

TEST(EgoMotionHook, ABadConfigIsNamed) {
  LoopConfig config;
  config.ego_motion.voxel_range_share = 0.0;
  try {
    config.validate();
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "odometry.voxel_range_share");
  }
}

}  // namespace
}  // namespace fovea::loop
