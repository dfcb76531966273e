#include <gtest/gtest.h>

#include "../io/sequence_fixtures.hpp"
#include "fovea/core/errors.hpp"
#include "fovea/io/range_sequence.hpp"
#include "fovea/eval/evaluation.hpp"
#include "fovea/eval/runner.hpp"
#include "fovea/loop/source.hpp"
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

// A recording is scanned to its own range limit, not the simulated scanner's 20 m: a wall at
// 40 m in a recording that reaches 60 m comes back.
TEST(ResolveSource, AReplayKeepsTheRecordingsRangeLimit) {
  test::TempDir dir;
  io::SequenceMeta meta;
  meta.name = "far-wall";
  meta.width = 40;
  meta.height = 20;
  meta.frame_rate_hz = 10.0;
  meta.range_unit_m = 0.002;
  meta.max_range_m = 60.0;
  meta.fov_h_deg = 40.0;
  meta.fov_v_deg = 20.0;
  {
    io::RangeSequenceWriter writer(dir / "far-wall", meta, false);
    for (int k = 0; k < 2; ++k) {
      io::SequenceFrame f;
      f.range_m = cv::Mat1f(meta.height, meta.width, 40.0f);
      f.intensity = cv::Mat1f(meta.height, meta.width, 0.5f);
      writer.write(f);
    }
    writer.finish();
  }
  const SourceSpec spec = resolve_source((dir / "far-wall").string());
  EXPECT_DOUBLE_EQ(spec.noise.max_range_m, 60.0);
  FoveationLoop fl(make_source(spec), LoopConfig{});
  const StepResult step = fl.step();
  ASSERT_GT(step.frame.valid.total(), 0u);
  EXPECT_GT(cv::countNonZero(step.frame.valid), static_cast<int>(step.frame.valid.total() * 9 / 10));
  EXPECT_NEAR(step.frame.range_m(10, 225), 40.0, 0.01);
  // A recording's frame is one instant, and says so (the scan estimate registers it rigid),
  // where a simulated scene's moves while its rows are scanned.
  EXPECT_FALSE(spec.world->info().moves_within_frame);
  EXPECT_TRUE(step.frame.instant);
  FoveationLoop simulated(make_source(resolve_source("robot-crossing")), LoopConfig{});
  EXPECT_FALSE(simulated.step().frame.instant);
}

TEST(EndToEnd, ZoomedFramesPutMostLinesOnTheObject) {
  const SourceSpec spec = resolve_source("robot-crossing");
  eval::EvalOptions options;
  options.frames = 40;
  const eval::RunScores run = eval::run_and_score(spec, LoopConfig{}, options);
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

namespace fovea::loop {
namespace {

// Immediate steering. The window is the flyback plus the idle end of the frame:
// flyback 2 ms -> 76 lines of 0.5 ms in 40 ms, window 40 - 38 = 2 ms; flyback 30 ms -> 20
// lines, window 30 ms.
TEST(ImmediateSteering, WindowIsTheFlybackAndTheIdleEndOfTheFrame) {
  SourceSpec spec = resolve_source("robot-crossing");
  EXPECT_DOUBLE_EQ(FoveationLoop(make_source(spec), LoopConfig{}).steering_window_s(), 0.0);
  spec.scanner.flyback_s = 0.002;
  EXPECT_NEAR(FoveationLoop(make_source(spec), LoopConfig{}).steering_window_s(), 0.002, 1e-12);
}

TEST(ImmediateSteering, NeedsAFallbackDepthAndAValidLatency) {
  LoopConfig c;
  c.steering = Steering::immediate;
  c.pipeline_depth = 0;
  EXPECT_THROW(c.validate(), ConfigError);
  c.pipeline_depth = 1;
  c.transport_latency_ms = -1.0;
  try {
    c.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "loop.transport_latency_ms");
  }
}

// On time (30 ms window, no transport latency: attention + planning take well under a
// millisecond here): each plan steers the very next zoomed frame. Late (transport latency
// 100 ms > window): each plan is pipelined to 2k + 3, as the paper's loop.
TEST(ImmediateSteering, SteersTheNextZoomedFrameWhenOnTimeAndFallsBackWhenLate) {
  SourceSpec spec = resolve_source("robot-crossing");
  spec.scanner.flyback_s = 0.030;
  for (const bool late : {false, true}) {
    SCOPED_TRACE(late ? "late" : "on time");
    LoopConfig config;
    config.steering = Steering::immediate;
    config.transport_latency_ms = late ? 100.0 : 0.0;
    FoveationLoop fl(make_source(spec), config);
    std::map<std::uint64_t, std::int64_t> source_of;  // zoomed frame -> uniform frame
    for (int f = 0; f < 12; ++f) {
      StepResult step = fl.step();
      if (f % 2 == 0) {
        ASSERT_TRUE(step.immediate_on_time.has_value());
        EXPECT_EQ(*step.immediate_on_time, !late);
        EXPECT_NEAR(step.steering_window_ms, 30.0, 1e-9);
        EXPECT_GE(step.plan_latency_ms, config.transport_latency_ms);
        EXPECT_EQ(*step.plan_target, static_cast<std::uint64_t>(late ? f + 3 : f + 1));
      } else {
        source_of[static_cast<std::uint64_t>(f)] = step.frame.plan_fallback
                                                       ? -1
                                                       : step.frame.plan.source_uniform_frame;
      }
      fl.recycle(std::move(step.frame));
    }
    EXPECT_EQ(fl.immediate_plans(), late ? 0u : 6u);
    EXPECT_EQ(fl.late_plans(), late ? 6u : 0u);
    for (const auto& [zoomed, source] : source_of) {
      if (late) {
        EXPECT_EQ(source, zoomed < 3 ? -1 : static_cast<std::int64_t>(zoomed) - 3) << zoomed;
      } else {
        EXPECT_EQ(source, static_cast<std::int64_t>(zoomed) - 1) << zoomed;
      }
    }
  }
}

TEST(PerObjectScores, TwoRobotsGiveEachObjectItsOwnIncrease) {
  const SourceSpec spec = resolve_source("two-robots");
  eval::EvalOptions options;
  options.frames = 24;
  LoopConfig config;
  config.planner.algorithm = "multi";
  const eval::RunScores run = eval::run_and_score(spec, config, options);
  ASSERT_GE(run.zoomed.size(), 5u);
  int both = 0;
  for (const eval::ZoomedFrameScore& z : run.zoomed) {
    int lines = 0;
    for (const auto& o : z.objects) lines += o.increase.lines_on_object;
    // Disjoint objects: the union's lines are the objects' lines.
    if (z.objects.size() == 2) {
      ++both;
      EXPECT_EQ(lines, z.increase.lines_on_object) << "frame " << z.frame;
      EXPECT_EQ(z.objects[0].name, "robot");
      EXPECT_EQ(z.objects[1].name, "drone");
    }
  }
  EXPECT_GE(both, 5);
  const eval::RunSummary s = eval::summarize_run(run);
  ASSERT_EQ(s.objects.size(), 2u);
  ASSERT_TRUE(s.min_object_increase.mean.has_value());
  EXPECT_LE(*s.min_object_increase.mean, *s.objects[0].increase.mean + 1e-12);
  EXPECT_LE(*s.min_object_increase.mean, *s.objects[1].increase.mean + 1e-12);
}

}  // namespace
}  // namespace fovea::loop
