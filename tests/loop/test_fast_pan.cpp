// End to end: the fast-pan scene's robot, in view from the first frame and closing in by 8 cm
// per uniform frame while the sensor pans at 15 deg/s, is found by the default method's
// attention (the trend rule's previous-frame hold and hole filling, attention.md item 10)
// on most of its uniform frames, with no false saliency from the pan. Pipelined steering, so
// the run is deterministic.

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "fovea/eval/evaluation.hpp"
#include "fovea/eval/runner.hpp"
#include "fovea/loop/methods.hpp"
#include "fovea/loop/source.hpp"

namespace fovea::loop {
namespace {

TEST(FastPan, TheRobotInViewFromStartUpIsFoundOnMostFrames) {
  const SourceSpec spec = resolve_source("fast-pan");
  LoopConfig config = apply_method("motion", LoopConfig{});
  config.steering = Steering::pipelined;
  const eval::RunSummary s = eval::summarize_run(eval::run_and_score(spec, config, {}));
  double robot = -1.0, pedestrian = -1.0;
  for (const auto& r : s.object_recalls) {
    if (r.name == "robot") robot = r.recall.mean.value_or(-1.0);
    if (r.name == "pedestrian") pedestrian = r.recall.mean.value_or(-1.0);
  }
  std::printf("robot recall %.3f, pedestrian %.3f, background saliency %.5f\n", robot,
              pedestrian, s.background_saliency.mean.value_or(-1.0));
  // Without the two rules the robot was found on under half its frames (recall 0.47: its
  // patchwork of candidates was cut into slivers); with the hole filling alone 0.76, with the
  // previous-frame hold alone 0.48.
  EXPECT_GE(robot, 0.8);
  EXPECT_GE(pedestrian, 0.95);
  ASSERT_TRUE(s.background_saliency.mean);
  EXPECT_LE(*s.background_saliency.mean, 0.001);
}

// While the robot is a few rows below the pedestrian's upper half (zoomed frames 11-27), one
// band over both puts more lines on them than the winner's band widened for its lines
// (WtaConfig::merge_runs, on in the default method).
TEST(FastPan, NearbyObjectsShareOneBand) {
  const SourceSpec spec = resolve_source("fast-pan");
  LoopConfig config = apply_method("motion", LoopConfig{});
  config.steering = Steering::pipelined;
  const eval::RunSummary merged = eval::summarize_run(eval::run_and_score(spec, config, {}));
  config.planner.wta.merge_runs = false;
  const eval::RunSummary alone = eval::summarize_run(eval::run_and_score(spec, config, {}));
  ASSERT_TRUE(merged.share_of_potential.mean);
  ASSERT_TRUE(alone.share_of_potential.mean);
  std::printf("share of potential %.4f, winner alone %.4f\n", *merged.share_of_potential.mean,
              *alone.share_of_potential.mean);
  EXPECT_GE(*merged.share_of_potential.mean, 0.85);  // 0.825 with the winner alone
  EXPECT_GT(*merged.share_of_potential.mean, *alone.share_of_potential.mean + 0.03);
}

}  // namespace
}  // namespace fovea::loop
