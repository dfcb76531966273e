// The named methods: the command line and the benchmarks take their choices from here.

#include <gtest/gtest.h>

#include "fovea/core/errors.hpp"
#include "fovea/loop/methods.hpp"

namespace fovea::loop {
namespace {

TEST(Methods, PaperIsThePapersLoop) {
  LoopConfig base;
  base.steering = Steering::immediate;
  base.refine.enabled = true;
  base.pipeline_depth = 3;
  base.transport_latency_ms = 2.0;
  base.planner.wta.merge_runs = true;
  const LoopConfig c = apply_method("paper", base);
  EXPECT_EQ(c.attention.algorithm, "background");
  EXPECT_EQ(c.planner.algorithm, "wta");
  EXPECT_FALSE(c.planner.wta.merge_runs);  // the paper's winner alone
  EXPECT_EQ(c.steering, Steering::pipelined);
  EXPECT_EQ(c.pipeline_depth, 1);
  EXPECT_FALSE(c.refine.enabled);
  EXPECT_EQ(c.ego_motion.mode, odometry::EgoMotionMode::off);
  EXPECT_DOUBLE_EQ(c.transport_latency_ms, 2.0);  // not a method's choice: base's
  EXPECT_NO_THROW(c.validate());
}

TEST(Methods, MotionIsFoveasDefault) {
  LoopConfig base;
  base.planner.algorithm = "multi";
  const LoopConfig c = apply_method("motion", base);
  EXPECT_EQ(c.attention.algorithm, "background-mc");
  EXPECT_EQ(c.planner.algorithm, "wta");
  EXPECT_TRUE(c.planner.wta.merge_runs);
  EXPECT_EQ(c.steering, Steering::immediate);
  EXPECT_EQ(c.pipeline_depth, 1);
  EXPECT_TRUE(c.refine.enabled);
  EXPECT_EQ(c.ego_motion.mode, odometry::EgoMotionMode::automatic);
  EXPECT_NO_THROW(c.validate());
  EXPECT_EQ(method_names().back(), "motion");
}

TEST(Methods, UnknownNameIsNamed) {
  try {
    (void)apply_method("fast", LoopConfig{});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("fast"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("method"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fovea::loop
