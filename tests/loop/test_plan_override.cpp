#include <gtest/gtest.h>

#include "fovea/core/units.hpp"
#include "fovea/loop/evaluation.hpp"
#include "fovea/loop/foveation_loop.hpp"

namespace fovea::loop {
namespace {

// A host's override (e.g. `fovea run --foxglove`'s region of interest) replaces the plans
// before they are scheduled: the zoomed frames are scanned with the replacement.
TEST(PlanOverride, ReplacesThePlansTheZoomedFramesAreScannedWith) {
  for (const Steering steering : {Steering::pipelined, Steering::immediate}) {
    LoopConfig config;
    config.steering = steering;
    FoveationLoop fl(make_source(resolve_source("robot-crossing")), config);
    const int lines = fl.geometry().lines_per_frame();
    std::vector<double> band;
    for (int i = 0; i < lines; ++i) band.push_back(deg_to_rad(20.0 - 40.0 * i / (lines - 1)));
    int called = 0;
    fl.set_plan_override([&](std::uint64_t, planner::PlanResult& plan) {
      ++called;
      plan.plan.kind = FrameKind::zoomed;
      plan.plan.elevation_rad = band;
    });
    int zoomed_with_band = 0;
    for (int f = 0; f < 12; ++f) {
      StepResult step = fl.step();
      if (step.plan) {
        EXPECT_EQ(step.plan->plan.elevation_rad, band);
      }
      if (step.frame.kind == FrameKind::zoomed && !step.frame.plan_fallback) {
        EXPECT_EQ(step.frame.plan.elevation_rad, band);
        ++zoomed_with_band;
      }
      fl.recycle(std::move(step.frame));
    }
    EXPECT_GT(called, 0);
    EXPECT_GT(zoomed_with_band, 0);
  }
}

}  // namespace
}  // namespace fovea::loop
