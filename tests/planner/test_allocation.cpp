// What the winner-takes-all planner allocates per map in steady state. Heap allocations
// through operator new are counted (this binary replaces the global operator new; counting
// changes nothing else). plan() returns a PlanResult by value, whose vectors (the plan's
// elevations, the regions, row_score, density_per_deg) are necessarily new each call; the
// test pins that the planner allocates nothing beyond its result.

#include <gtest/gtest.h>

#include "../support/counting_new.hpp"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <string>

#include "fovea/planner/planner.hpp"

namespace fovea::planner {
namespace {

/// A uniform-grid map (80 rows, 450 columns) with a salient block on rows top..top+rows.
SaliencyMap block_map(const ScanGeometry& g, int top, int rows) {
  SaliencyMap m;
  m.saliency = cv::Mat1f(g.lines_per_frame(), 450, 0.0f);
  m.saliency(cv::Rect(100, top, 40, rows)).setTo(0.9f);
  for (int i = 0; i < g.lines_per_frame(); ++i) {
    m.row_elevation_rad.push_back(g.uniform_elevation_rad(i, g.lines_per_frame()));
  }
  return m;
}

TEST(PlannerAllocation, SteadyStateAllocatesOnlyTheResult) {
  const ScanGeometry g;
  auto p = make_planner(PlannerConfig{});
  const SaliencyMap maps[] = {block_map(g, 30, 10), block_map(g, 32, 12), block_map(g, 50, 6)};
  for (const auto& m : maps) (void)p->plan(m, g, 1);  // warm-up: scratch buffers sized
  std::uint64_t seq = 2;
  for (int k = 0; k < 6; ++k) {
    const SaliencyMap& m = maps[k % 3];
    const std::size_t before = g_allocations.load();
    PlanResult r = p->plan(m, g, seq++);
    const std::size_t n = g_allocations.load() - before;
    ASSERT_TRUE(r.salient);
    // The result's own buffers: plan.elevation_rad, regions, row_score, density_per_deg.
    const std::size_t result_buffers = (r.plan.elevation_rad.capacity() > 0) +
                                       (r.regions.capacity() > 0) + (r.row_score.capacity() > 0) +
                                       (r.density_per_deg.capacity() > 0);
    EXPECT_EQ(result_buffers, 4u);
    EXPECT_LE(n, result_buffers) << "map " << k << ": the planner allocates beyond its result";
    std::printf("map %d: %zu allocations per plan()\n", k, n);
  }
}

/// plan_into() with one PlanResult kept across calls: nothing at all in steady state, for the
/// winner-takes-all planner (with and without merge_runs) and the multi-region planner,
/// salient maps and an empty one alike; and the same plans as plan().
TEST(PlannerAllocation, PlanIntoAReusedResultAllocatesNothing) {
  const ScanGeometry g;
  for (const char* algorithm : {"wta", "wta merge_runs", "multi"}) {
    PlannerConfig config;
    config.algorithm = std::string(algorithm).substr(0, std::string(algorithm).find(' '));
    config.wta.merge_runs = std::string(algorithm).ends_with("merge_runs");
    auto p = make_planner(config);
    auto reference = make_planner(config);
    SaliencyMap quiet = block_map(g, 30, 10);
    quiet.saliency.setTo(0.0f);
    SaliencyMap two = block_map(g, 36, 4);  // two short runs 3 rows apart: merged
    two.saliency(cv::Rect(300, 43, 40, 4)).setTo(0.9f);
    const SaliencyMap maps[] = {block_map(g, 30, 10), block_map(g, 32, 12), quiet,
                                block_map(g, 50, 6), two};
    constexpr int kMaps = 5;
    PlanResult r;
    std::uint64_t seq = 1;
    for (int k = 0; k < kMaps; ++k) p->plan_into(maps[k], g, seq++, PlanContext{}, r);  // warm-up
    for (int k = 0; k < 2 * kMaps; ++k) {
      const SaliencyMap& m = maps[k % kMaps];
      const std::size_t before = g_allocations.load();
      p->plan_into(m, g, seq, PlanContext{}, r);
      const std::size_t n = g_allocations.load() - before;
      EXPECT_EQ(n, 0u) << algorithm << ", map " << k;
      const PlanResult expected = reference->plan(m, g, seq++);
      EXPECT_EQ(r.plan.elevation_rad, expected.plan.elevation_rad) << algorithm << ", map " << k;
      EXPECT_EQ(r.plan.kind, expected.plan.kind);
      EXPECT_EQ(r.plan.sequence, expected.plan.sequence);
      EXPECT_EQ(r.salient, expected.salient);
      EXPECT_EQ(r.regions.size(), expected.regions.size());
      EXPECT_EQ(r.row_score, expected.row_score);
      EXPECT_EQ(r.density_per_deg, expected.density_per_deg);
      EXPECT_EQ(r.error, expected.error);
    }
  }
}

}  // namespace
}  // namespace fovea::planner
