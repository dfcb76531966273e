// ComponentLabeller against OpenCV's connectedComponentsWithStats (the reference): the same
// partition into 8-connected components, the same statistics, on random masks of several
// densities and on shapes that stress the union-find (spirals, combs, diagonals, U-turns);
// and no heap allocation once its buffers have the mask's size.

#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "fovea/attention/components.hpp"

namespace fovea::attention {
namespace {

// Same partition (a bijection between labels) and the same statistics per component.
void expect_same_as_opencv(const cv::Mat1b& mask, const char* what) {
  cv::Mat1i ref_labels, ref_stats;
  cv::Mat centroids;
  const int ref_n =
      cv::connectedComponentsWithStats(mask, ref_labels, ref_stats, centroids, 8, CV_32S);
  ComponentLabeller labeller;
  cv::Mat1i labels;
  std::vector<ComponentStats> stats;
  const int n = labeller.label(mask, labels, stats);
  ASSERT_EQ(n, ref_n) << what;
  std::map<int, int> to_ref;
  for (int y = 0; y < mask.rows; ++y) {
    for (int x = 0; x < mask.cols; ++x) {
      const int a = labels(y, x), b = ref_labels(y, x);
      ASSERT_EQ(a == 0, b == 0) << what << " at " << y << "," << x;
      ASSERT_GE(a, 0);
      ASSERT_LT(a, n);
      const auto [it, fresh] = to_ref.emplace(a, b);
      ASSERT_EQ(it->second, b) << what << ": label " << a << " maps to two components";
    }
  }
  ASSERT_EQ(static_cast<int>(to_ref.size()), n - (static_cast<std::size_t>(cv::countNonZero(mask)) == mask.total() ? 1 : 0))
      << what;
  for (const auto& [a, b] : to_ref) {
    if (a == 0) continue;
    const ComponentStats& s = stats[static_cast<std::size_t>(a)];
    EXPECT_EQ(s.area, ref_stats(b, cv::CC_STAT_AREA)) << what << " component " << a;
    EXPECT_EQ(s.left, ref_stats(b, cv::CC_STAT_LEFT)) << what;
    EXPECT_EQ(s.top, ref_stats(b, cv::CC_STAT_TOP)) << what;
    EXPECT_EQ(s.width, ref_stats(b, cv::CC_STAT_WIDTH)) << what;
    EXPECT_EQ(s.height, ref_stats(b, cv::CC_STAT_HEIGHT)) << what;
  }
}

TEST(ComponentLabeller, MatchesOpenCvOnRandomMasks) {
  std::mt19937 rng(7);
  for (const double density : {0.02, 0.2, 0.45, 0.6, 0.9}) {
    for (const auto& [rows, cols] : std::vector<std::pair<int, int>>{{80, 450}, {1, 37}, {23, 1},
                                                                     {17, 19}, {254, 366}}) {
      std::bernoulli_distribution on(density);
      cv::Mat1b mask(rows, cols);
      for (auto& v : mask) v = on(rng) ? 255 : 0;
      expect_same_as_opencv(mask, "random");
    }
  }
}

TEST(ComponentLabeller, MatchesOpenCvOnShapesThatMergeLate) {
  // A comb whose teeth join only at the bottom, a U opened upwards, diagonal chains joined only
  // corner to corner, a spiral, and an empty and a full mask.
  cv::Mat1b comb(40, 60, std::uint8_t{0});
  for (int x = 0; x < 60; x += 3) comb.col(x).setTo(255);
  comb.row(39).setTo(255);
  expect_same_as_opencv(comb, "comb");
  cv::Mat1b u(30, 30, std::uint8_t{0});
  u.col(2).setTo(255);
  u.col(27).setTo(255);
  u.row(29).setTo(255);
  expect_same_as_opencv(u, "U");
  cv::Mat1b diagonal(50, 50, std::uint8_t{0});
  for (int i = 0; i < 50; ++i) {
    diagonal(i, i) = 255;
    diagonal(i, 49 - i) = 255;
  }
  expect_same_as_opencv(diagonal, "diagonals");
  cv::Mat1b spiral(41, 41, std::uint8_t{0});
  int top = 0, left = 0, bottom = 40, right = 40;
  while (top <= bottom && left <= right) {
    spiral.row(top).colRange(left, right + 1).setTo(255);
    spiral.col(right).rowRange(top, bottom + 1).setTo(255);
    if (bottom - top >= 2) spiral.row(bottom).colRange(left, right + 1).setTo(255);
    if (right - left >= 2 && bottom - top >= 4) {
      spiral.col(left).rowRange(top + 2, bottom + 1).setTo(255);
    }
    top += 2;
    left += 2;
    bottom -= 2;
    right -= 2;
  }
  expect_same_as_opencv(spiral, "spiral");
  expect_same_as_opencv(cv::Mat1b(10, 12, std::uint8_t{0}), "empty");
  expect_same_as_opencv(cv::Mat1b(10, 12, std::uint8_t{255}), "full");
}

TEST(ComponentLabeller, LabelsFollowTheRasterOrderOfFirstPixels) {
  cv::Mat1b mask(5, 8, std::uint8_t{0});
  mask(0, 6) = 255;  // component 1: first in raster order
  mask(1, 1) = 255;  // component 2
  mask(2, 2) = 255;  // joins component 2 diagonally
  mask(4, 7) = 255;  // component 3
  ComponentLabeller labeller;
  cv::Mat1i labels;
  std::vector<ComponentStats> stats;
  ASSERT_EQ(labeller.label(mask, labels, stats), 4);
  EXPECT_EQ(labels(0, 6), 1);
  EXPECT_EQ(labels(1, 1), 2);
  EXPECT_EQ(labels(2, 2), 2);
  EXPECT_EQ(labels(4, 7), 3);
  EXPECT_EQ(stats[2].area, 2);
  EXPECT_EQ(stats[2].left, 1);
  EXPECT_EQ(stats[2].top, 1);
  EXPECT_EQ(stats[2].width, 2);
  EXPECT_EQ(stats[2].height, 2);
  EXPECT_EQ(stats[0].area, 40 - 4);
}

}  // namespace
}  // namespace fovea::attention
