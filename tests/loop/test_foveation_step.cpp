#include <gtest/gtest.h>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"
#include "fovea/loop/source.hpp"
#include "fovea/loop/foveation_loop.hpp"
#include "fovea/loop/foveation_step.hpp"

namespace fovea::loop {
namespace {

/// The first `n` frames of robot-crossing as the pipelined loop receives them.
std::vector<Frame> scene_frames(int n) {
  FoveationLoop fl(make_source(resolve_source("robot-crossing")), LoopConfig{});
  std::vector<Frame> frames;
  for (int f = 0; f < n; ++f) frames.push_back(deep_copy(fl.step().frame));
  return frames;
}

TEST(FoveationStep, PipelinedMakesOnePlanForTheDepthTarget) {
  LoopConfig config;
  config.pipeline_depth = 2;
  FoveationStep step(config);
  const std::vector<Frame> frames = scene_frames(5);
  const ScanGeometry g;
  SaliencyMap map;
  for (const Frame& f : frames) {
    if (f.kind == FrameKind::zoomed) {
      step.observe_zoomed(f);
      continue;
    }
    const std::uint64_t sequence = step.next_sequence();
    const StepPlans plans = step.plan_uniform(f, g, map);
    EXPECT_FALSE(plans.immediate.has_value());
    EXPECT_EQ(plans.target, plan_target_frame(f.number, 2));
    EXPECT_EQ(plans.plan.plan.sequence, sequence);
    EXPECT_EQ(plans.plan.plan.source_uniform_frame, static_cast<std::int64_t>(f.number));
    EXPECT_EQ(map.frame, f.number);
  }
}

TEST(FoveationStep, ImmediateMakesTheCandidateFirstAndTheFallback) {
  LoopConfig config;
  config.steering = Steering::immediate;
  FoveationStep step(config);
  const std::vector<Frame> frames = scene_frames(3);
  SaliencyMap map;
  const StepPlans plans = step.plan_uniform(frames[2], ScanGeometry{}, map);
  ASSERT_TRUE(plans.immediate.has_value());
  EXPECT_EQ(plans.immediate_target, 3u);
  EXPECT_EQ(plans.target, 5u);
  EXPECT_EQ(plans.immediate->plan.sequence, 1u);
  EXPECT_EQ(plans.plan.plan.sequence, 2u);
  // Without prediction both plans come from the same map with the same hints.
  EXPECT_EQ(plans.immediate->plan.elevation_rad, plans.plan.plan.elevation_rad);
}

TEST(FoveationStep, UserBandReplacesAttentionForItsFrames) {
  FoveationStep step(LoopConfig{});
  const std::vector<Frame> frames = scene_frames(7);
  const ScanGeometry g;
  const ElevationInterval band{deg_to_rad(10.0), deg_to_rad(0.0)};
  step.set_user_band(band, 2);
  SaliencyMap map;
  StepPlans first = step.plan_uniform(frames[0], g, map);
  EXPECT_TRUE(first.user_band);
  EXPECT_FALSE(first.band_ended);
  EXPECT_EQ(first.plan.plan.elevation_rad, band_plan(band, g, 1, 0).elevation_rad);
  ASSERT_TRUE(step.user_band().has_value());
  EXPECT_EQ(step.user_band()->frames_left, 1u);
  StepPlans second = step.plan_uniform(frames[2], g, map);
  EXPECT_TRUE(second.user_band);
  EXPECT_TRUE(second.band_ended);
  EXPECT_FALSE(step.user_band().has_value());
  StepPlans third = step.plan_uniform(frames[4], g, map);
  EXPECT_FALSE(third.user_band);
  EXPECT_EQ(third.plan.plan.sequence, 3u) << "band plans are numbered with the others";
}

TEST(FoveationStep, ReconfigureRefusesABadConfigAndKeepsTheOld) {
  FoveationStep step(LoopConfig{});
  attention::AttentionConfig bad;
  bad.algorithm = "no-such-attention";
  EXPECT_THROW(step.reconfigure(bad, planner::PlannerConfig{}), ConfigError);
  EXPECT_EQ(step.attention_config().algorithm, attention::AttentionConfig{}.algorithm);
}

}  // namespace
}  // namespace fovea::loop
