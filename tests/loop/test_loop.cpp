#include <gtest/gtest.h>

#include "fovea/core/errors.hpp"
#include "fovea/eval/evaluation.hpp"
#include "fovea/loop/evaluation.hpp"
#include "fovea/loop/foveation_loop.hpp"

namespace fovea::loop {
namespace {

TEST(PlanTarget, FollowsThePapersPipelining) {
  EXPECT_EQ(plan_target_frame(0, 1), 3u);  // "Uniform 1" steers "Zoom 2"
  EXPECT_EQ(plan_target_frame(4, 1), 7u);
  EXPECT_EQ(plan_target_frame(4, 0), 5u);  // immediate steering
}

TEST(LoopConfig, RejectsBadDepth) {
  LoopConfig c;
  c.pipeline_depth = -1;
  try {
    c.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "loop.pipeline_depth");
  }
}

TEST(ResolveSource, NamesWhatIsWrong) {
  EXPECT_THROW(resolve_source("no-such-scene"), ConfigError);
  EXPECT_THROW(resolve_source("/no/such/folder"), FormatError);
}

class LoopOnScene : public ::testing::TestWithParam<int> {};

TEST_P(LoopOnScene, ZoomedFramesAreScannedWithThePlansOfEarlierUniformFrames) {
  const int depth = GetParam();
  LoopConfig config;
  config.pipeline_depth = depth;
  FoveationLoop fl(make_source(resolve_source("robot-crossing")), config);
  std::map<std::uint64_t, std::uint64_t> plan_for_target;  // target frame -> plan sequence
  for (int f = 0; f < 16; ++f) {
    StepResult step = fl.step();
    ASSERT_EQ(step.frame.number, static_cast<std::uint64_t>(f));
    if (f % 2 == 0) {
      ASSERT_EQ(step.frame.kind, FrameKind::uniform);
      ASSERT_TRUE(step.saliency && step.plan && step.plan_target);
      EXPECT_EQ(*step.plan_target, plan_target_frame(f, depth));
      EXPECT_EQ(step.plan->plan.source_uniform_frame, f);
      plan_for_target[*step.plan_target] = step.plan->plan.sequence;
    } else {
      ASSERT_EQ(step.frame.kind, FrameKind::zoomed);
      EXPECT_FALSE(step.saliency.has_value());
      if (f < 2 * depth + 1) {
        EXPECT_TRUE(step.frame.plan_fallback) << "frame " << f << " has no plan yet";
      } else {
        ASSERT_FALSE(step.frame.plan_fallback) << "frame " << f;
        EXPECT_EQ(step.frame.plan.sequence, plan_for_target.at(f));
        EXPECT_EQ(step.frame.plan.source_uniform_frame, f - 2 * depth - 1);
      }
    }
    fl.recycle(std::move(step.frame));
  }
  EXPECT_EQ(fl.source().fallbacks(), static_cast<std::uint64_t>(depth));
}

INSTANTIATE_TEST_SUITE_P(Depths, LoopOnScene, ::testing::Values(0, 1));

TEST(EndToEnd, ZoomedFramesPutMostLinesOnTheObject) {
  const SourceSpec spec = resolve_source("robot-crossing");
  EvalOptions options;
  options.frames = 40;
  const eval::RunScores run = run_and_score(spec, LoopConfig{}, options);
  const eval::RunSummary s = eval::summarize_run(run);
  ASSERT_GE(run.zoomed.size(), 10u);
  ASSERT_TRUE(s.share_of_potential.mean.has_value());
  EXPECT_GT(*s.share_of_potential.mean, 0.6);  // most of the 80 lines on the robot
  EXPECT_GT(*s.increase.mean, 3.0);
  ASSERT_TRUE(s.object_saliency.mean && s.background_saliency.mean);
  EXPECT_GT(*s.object_saliency.mean, 5 * *s.background_saliency.mean);
}

}  // namespace
}  // namespace fovea::loop
