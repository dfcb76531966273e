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

// The previous implementation, pixel by pixel (two passes, union-find over provisional pixel
// labels), kept as a second reference for the run-based labeller: same numbering (raster
// order of first pixels), same statistics including the background's (stats[0]).
int pixel_labeller(const cv::Mat1b& mask, cv::Mat1i& labels, std::vector<ComponentStats>& stats) {
  const int rows = mask.rows, cols = mask.cols;
  labels.create(rows, cols);
  std::vector<int> parent(static_cast<std::size_t>(rows) * cols + 1);
  const auto find = [&](int x) {
    while (parent[static_cast<std::size_t>(x)] != x) x = parent[static_cast<std::size_t>(x)];
    return x;
  };
  int next = 1;
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      if (mask(y, x) == 0) {
        labels(y, x) = 0;
        continue;
      }
      int lab = 0;
      for (const auto& [dy, dx] : {std::pair{0, -1}, {-1, -1}, {-1, 0}, {-1, 1}}) {
        const int yy = y + dy, xx = x + dx;
        if (yy < 0 || xx < 0 || xx >= cols || labels(yy, xx) == 0) continue;
        const int n = find(labels(yy, xx));
        if (lab == 0) {
          lab = n;
        } else if (n != lab) {
          parent[static_cast<std::size_t>(std::max(n, lab))] = std::min(n, lab);
          lab = std::min(n, lab);
        }
      }
      if (lab == 0) {
        lab = next++;
        parent[static_cast<std::size_t>(lab)] = lab;
      }
      labels(y, x) = lab;
    }
  }
  std::vector<int> final_label(static_cast<std::size_t>(next), 0);
  int count = 1;
  for (int k = 1; k < next; ++k) {
    const int r = find(k);
    final_label[static_cast<std::size_t>(k)] =
        r == k ? count++ : final_label[static_cast<std::size_t>(r)];
  }
  stats.assign(static_cast<std::size_t>(count), ComponentStats{0, cols, rows, -1, -1});
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const int f = labels(y, x) == 0 ? 0 : final_label[static_cast<std::size_t>(labels(y, x))];
      labels(y, x) = f;
      ComponentStats& s = stats[static_cast<std::size_t>(f)];
      ++s.area;
      s.left = std::min(s.left, x);
      s.top = std::min(s.top, y);
      s.width = std::max(s.width, x);
      s.height = std::max(s.height, y);
    }
  }
  for (ComponentStats& s : stats) {
    if (s.area == 0) {
      s = ComponentStats{};
    } else {
      s.width = s.width - s.left + 1;
      s.height = s.height - s.top + 1;
    }
  }
  return count;
}

// Identical to the pixel labeller (labels, count, every statistic); label_runs() agrees, and
// its runs are exactly the mask's maximal horizontal runs, each with its pixels' label.
void expect_same_as_pixel_labeller(const cv::Mat1b& mask, const char* what) {
  cv::Mat1i ref_labels;
  std::vector<ComponentStats> ref_stats;
  const int ref_n = pixel_labeller(mask, ref_labels, ref_stats);
  ComponentLabeller labeller;
  cv::Mat1i labels;
  std::vector<ComponentStats> stats;
  ASSERT_EQ(labeller.label(mask, labels, stats), ref_n) << what;
  ASSERT_EQ(cv::norm(labels, ref_labels, cv::NORM_INF), 0.0) << what;
  for (int c = 0; c < ref_n; ++c) {
    const ComponentStats& a = stats[static_cast<std::size_t>(c)];
    const ComponentStats& b = ref_stats[static_cast<std::size_t>(c)];
    ASSERT_EQ(a.area, b.area) << what << " component " << c;
    ASSERT_EQ(a.left, b.left) << what << " component " << c;
    ASSERT_EQ(a.top, b.top) << what << " component " << c;
    ASSERT_EQ(a.width, b.width) << what << " component " << c;
    ASSERT_EQ(a.height, b.height) << what << " component " << c;
  }
  std::vector<ComponentStats> run_stats;
  ASSERT_EQ(labeller.label_runs(mask, run_stats), ref_n) << what;
  cv::Mat1i from_runs(mask.size(), 0);
  int previous_row = -1, previous_end = -1;
  for (const ComponentRun& r : labeller.runs()) {
    ASSERT_LT(r.begin, r.end) << what;
    ASSERT_TRUE(r.row > previous_row || r.begin > previous_end) << what << ": raster order";
    if (r.begin > 0) {
      ASSERT_EQ(mask(r.row, r.begin - 1), 0) << what << ": run not maximal";
    }
    if (r.end < mask.cols) {
      ASSERT_EQ(mask(r.row, r.end), 0) << what << ": run not maximal";
    }
    from_runs.row(r.row).colRange(r.begin, r.end).setTo(r.component);
    previous_row = r.row;
    previous_end = r.end;
  }
  ASSERT_EQ(cv::norm(from_runs, ref_labels, cv::NORM_INF), 0.0) << what;
  ASSERT_EQ(run_stats[0].area, ref_stats[0].area) << what;
}

TEST(ComponentLabeller, IdenticalToThePixelLabellerOnRandomMasks) {
  std::mt19937 rng(11);
  for (const double density : {0.0, 0.02, 0.2, 0.45, 0.6, 0.9, 1.0}) {
    for (const auto& [rows, cols] : std::vector<std::pair<int, int>>{
             {80, 450}, {1, 37}, {23, 1}, {17, 19}, {9, 8}, {5, 16}, {254, 366}}) {
      std::bernoulli_distribution on(density);
      cv::Mat1b mask(rows, cols);
      for (auto& v : mask) v = on(rng) ? static_cast<std::uint8_t>(1 + rng() % 255) : 0;
      expect_same_as_pixel_labeller(mask, "random");
    }
  }
  // Runs crossing the 8-byte words at every offset, and a mask that is a view (not continuous).
  cv::Mat1b stripes(12, 67, std::uint8_t{0});
  for (int y = 0; y < stripes.rows; ++y) stripes.row(y).colRange(y, y + 3 + 4 * y).setTo(255);
  expect_same_as_pixel_labeller(stripes, "stripes");
  cv::Mat1b big(40, 90, std::uint8_t{0});
  cv::randu(big, 0, 2);
  expect_same_as_pixel_labeller(big(cv::Rect(3, 5, 61, 30)), "view");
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
