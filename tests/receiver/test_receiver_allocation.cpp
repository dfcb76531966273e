// Steady state of the receiver allocates nothing: heap allocations through operator new are
// counted (this binary replaces the global operator new), image buffers (cv::fastMalloc) are
// checked by their data pointers.

#include <gtest/gtest.h>

#include "../support/counting_new.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

#include "fovea/receiver/receiver.hpp"
#include "synthetic_scan.hpp"


namespace fovea::receiver {
namespace {

TEST(FrameAssembler, SteadyStateAllocatesNothing) {
  const ScanGeometry g;
  FrameAssembler a(g);
  ScannedFrame complete = test::synthetic_scan(g, 0, uniform_plan(g), test::azimuth_scene, true);
  StampedPose pose;
  complete.info.odometry = pose;
  ScannedFrame incomplete = complete;
  incomplete.samples.resize(68 * 450);  // lines 68..79 lost
  const ScannedFrame* order[] = {&complete, &incomplete, &complete, &incomplete, &complete};

  // Warm-up: one complete and one incomplete frame create every buffer.
  a.begin(complete.info);
  a.add(complete.samples);
  Frame f = a.finish();
  a.begin(incomplete.info);
  a.add(incomplete.samples);
  f = a.finish(std::move(f));
  const void* range = f.range_m.data;
  const void* missing = f.missing.data;

  const std::size_t before = g_allocations.load();
  for (const ScannedFrame* s : order) {
    a.begin(s->info);
    a.add(s->samples);
    f = a.finish(std::move(f));
  }
  const std::size_t after = g_allocations.load();
  EXPECT_EQ(after - before, 0u);
  EXPECT_EQ(f.range_m.data, range);
  EXPECT_TRUE(f.complete);
  a.begin(incomplete.info);
  a.add(incomplete.samples);
  f = a.finish(std::move(f));
  EXPECT_EQ(f.missing.data, missing);
  EXPECT_EQ(f.missing_samples, 12u * 450u);
}

}  // namespace
}  // namespace fovea::receiver
