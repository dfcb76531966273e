// Steady state of the background attention allocates nothing per frame, with and without the
// heuristics: heap allocations through operator new are counted (this binary replaces the
// global operator new; counting changes nothing else), and the saliency buffer (cv::fastMalloc,
// not operator new) is checked by its data pointer. Frames: the simulated scanner's uniform
// frames of built-in scene 2 (moving sensor: odometry, camera motion, components all run).

#include <gtest/gtest.h>

#include "../support/counting_new.hpp"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include "fovea/attention/attention.hpp"
#include "fovea/receiver/receiver.hpp"
#include "fovea/sensor/scanner.hpp"
#include "fovea/sensor/scenes.hpp"


namespace fovea::attention {
namespace {

/// Uniform frames 0, 2, .. of built-in scene 2 as the receiver builds them.
const std::vector<Frame>& scene_frames() {
  static const std::vector<Frame> frames = [] {
    const sensor::SceneSpec scene = sensor::make_builtin_scene("2");
    sensor::SimulatedScanner scanner(scene.world, ScannerConfig{}, scene.noise, scene.odometry);
    std::vector<Frame> out;
    for (std::uint64_t f = 0; f < 40; f += 2) {
      out.push_back(receiver::assemble(scanner.geometry(), scanner.scan(f, nullptr)));
    }
    return out;
  }();
  return frames;
}

void expect_no_allocation_per_frame(bool heuristics) {
  const auto& frames = scene_frames();
  AttentionConfig config;
  config.background.heuristics = heuristics;
  auto a = make_attention(config);
  SaliencyMap map;
  // Warm-up: the model, its scratch and the map are created on the first frames.
  for (std::size_t k = 0; k < 10; ++k) a->process_into(frames[k], map);
  const void* buffer = map.saliency.data;
  double max_saliency = 0;
  std::size_t worst = 0;
  for (std::size_t k = 10; k < frames.size(); ++k) {
    const std::size_t before = g_allocations.load();
    a->process_into(frames[k], map);
    const std::size_t n = g_allocations.load() - before;
    worst = std::max(worst, n);
    EXPECT_EQ(n, 0u) << "frame " << frames[k].number << ", heuristics " << heuristics;
    double hi = 0;
    cv::minMaxLoc(map.saliency, nullptr, &hi);
    max_saliency = std::max(max_saliency, hi);
  }
  EXPECT_EQ(map.saliency.data, buffer);
  // Something was detected, so the per-pixel steps ran in full (with heuristics: the
  // connected components too).
  EXPECT_GT(max_saliency, 0.3);
  std::printf("worst allocations per frame (heuristics %d): %zu\n", heuristics ? 1 : 0, worst);
}

// With cv::connectedComponentsWithStats in step 5 this measured 28-43 operator-new calls per
// frame (about 12 in the calling thread, the rest in OpenCV's TBB workers); step 5 now labels
// with ComponentLabeller, which keeps its buffers.
TEST(AttentionAllocation, SteadyStateWithHeuristicsAllocatesNothing) {
  expect_no_allocation_per_frame(true);
}

TEST(AttentionAllocation, SteadyStateWithoutHeuristicsAllocatesNothing) {
  expect_no_allocation_per_frame(false);
}

}  // namespace
}  // namespace fovea::attention
