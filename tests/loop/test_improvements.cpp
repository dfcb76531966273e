// End to end: each of fovea's planning improvements beats the paper's method on a
// built-in scene made for it, measured as the evaluation measures it.

#include <gtest/gtest.h>

#include <cstdio>

#include "fovea/eval/evaluation.hpp"
#include "fovea/eval/runner.hpp"
#include "fovea/loop/foveation_loop.hpp"
#include "fovea/loop/source.hpp"

namespace fovea::loop {
namespace {

eval::RunSummary run(const SourceSpec& spec, const LoopConfig& config, std::uint64_t frames) {
  eval::EvalOptions options;
  options.frames = frames;
  return eval::summarize_run(eval::run_and_score(spec, config, options));
}

// Prints the share of potential and the guaranteed increase of both runs (the test's figures;
// the caller has checked that both shares are there).
void print_share_and_guaranteed(const eval::RunSummary& base, const eval::RunSummary& better) {
  std::printf("share %.4f -> %.4f, guaranteed %.3f -> %.3f\n", *base.share_of_potential.mean,
              *better.share_of_potential.mean, base.guaranteed_increase.mean.value_or(0.0),
              better.guaranteed_increase.mean.value_or(0.0));
}

// Two objects at different heights: the paper's planner serves one of them, so the smaller
// object's increase is 0 whenever it loses; the multi-region planner serves both.
TEST(Improvements, MultiRegionServesBothObjectsOfTwoRobots) {
  const SourceSpec spec = resolve_source("two-robots");
  LoopConfig multi;
  multi.planner.algorithm = "multi";
  const eval::RunSummary base = run(spec, LoopConfig{}, 40);
  const eval::RunSummary better = run(spec, multi, 40);
  ASSERT_TRUE(base.min_object_increase.mean && better.min_object_increase.mean);
  EXPECT_LT(*base.min_object_increase.mean, 0.3);
  EXPECT_GT(*better.min_object_increase.mean, 0.8);
  EXPECT_GT(*better.min_object_guaranteed.mean, *base.min_object_guaranteed.mean + 0.3);
}

// The robot driving at 2 m/s towards the sensor grows in elevation every frame: the band from
// 120 ms ago misses its newest rows; prediction places the band where it will be, so no gap
// in it is as large (guaranteed increase).
TEST(Improvements, PredictionRaisesTheGuaranteedIncreaseOnTheApproachingRobot) {
  const SourceSpec spec = resolve_source("robot-approach");
  LoopConfig predict;
  predict.planner.predict.enabled = true;
  const eval::RunSummary base = run(spec, LoopConfig{}, 50);
  const eval::RunSummary better = run(spec, predict, 50);
  ASSERT_TRUE(base.guaranteed_increase.mean && better.guaranteed_increase.mean);
  EXPECT_GT(*better.guaranteed_increase.mean, *base.guaranteed_increase.mean + 0.3);
}

// With a 10 ms flyback (60 lines, a 10 ms window) every plan is on time: the zoomed frame is
// steered from the map 40 ms old instead of 120 ms, so the approaching robot is covered
// better.
TEST(Improvements, ImmediateSteeringRaisesTheGuaranteedIncreaseOnTheApproachingRobot) {
  SourceSpec spec = resolve_source("robot-approach");
  spec.scanner.flyback_s = 0.010;
  LoopConfig immediate;
  immediate.steering = Steering::immediate;
  immediate.transport_latency_ms = 0.5;
  eval::EvalOptions options;
  options.frames = 50;
  const eval::RunScores fast = eval::run_and_score(spec, immediate, options);
  EXPECT_GE(fast.immediate_plans, 20u);  // of 25 (a preempted step may be late)
  const eval::RunSummary better = eval::summarize_run(fast);
  const eval::RunSummary base = run(spec, LoopConfig{}, 50);
  ASSERT_TRUE(base.guaranteed_increase.mean && better.guaranteed_increase.mean);
  EXPECT_GT(*better.guaranteed_increase.mean, *base.guaranteed_increase.mean + 0.3);
  EXPECT_GE(*better.share_of_potential.mean, *base.share_of_potential.mean - 0.01);
}

// The crossing robot's top edge stands against the far wall: each zoomed frame sees where it
// is, 0.1 deg apart, and the next band ends there instead of half a uniform row plus 0.4 deg
// beyond the last salient row; fewer lines go off the robot and none of it goes unscanned.
TEST(Improvements, ZoomRefinementPutsMoreLinesOnTheCrossingRobot) {
  SourceSpec spec = resolve_source("robot-crossing");
  spec.scanner.flyback_s = 0.002;  // the ablation's scanner: 76 lines
  LoopConfig refine;
  refine.refine.enabled = true;
  const eval::RunSummary base = run(spec, LoopConfig{}, 50);
  const eval::RunSummary better = run(spec, refine, 50);
  ASSERT_TRUE(base.share_of_potential.mean && better.share_of_potential.mean);
  print_share_and_guaranteed(base, better);
  EXPECT_GT(*better.share_of_potential.mean, *base.share_of_potential.mean + 0.005);
  EXPECT_GE(*better.guaranteed_increase.mean, *base.guaranteed_increase.mean - 0.1);
}

// About 39% of the manipulator's ground-truth pixels are its turret, which turns about its own
// axis and never changes range: motion attention does not mark it, and the band covers the
// moving links only (guaranteed increase well below 1: the turret keeps the uniform spacing).
// Completion grows the links' saliency down the turret's face, so the band covers the arm.
TEST(Improvements, CompletionPutsTheManipulatorsTurretInTheBand) {
  SourceSpec spec = resolve_source("manipulator");
  spec.scanner.flyback_s = 0.002;
  LoopConfig complete;
  complete.attention.completion.enabled = true;
  const eval::RunSummary base = run(spec, LoopConfig{}, 45);
  const eval::RunSummary better = run(spec, complete, 45);
  ASSERT_TRUE(base.object_saliency.mean && better.object_saliency.mean);
  ASSERT_TRUE(base.guaranteed_increase.mean && better.guaranteed_increase.mean);
  std::printf("object saliency %.3f -> %.3f, guaranteed %.3f -> %.3f, share %.4f -> %.4f\n",
              *base.object_saliency.mean, *better.object_saliency.mean,
              *base.guaranteed_increase.mean, *better.guaranteed_increase.mean,
              *base.share_of_potential.mean, *better.share_of_potential.mean);
  EXPECT_GT(*better.object_saliency.mean, *base.object_saliency.mean + 0.2);
  EXPECT_GT(*better.guaranteed_increase.mean, *base.guaranteed_increase.mean + 2.0);
  ASSERT_TRUE(base.background_saliency.mean && better.background_saliency.mean);
  EXPECT_LT(*better.background_saliency.mean, 0.01);
}

}  // namespace
}  // namespace fovea::loop
