// Winner-takes-all planner (paper Section 4.1) and spread_lines. Expectations are worked out in
// the comments from the default scanner: V = 62.5 deg, N = 80 lines, uniform spacing
// 0.78125 deg, optical resolution 0.082 deg; the worked examples' WtaConfig (example_config()):
// sigma 0.8 deg (1.024 rows), threshold 0.3, margin 1.5 deg (wider than the default 0.4 so
// that margins show clearly in the numbers), the trim to unsmoothed rows a no-op for the flat blobs below.
//
// The smoothing kernel at sigma 1.024 rows has centre tap w0 ~ 0.386 and sum over one side
// (1 - w0) / 2 ~ 0.307, next tap w1 ~ 0.24. A blob of value v spanning many rows thus scores
// about v (w0 + 0.307) = 0.693 v in its edge rows and 0.307 v in the row just outside: with
// v = 0.8, edge rows score 0.55 (salient) and the rows outside 0.25 (not), so the salient run
// is exactly the blob's rows.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "fovea/core/errors.hpp"
#include "fovea/core/mirror_plan.hpp"
#include "fovea/core/saliency.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/core/units.hpp"
#include "fovea/planner/planner.hpp"

namespace fovea::planner {
namespace {

constexpr double kSpacingDeg = 62.5 / 80.0;  // uniform row and line spacing
constexpr double kTol = 1e-9;                // radians

// A map on the uniform grid of `rows` rows (the uniform frame's rows), all zero.
SaliencyMap uniform_map(const ScanGeometry& g, int rows = 80, int cols = 90) {
  SaliencyMap map;
  map.frame = 6;
  map.saliency = cv::Mat1f(rows, cols, 0.0f);
  for (int i = 0; i < rows; ++i) map.row_elevation_rad.push_back(g.uniform_elevation_rad(i, rows));
  return map;
}

void paint(SaliencyMap& map, int row0, int row1, int col0, int col1, float value) {
  map.saliency(cv::Range(row0, row1 + 1), cv::Range(col0, col1 + 1)).setTo(value);
}

// Elevation of the top (bottom) edge of uniform row i, degrees.
double row_top_deg(int i) { return 31.25 - i * kSpacingDeg; }
double row_bottom_deg(int i) { return 31.25 - (i + 1) * kSpacingDeg; }

// The region is uniform rows top_row..bottom_row grown by example_config()'s 1.5 deg margin.
void expect_rows_with_margin(const ElevationInterval& region, int top_row, int bottom_row) {
  EXPECT_NEAR(rad_to_deg(region.top_rad), row_top_deg(top_row) + 1.5, 1e-9);
  EXPECT_NEAR(rad_to_deg(region.bottom_rad), row_bottom_deg(bottom_row) - 1.5, 1e-9);
}

double min_gap(const std::vector<double>& el) {
  double gap = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < el.size(); ++i) gap = std::min(gap, el[i - 1] - el[i]);
  return gap;
}

int count_in(const std::vector<double>& el, const ElevationInterval& iv) {
  return static_cast<int>(std::count_if(el.begin(), el.end(), [&](double e) {
    return e <= iv.top_rad + kTol && e >= iv.bottom_rad - kTol;
  }));
}

// Every plan must satisfy the header's promises: check_plan and the optical resolution.
void expect_valid(const PlanResult& r, const ScanGeometry& g) {
  const auto why = check_plan(r.plan, g);
  EXPECT_FALSE(why.has_value()) << *why;
  EXPECT_TRUE(r.error.empty()) << r.error;
  const double min_spacing =
      std::min(deg_to_rad(g.config().optical_resolution_deg), g.fov_v_rad() / g.lines_per_frame());
  EXPECT_GE(min_gap(r.plan.elevation_rad), min_spacing - kTol);
}

WtaConfig example_config() {
  WtaConfig c;
  c.margin_deg = 1.5;
  return c;
}

std::unique_ptr<Planner> wta(WtaConfig c = example_config()) {
  PlannerConfig config;
  config.wta = c;
  return make_planner(config);
}

TEST(WtaPlanner, OneBlobGetsEveryLineInABandCoveringIt) {
  const ScanGeometry g;
  SaliencyMap map = uniform_map(g);
  paint(map, 30, 39, 20, 50, 0.8f);
  const PlanResult r = wta()->plan(map, g, 17);
  expect_valid(r, g);
  ASSERT_TRUE(r.salient);
  EXPECT_EQ(r.plan.kind, FrameKind::zoomed);
  EXPECT_EQ(r.plan.sequence, 17u);
  EXPECT_EQ(r.plan.source_uniform_frame, 6);
  ASSERT_EQ(r.regions.size(), 1u);
  // Rows 30..39 span [31.25 - 30 s, 31.25 - 40 s] = [7.8125, 0] deg; +-1.5 deg margin.
  const ElevationInterval band = r.regions[0];
  EXPECT_NEAR(rad_to_deg(band.top_rad), 7.8125 + 1.5, 1e-9);
  EXPECT_NEAR(rad_to_deg(band.bottom_rad), 0.0 - 1.5, 1e-9);
  for (int i = 30; i <= 39; ++i) {
    EXPECT_LE(deg_to_rad(row_top_deg(i)), band.top_rad + kTol);
    EXPECT_GE(deg_to_rad(row_bottom_deg(i)), band.bottom_rad - kTol);
  }
  EXPECT_EQ(count_in(r.plan.elevation_rad, band), 80);
  // 80 lines at the centres of equal cells of 10.8125 / 80 deg.
  const double cell_deg = 10.8125 / 80.0;
  EXPECT_NEAR(rad_to_deg(r.plan.elevation_rad.front()), 9.3125 - 0.5 * cell_deg, 1e-9);
  EXPECT_NEAR(rad_to_deg(r.plan.elevation_rad.back()), -1.5 + 0.5 * cell_deg, 1e-9);
  EXPECT_NEAR(rad_to_deg(min_gap(r.plan.elevation_rad)), cell_deg, 1e-9);
  ASSERT_EQ(r.row_score.size(), 80u);
  EXPECT_GE(r.row_score[30], 0.3f);
  EXPECT_GE(r.row_score[39], 0.3f);
  EXPECT_LT(r.row_score[29], 0.3f);
  EXPECT_LT(r.row_score[40], 0.3f);
  EXPECT_NEAR(r.row_score[35], 0.8f, 1e-4f);  // well inside the blob the filter keeps the value
  EXPECT_GE(r.compute_ms, 0.0);
}

TEST(WtaPlanner, DensityFollowsThePlan) {
  const ScanGeometry g;
  SaliencyMap map = uniform_map(g);
  paint(map, 30, 39, 20, 50, 0.8f);
  const PlanResult r = wta()->plan(map, g, 1);
  ASSERT_EQ(r.density_per_deg.size(), 80u);
  // The rows tile the field, so density times row height summed over rows counts every line.
  double total = 0.0;
  for (float d : r.density_per_deg) total += d * kSpacingDeg;
  EXPECT_NEAR(total, 80.0, 1e-3);
  // Outside the band: no lines. Inside: 80 lines over 10.8125 deg, 5 or 6 per row.
  EXPECT_EQ(r.density_per_deg[0], 0.0f);
  EXPECT_EQ(r.density_per_deg[79], 0.0f);
  for (int i = 30; i <= 39; ++i) {
    const double lines_in_row = r.density_per_deg[static_cast<std::size_t>(i)] * kSpacingDeg;
    EXPECT_TRUE(std::abs(lines_in_row - 5.0) < 1e-4 || std::abs(lines_in_row - 6.0) < 1e-4)
        << "row " << i << ": " << lines_in_row;
  }
}

TEST(WtaPlanner, NoSaliencyGivesTheUniformPlan) {
  const ScanGeometry g;
  SaliencyMap map = uniform_map(g);
  paint(map, 10, 20, 0, 89, 0.2f);  // everywhere below the threshold, even smoothed
  const PlanResult r = wta()->plan(map, g, 3);
  expect_valid(r, g);
  EXPECT_FALSE(r.salient);
  EXPECT_TRUE(r.regions.empty());
  EXPECT_EQ(r.plan.kind, FrameKind::uniform);
  EXPECT_EQ(r.plan.sequence, 3u);
  EXPECT_EQ(r.plan.source_uniform_frame, 6);
  EXPECT_EQ(r.plan.elevation_rad, uniform_plan(g).elevation_rad);
  // One line per row: 1 / 0.78125 = 1.28 lines per degree everywhere.
  ASSERT_EQ(r.density_per_deg.size(), 80u);
  for (float d : r.density_per_deg) EXPECT_NEAR(d, 1.28f, 1e-5f);
}

TEST(WtaPlanner, EmptyMapGivesTheUniformPlan) {
  const ScanGeometry g;
  SaliencyMap map;
  map.frame = 4;
  const PlanResult r = wta()->plan(map, g, 9);
  expect_valid(r, g);
  EXPECT_FALSE(r.salient);
  EXPECT_EQ(r.plan.elevation_rad, uniform_plan(g).elevation_rad);
  EXPECT_EQ(r.plan.source_uniform_frame, 4);
  EXPECT_TRUE(r.row_score.empty());
  EXPECT_TRUE(r.density_per_deg.empty());
}

TEST(WtaPlanner, LargestTotalWinsNotLargestPeak) {
  // Big weak blob: rows 10..29 at 0.45. Edge rows score 0.693 * 0.45 = 0.31 (salient), so the
  // run is rows 10..29, total ~ 20 * 0.45 - 2 * 0.307 * 0.45 = 8.72 (what leaks out is lost).
  // Small strong blob: rows 55..59 at 1.0, run 55..59 (the rows outside score 0.307 ~ threshold:
  // row 54's is 0.307 -> salient too), total <= 5 * 1.0 + leak < 6. The big one wins.
  const ScanGeometry g;
  SaliencyMap map = uniform_map(g);
  paint(map, 10, 29, 0, 10, 0.45f);
  paint(map, 55, 59, 40, 45, 1.0f);
  const PlanResult big_wins = wta()->plan(map, g, 1);
  expect_valid(big_wins, g);
  ASSERT_TRUE(big_wins.salient);

  // The sums decide: add up row_score over each salient run and compare with the winner.
  const auto runs = [](const std::vector<float>& score) {
    std::vector<std::pair<std::pair<int, int>, double>> out;
    for (int i = 0; i < static_cast<int>(score.size());) {
      if (score[static_cast<std::size_t>(i)] < 0.3f) {
        ++i;
        continue;
      }
      int j = i;
      double sum = 0.0;
      while (j < static_cast<int>(score.size()) && score[static_cast<std::size_t>(j)] >= 0.3f) {
        sum += score[static_cast<std::size_t>(j++)];
      }
      out.push_back({{i, j - 1}, sum});
      i = j;
    }
    return out;
  };
  auto r1 = runs(big_wins.row_score);
  ASSERT_EQ(r1.size(), 2u);
  EXPECT_GT(r1[0].second, r1[1].second);
  expect_rows_with_margin(big_wins.regions[0], r1[0].first.first, r1[0].first.second);
  EXPECT_GT(r1[0].second, 8.0);  // hand estimate 8.7
  EXPECT_LT(r1[1].second, 6.0);

  // Shrink the big blob to rows 18..29 at 0.4: edge rows score 0.28 (dropped), the run is
  // 19..28 with total ~ 12 * 0.4 - 2 * (0.28 + 0.123) ~ 4.0, below the small blob's ~5: the
  // small strong one wins now.
  map.saliency.setTo(0.0f);
  paint(map, 18, 29, 0, 10, 0.4f);
  paint(map, 55, 59, 40, 45, 1.0f);
  const PlanResult small_wins = wta()->plan(map, g, 2);
  expect_valid(small_wins, g);
  auto r2 = runs(small_wins.row_score);
  ASSERT_EQ(r2.size(), 2u);
  EXPECT_LT(r2[0].second, r2[1].second);
  // The strong blob's smoothed run reaches one row beyond it at each end (1.0 * 0.307 >= 0.3);
  // the band is trimmed back to the blob's own rows 55..59 (step 4).
  EXPECT_EQ(r2[1].first.first, 54);
  EXPECT_EQ(r2[1].first.second, 60);
  expect_rows_with_margin(small_wins.regions[0], 55, 59);
}

TEST(WtaPlanner, BlobAtTheTopOrBottomStaysInTheField) {
  const ScanGeometry g;
  const double half = 0.5 * g.fov_v_rad();
  {
    SaliencyMap map = uniform_map(g);
    paint(map, 0, 9, 0, 89, 0.9f);  // 7.8 deg + margin: long enough not to be widened
    const PlanResult r = wta()->plan(map, g, 1);
    expect_valid(r, g);
    ASSERT_TRUE(r.salient);
    // Reflecting border: row 0 keeps a high score; the band reaches the field's top exactly.
    EXPECT_DOUBLE_EQ(r.regions[0].top_rad, half);
    EXPECT_NEAR(rad_to_deg(r.regions[0].bottom_rad), row_bottom_deg(9) - 1.5, 1e-9);
    EXPECT_LT(r.plan.elevation_rad.front(), half);
  }
  {
    SaliencyMap map = uniform_map(g);
    paint(map, 70, 79, 0, 89, 0.9f);
    const PlanResult r = wta()->plan(map, g, 1);
    expect_valid(r, g);
    ASSERT_TRUE(r.salient);
    EXPECT_DOUBLE_EQ(r.regions[0].bottom_rad, -half);
    EXPECT_NEAR(rad_to_deg(r.regions[0].top_rad), row_top_deg(70) + 1.5, 1e-9);
    EXPECT_GT(r.plan.elevation_rad.back(), -half);
  }
}

TEST(WtaPlanner, TinyBlobIsWidenedToTheOpticalResolution) {
  // One row at 1.0: it scores w0 = 0.386 (salient), its neighbours 0.24 (not). Band: the row
  // (0.78125 deg) + 2 * 1.5 = 3.78 deg, too short for 80 lines at 0.082 deg (6.56 deg): widened
  // to 6.56 deg about the row's centre, -0.390625 deg.
  const ScanGeometry g;
  SaliencyMap map = uniform_map(g);
  paint(map, 40, 40, 30, 31, 1.0f);
  const PlanResult r = wta()->plan(map, g, 1);
  expect_valid(r, g);
  ASSERT_TRUE(r.salient);
  const ElevationInterval band = r.regions[0];
  EXPECT_NEAR(rad_to_deg(band.extent_rad()), 80 * 0.082, 1e-9);
  EXPECT_NEAR(rad_to_deg(0.5 * (band.top_rad + band.bottom_rad)), -0.390625, 1e-9);
  EXPECT_NEAR(rad_to_deg(min_gap(r.plan.elevation_rad)), 0.082, 1e-9);
  EXPECT_EQ(count_in(r.plan.elevation_rad, band), 80);
}

TEST(WtaPlanner, TinyBlobAtTheEdgeIsWidenedInward) {
  ScannerConfig c;
  c.optical_resolution_deg = 0.5;  // 80 lines need 40 deg
  const ScanGeometry g(c);
  SaliencyMap map = uniform_map(g);
  paint(map, 2, 2, 30, 31, 1.0f);
  const PlanResult r = wta()->plan(map, g, 1);
  expect_valid(r, g);
  EXPECT_DOUBLE_EQ(r.regions[0].top_rad, 0.5 * g.fov_v_rad());
  EXPECT_NEAR(rad_to_deg(r.regions[0].bottom_rad), 31.25 - 40.0, 1e-9);
  EXPECT_NEAR(rad_to_deg(min_gap(r.plan.elevation_rad)), 0.5, 1e-9);
}

TEST(WtaPlanner, OutsideShareSendsThatShareOutsideSplitByLength) {
  // Band [9.3125, -1.5] deg as in OneBlob. 0.2 * 80 = 16 lines outside: above 21.9375 deg,
  // below 29.75 deg -> round(16 * 21.9375 / 51.6875) = round(6.79) = 7 above, 9 below.
  const ScanGeometry g;
  SaliencyMap map = uniform_map(g);
  paint(map, 30, 39, 20, 50, 0.8f);
  WtaConfig c = example_config();
  c.outside_share = 0.2;
  const PlanResult r = wta(c)->plan(map, g, 1);
  expect_valid(r, g);
  const ElevationInterval band = r.regions[0];
  EXPECT_NEAR(rad_to_deg(band.top_rad), 9.3125, 1e-9);
  EXPECT_EQ(count_in(r.plan.elevation_rad, band), 64);
  const auto& el = r.plan.elevation_rad;
  EXPECT_EQ(std::count_if(el.begin(), el.end(), [&](double e) { return e > band.top_rad; }), 7);
  EXPECT_EQ(std::count_if(el.begin(), el.end(), [&](double e) { return e < band.bottom_rad; }), 9);
  // Evenly spread above: cells of 21.9375 / 7 deg from the field's top.
  EXPECT_NEAR(rad_to_deg(el[0]), 31.25 - 0.5 * 21.9375 / 7, 1e-9);
  EXPECT_NEAR(rad_to_deg(el[0] - el[1]), 21.9375 / 7, 1e-9);
}

TEST(WtaPlanner, StepLimitTakesTheFewestLinesFromTheBand) {
  // As above with max_line_step_deg = 1: above needs ceil(21.9375 / 1) = 22 lines, below
  // ceil(29.75) = 30, the band keeps 80 - 52 = 28 (10.8125 / 28 = 0.386 deg <= 1).
  ScannerConfig sc;
  sc.max_line_step_deg = 1.0;
  const ScanGeometry g(sc);
  SaliencyMap map = uniform_map(g);
  paint(map, 30, 39, 20, 50, 0.8f);
  WtaConfig c = example_config();
  c.outside_share = 0.2;
  const PlanResult r = wta(c)->plan(map, g, 1);
  expect_valid(r, g);
  const ElevationInterval band = r.regions[0];
  const auto& el = r.plan.elevation_rad;
  EXPECT_EQ(std::count_if(el.begin(), el.end(), [&](double e) { return e > band.top_rad; }), 22);
  EXPECT_EQ(std::count_if(el.begin(), el.end(), [&](double e) { return e < band.bottom_rad; }), 30);
  EXPECT_EQ(count_in(el, band), 28);

  // Without outside lines the step limit costs nothing: every line in the band.
  const PlanResult all_in = wta()->plan(map, g, 2);
  expect_valid(all_in, g);
  EXPECT_EQ(count_in(all_in.plan.elevation_rad, all_in.regions[0]), 80);
}

TEST(WtaPlanner, NanSaliencyCountsAsZero) {
  const ScanGeometry g;
  SaliencyMap clean = uniform_map(g);
  paint(clean, 30, 39, 20, 50, 0.8f);
  SaliencyMap dirty = uniform_map(g);
  paint(dirty, 30, 39, 20, 50, 0.8f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  paint(dirty, 0, 79, 0, 3, nan);     // NaN in every row (before the blob's columns)
  paint(dirty, 30, 39, 60, 61, nan);  // and inside the blob's rows
  paint(dirty, 70, 72, 0, 89, nan);   // whole rows NaN
  auto planner = wta();
  const PlanResult a = planner->plan(clean, g, 1);
  const PlanResult b = planner->plan(dirty, g, 1);
  expect_valid(b, g);
  EXPECT_EQ(a.plan.elevation_rad, b.plan.elevation_rad);
  EXPECT_EQ(a.row_score, b.row_score);

  SaliencyMap all_nan = uniform_map(g);
  all_nan.saliency.setTo(nan);
  const PlanResult c = planner->plan(all_nan, g, 1);
  expect_valid(c, g);
  EXPECT_FALSE(c.salient);
  EXPECT_EQ(c.plan.elevation_rad, uniform_plan(g).elevation_rad);
}

TEST(WtaPlanner, UsesTheRowElevationsNotTheRowIndex) {
  // 40 rows: 20 at 1 deg spacing from 30 deg down to 11 deg, then 20 at 0.5 deg from 10 deg
  // to 0.5 deg. Mean spacing 29.5 / 39 deg, sigma 1.06 rows: a 4-row blob at 0.8 is salient
  // in exactly its rows (edge 0.55, outside 0.25 as for 1.024 rows).
  const ScanGeometry g;
  SaliencyMap map;
  map.saliency = cv::Mat1f(40, 20, 0.0f);
  for (int i = 0; i < 20; ++i) map.row_elevation_rad.push_back(deg_to_rad(30.0 - i));
  for (int j = 0; j < 20; ++j) map.row_elevation_rad.push_back(deg_to_rad(10.0 - 0.5 * j));
  paint(map, 5, 8, 0, 5, 0.8f);  // 25 .. 22 deg, cells of +-0.5 deg
  auto planner = wta();
  const PlanResult coarse = planner->plan(map, g, 1);
  expect_valid(coarse, g);
  EXPECT_NEAR(rad_to_deg(coarse.regions[0].top_rad), 25.5 + 1.5, 1e-9);
  EXPECT_NEAR(rad_to_deg(coarse.regions[0].bottom_rad), 21.5 - 1.5, 1e-9);
  map.saliency.setTo(0.0f);
  paint(map, 30, 33, 0, 5, 0.8f);  // 5 .. 3.5 deg, cells of +-0.25 deg
  ScannerConfig sc;
  sc.optical_resolution_deg = 0.001;  // no widening: 80 lines fit in 0.75 deg
  const ScanGeometry g2(sc);
  const PlanResult fine = planner->plan(map, g2, 2);  // (5 deg, at 0.082 it would be widened)
  expect_valid(fine, g2);
  EXPECT_NEAR(rad_to_deg(fine.regions[0].top_rad), 5.25 + 1.5, 1e-9);
  EXPECT_NEAR(rad_to_deg(fine.regions[0].bottom_rad), 3.25 - 1.5, 1e-9);
  // The boundary between the two spacings (row 19 at 11 deg, row 20 at 10 deg) is 10.5 deg.
  map.saliency.setTo(0.0f);
  paint(map, 20, 20, 0, 5, 1.0f);
  WtaConfig c = example_config();
  c.row_filter_sigma_deg = 0.0;
  c.margin_deg = 0.0;
  c.threshold = 0.5;
  const PlanResult one_row = wta(c)->plan(map, g2, 3);
  expect_valid(one_row, g2);
  EXPECT_NEAR(rad_to_deg(one_row.regions[0].top_rad), 10.5, 1e-9);
  EXPECT_NEAR(rad_to_deg(one_row.regions[0].bottom_rad), 9.75, 1e-9);
}

TEST(WtaPlanner, BadMapIsReportedNotThrown) {
  const ScanGeometry g;
  SaliencyMap map = uniform_map(g);
  paint(map, 30, 39, 20, 50, 0.8f);
  map.row_elevation_rad.pop_back();
  auto planner = wta();
  const PlanResult r = planner->plan(map, g, 1);
  EXPECT_NE(r.error.find("80 rows but 79 row elevations"), std::string::npos) << r.error;
  EXPECT_FALSE(r.salient);
  EXPECT_EQ(r.plan.elevation_rad, uniform_plan(g).elevation_rad);
  EXPECT_FALSE(check_plan(r.plan, g).has_value());

  SaliencyMap flipped = uniform_map(g);
  paint(flipped, 30, 39, 20, 50, 0.8f);
  std::swap(flipped.row_elevation_rad[3], flipped.row_elevation_rad[4]);
  const PlanResult f = planner->plan(flipped, g, 1);
  EXPECT_NE(f.error.find("strictly decrease"), std::string::npos) << f.error;
  EXPECT_FALSE(f.salient);

  SaliencyMap nan_row = uniform_map(g);
  nan_row.row_elevation_rad[7] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(planner->plan(nan_row, g, 1).error.find("row 7"), std::string::npos);
}

TEST(WtaPlanner, RandomMapsAlwaysGiveValidPlans) {
  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int salient = 0;
  for (int trial = 0; trial < 400; ++trial) {
    ScannerConfig sc;
    sc.optical_resolution_deg = 0.01 + 0.6 * unit(rng);  // up to 0.61 (80 lines need 48.8 deg)
    const double uniform_spacing = 62.5 / 80;
    if (trial % 3 != 0) sc.max_line_step_deg = uniform_spacing * (1.0 + 2.0 * unit(rng));
    if (trial % 7 == 0) sc.max_line_step_deg = uniform_spacing;  // the tightest allowed
    const ScanGeometry g(sc);
    WtaConfig c = example_config();
    c.row_filter_sigma_deg = trial % 5 == 0 ? 0.0 : 3.0 * unit(rng);
    c.threshold = 0.05 + 0.9 * unit(rng);
    c.margin_deg = 5.0 * unit(rng);
    c.outside_share = trial % 2 == 0 ? 0.0 : 0.9 * unit(rng);
    c.merge_runs = trial % 3 == 2;
    const int rows = 1 + static_cast<int>(unit(rng) * 120);
    SaliencyMap map;
    map.saliency = cv::Mat1f(rows, 16, 0.0f);
    // Random, strictly decreasing elevations, partly beyond the field's edges.
    double e = deg_to_rad(35.0 * unit(rng));
    for (int i = 0; i < rows; ++i) {
      map.row_elevation_rad.push_back(e);
      e -= deg_to_rad(0.05 + 1.5 * unit(rng));
    }
    const int blobs = static_cast<int>(unit(rng) * 4);
    for (int b = 0; b < blobs; ++b) {
      const int r0 = static_cast<int>(unit(rng) * rows);
      const int r1 = std::min(rows - 1, r0 + static_cast<int>(unit(rng) * 20));
      paint(map, r0, r1, 0, 7, static_cast<float>(unit(rng)));
    }
    if (trial % 4 == 1) map.saliency(rows / 2, 3) = std::numeric_limits<float>::quiet_NaN();
    const PlanResult r = wta(c)->plan(map, g, static_cast<std::uint64_t>(trial));
    SCOPED_TRACE("trial " + std::to_string(trial));
    expect_valid(r, g);
    // The multi-region planner, alone and under prediction (two maps: a track is made, then
    // updated), must keep the same promises on the same maps.
    {
      PlannerConfig pc;
      pc.algorithm = "multi";
      pc.wta = c;
      pc.multi.max_regions = 1 + static_cast<int>(unit(rng) * 5);
      pc.multi.min_outside_share = trial % 3 == 0 ? 0.0 : 0.5 * unit(rng);
      pc.multi.min_weight_share = 0.3 * unit(rng);
      const PlanResult m = make_planner(pc)->plan(map, g, 1);
      expect_valid(m, g);
      EXPECT_EQ(m.salient, r.salient);
      EXPECT_LE(m.regions.size(), static_cast<std::size_t>(pc.multi.max_regions));
      pc.predict.enabled = true;
      pc.predict.widen_sigmas = 3.0 * unit(rng);
      if (trial % 2 == 0) pc.algorithm = "wta";
      auto predictor = make_planner(pc);
      SaliencyMap later = map;
      later.frame = map.frame + 2;
      expect_valid(predictor->plan(map, g, 2), g);
      PlanContext context;
      context.target_time_s = 0.5 * unit(rng);
      expect_valid(predictor->plan(later, g, 3, context), g);
    }
    ASSERT_EQ(r.row_score.size(), static_cast<std::size_t>(rows));
    ASSERT_EQ(r.density_per_deg.size(), static_cast<std::size_t>(rows));
    if (r.salient) {
      ++salient;
      ASSERT_EQ(r.regions.size(), 1u);
      const int in_band = count_in(r.plan.elevation_rad, r.regions[0]);
      if (c.outside_share == 0.0) {
        EXPECT_EQ(in_band, 80);
      }
      EXPECT_GE(in_band, 1);
    }
  }
  EXPECT_GT(salient, 100);  // the property was exercised on real bands
}

TEST(SpreadLines, TwoIntervalsShareByLength) {
  // [20, 10] and [0, -30] deg: 10 and 30 lines of 40, 1 deg cells.
  const std::vector<ElevationInterval> iv = {{deg_to_rad(20.0), deg_to_rad(10.0)},
                                             {deg_to_rad(0.0), deg_to_rad(-30.0)}};
  const auto el = spread_lines(iv, 40, deg_to_rad(0.082), deg_to_rad(31.25));
  ASSERT_EQ(el.size(), 40u);
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(rad_to_deg(el[i]), 19.5 - i, 1e-9);
  for (int i = 0; i < 30; ++i) EXPECT_NEAR(rad_to_deg(el[10 + i]), -0.5 - i, 1e-9);
  // Given bottom first, the result is the same (intervals are sorted).
  EXPECT_EQ(spread_lines({iv[1], iv[0]}, 40, deg_to_rad(0.082), deg_to_rad(31.25)), el);
}

TEST(SpreadLines, ShortIntervalsAreWidenedShiftedAndMerged) {
  const double r = deg_to_rad(0.1);
  const double half = deg_to_rad(31.25);
  // 10 lines in 0.1 deg need 1 deg: [1.45, 0.45] about 0.95, lines 1.40 .. 0.50.
  auto el = spread_lines({{deg_to_rad(1.0), deg_to_rad(0.9)}}, 10, r, half);
  ASSERT_EQ(el.size(), 10u);
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(rad_to_deg(el[i]), 1.4 - 0.1 * i, 1e-9);
  // At the top edge: shifted down to [31.25, 30.25], lines 31.2 .. 30.3.
  el = spread_lines({{deg_to_rad(31.25), deg_to_rad(31.2)}}, 10, r, half);
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(rad_to_deg(el[i]), 31.2 - 0.1 * i, 1e-9);
  // [1.0, 0.95] and [0.9, 0.85], 5 lines each: widened to [1.225, 0.725] and [1.125, 0.625],
  // which overlap; merged [1.225, 0.625] holds 10 lines in 0.6 deg, widened about 0.925 to
  // [1.425, 0.425]: lines 1.375 .. 0.475.
  el = spread_lines({{deg_to_rad(1.0), deg_to_rad(0.95)}, {deg_to_rad(0.9), deg_to_rad(0.85)}}, 10,
                    r, half);
  ASSERT_EQ(el.size(), 10u);
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(rad_to_deg(el[i]), 1.375 - 0.1 * i, 1e-9);
  // More lines than the field holds at r: spacing falls back to field / lines (uniform).
  el = spread_lines({{deg_to_rad(1.0), deg_to_rad(0.0)}}, 4, deg_to_rad(30.0), deg_to_rad(10.0));
  ASSERT_EQ(el.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(rad_to_deg(el[i]), 7.5 - 5.0 * i, 1e-9);
  EXPECT_TRUE(spread_lines({{1.0, 0.0}}, 0, r, half).empty());
}

TEST(SpreadLines, LargestRemainderSplit) {
  // Lengths 1, 2, 1.5 deg and 10 lines: shares 2.22, 4.44, 3.33 -> floors 2, 4, 3 and the
  // one left over to the largest remainder (0.44): 2, 5, 3.
  const std::vector<ElevationInterval> iv = {{deg_to_rad(10.0), deg_to_rad(9.0)},
                                             {deg_to_rad(5.0), deg_to_rad(3.0)},
                                             {deg_to_rad(0.0), deg_to_rad(-1.5)}};
  const auto el = spread_lines(iv, 10, deg_to_rad(0.01), deg_to_rad(31.25));
  ASSERT_EQ(el.size(), 10u);
  const auto in = [&](double top, double bottom) {
    return std::count_if(el.begin(), el.end(),
                         [&](double e) { return e < deg_to_rad(top) && e > deg_to_rad(bottom); });
  };
  EXPECT_EQ(in(10, 9), 2);
  EXPECT_EQ(in(5, 3), 5);
  EXPECT_EQ(in(0, -1.5), 3);
}

TEST(PlannerConfig, ValidateNamesTheFieldAndRange) {
  const auto field_of = [](auto mutate) {
    PlannerConfig c;
    mutate(c);
    try {
      c.validate();
    } catch (const ConfigError& e) {
      return e.field() + " | " + e.what();
    }
    return std::string("no error");
  };
  EXPECT_EQ(field_of([](PlannerConfig&) {}), "no error");
  auto m = field_of([](PlannerConfig& c) { c.wta.threshold = 0.0; });
  EXPECT_NE(m.find("planner.wta.threshold"), std::string::npos) << m;
  EXPECT_NE(m.find("(0, 1]"), std::string::npos) << m;
  m = field_of([](PlannerConfig& c) { c.wta.outside_share = 0.95; });
  EXPECT_NE(m.find("planner.wta.outside_share"), std::string::npos) << m;
  EXPECT_NE(m.find("[0, 0.9]"), std::string::npos) << m;
  m = field_of([](PlannerConfig& c) { c.wta.row_filter_sigma_deg = -1.0; });
  EXPECT_NE(m.find("planner.wta.row_filter_sigma_deg"), std::string::npos) << m;
  m = field_of([](PlannerConfig& c) { c.wta.margin_deg = std::nan(""); });
  EXPECT_NE(m.find("planner.wta.margin_deg"), std::string::npos) << m;
  m = field_of([](PlannerConfig& c) { c.algorithm = "greedy"; });
  EXPECT_NE(m.find("planner.algorithm"), std::string::npos) << m;
  EXPECT_NE(m.find("greedy"), std::string::npos) << m;
  EXPECT_NE(m.find("wta"), std::string::npos) << m;
}

TEST(PlannerFactory, MakesWtaAndRejectsUnknownNames) {
  const auto algorithms = planner_algorithms();
  ASSERT_EQ(algorithms.size(), 2u);
  EXPECT_EQ(algorithms[0].name, "wta");
  EXPECT_EQ(algorithms[1].name, "multi");
  EXPECT_FALSE(algorithms[0].description.empty());
  EXPECT_FALSE(algorithms[1].description.empty());
  EXPECT_EQ(make_planner(PlannerConfig{})->name(), "wta");
  PlannerConfig multi;
  multi.algorithm = "multi";
  EXPECT_EQ(make_planner(multi)->name(), "multi");
  multi.predict.enabled = true;
  EXPECT_EQ(make_planner(multi)->name(), "predict+multi");
  PlannerConfig bad;
  bad.algorithm = "nope";
  try {
    make_planner(bad);
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "planner.algorithm");
    EXPECT_NE(std::string(e.what()).find("wta"), std::string::npos);
  }
  PlannerConfig bad_wta;
  bad_wta.wta.margin_deg = 31.0;
  EXPECT_THROW(make_planner(bad_wta), ConfigError);
}

}  // namespace
}  // namespace fovea::planner

namespace fovea::planner {
namespace {

// Trim (step 4): a blob's rows at value 1 spread about 0.31 of their score onto the rows just
// outside; with threshold 0.25 those rows join the smoothed run, but their own maximum is 0, so
// the band is trimmed back to the blob's rows and then grown by the margin only.
TEST(WtaPlanner, TrimsTheSmoothedRunToRowsTheObjectReaches) {
  const ScanGeometry g;
  SaliencyMap map = uniform_map(g);
  paint(map, 30, 39, 10, 20, 1.0f);
  WtaConfig c;
  c.threshold = 0.25;
  c.margin_deg = 0.4;
  const PlanResult trimmed = wta(c)->plan(map, g, 1);
  ASSERT_TRUE(trimmed.salient);
  EXPECT_NEAR(rad_to_deg(trimmed.regions[0].top_rad), row_top_deg(30) + 0.4, 1e-9);
  EXPECT_NEAR(rad_to_deg(trimmed.regions[0].bottom_rad), row_bottom_deg(39) - 0.4, 1e-9);
}

// Step 3's merge (merge_runs), default margin 0.4 deg. Two 4-row blobs at 1.0, rows 36-39 and
// 43-46 (3.125 deg each, as fast-pan's pedestrian and robot): smoothed runs 35-40 and 42-47
// (row 41 scores about 0.12), equal totals, so the upper one wins. Alone its band, 3.125 + 0.8
// deg, is widened to the 6.56 deg its 80 lines need: 3.125 deg of salient rows in 6.56 deg,
// 0.48 per degree. One band over both: rows 36-46 + 2 x 0.4 = 9.39 deg holding 6.25 deg, 0.67
// per degree, so it is served instead and about 53 lines fall on the blobs' rows, not 38.
TEST(WtaPlanner, MergeRunsServesTwoShortNearbyRunsWithOneBand) {
  const ScanGeometry g;
  SaliencyMap map = uniform_map(g);
  paint(map, 36, 39, 10, 20, 1.0f);
  paint(map, 43, 46, 50, 60, 1.0f);
  const ElevationInterval upper{deg_to_rad(row_top_deg(36)), deg_to_rad(row_bottom_deg(39))};
  const ElevationInterval lower{deg_to_rad(row_top_deg(43)), deg_to_rad(row_bottom_deg(46))};
  WtaConfig c;
  const PlanResult alone = wta(c)->plan(map, g, 1);
  expect_valid(alone, g);
  ASSERT_EQ(alone.regions.size(), 1u);
  EXPECT_NEAR(rad_to_deg(alone.regions[0].extent_rad()), 80 * 0.082, 1e-9);
  EXPECT_EQ(count_in(alone.plan.elevation_rad, lower), 0);
  const int alone_on_blobs =
      count_in(alone.plan.elevation_rad, upper) + count_in(alone.plan.elevation_rad, lower);
  EXPECT_NEAR(alone_on_blobs, 80 * 3.125 / 6.56, 1.0);

  c.merge_runs = true;
  const PlanResult merged = wta(c)->plan(map, g, 1);
  expect_valid(merged, g);
  ASSERT_EQ(merged.regions.size(), 1u);
  EXPECT_NEAR(rad_to_deg(merged.regions[0].top_rad), row_top_deg(36) + 0.4, 1e-9);
  EXPECT_NEAR(rad_to_deg(merged.regions[0].bottom_rad), row_bottom_deg(46) - 0.4, 1e-9);
  const int merged_on_blobs =
      count_in(merged.plan.elevation_rad, upper) + count_in(merged.plan.elevation_rad, lower);
  EXPECT_NEAR(merged_on_blobs, 80 * 6.25 / (11 * kSpacingDeg + 0.8), 1.0);
  EXPECT_GT(merged_on_blobs, alone_on_blobs + 10);
  EXPECT_GT(count_in(merged.plan.elevation_rad, lower), 20);
}

// Where merging would spend degrees on nothing, the winner alone stays (merge_runs on).
TEST(WtaPlanner, MergeRunsKeepsAWinnerThatFillsItsBandOrIsFarFromTheOthers) {
  const ScanGeometry g;
  const auto same_band = [&](const SaliencyMap& map) {
    WtaConfig on;
    on.merge_runs = true;
    const PlanResult merged = wta(on)->plan(map, g, 1);
    const PlanResult paper = wta(WtaConfig{})->plan(map, g, 1);
    expect_valid(merged, g);
    ASSERT_EQ(merged.regions.size(), 1u);
    ASSERT_EQ(paper.regions.size(), 1u);
    EXPECT_EQ(merged.regions[0].top_rad, paper.regions[0].top_rad);
    EXPECT_EQ(merged.regions[0].bottom_rad, paper.regions[0].bottom_rad);
    EXPECT_EQ(merged.plan.elevation_rad, paper.plan.elevation_rad);
  };
  {
    // A 12-row winner (9.375 + 0.8 deg, no widening: 0.92 per degree) 3 rows above a 4-row
    // run: one band over rows 30-48 holds 12.5 deg in 15.6 deg, 0.80 per degree.
    SaliencyMap map = uniform_map(g);
    paint(map, 30, 41, 10, 20, 1.0f);
    paint(map, 45, 48, 50, 60, 1.0f);
    SCOPED_TRACE("long winner");
    same_band(map);
  }
  {
    // Two 4-row blobs 26 rows apart: 6.25 deg in 27.3 deg (0.23) against 0.48 alone.
    SaliencyMap map = uniform_map(g);
    paint(map, 20, 23, 10, 20, 1.0f);
    paint(map, 50, 53, 50, 60, 1.0f);
    SCOPED_TRACE("far apart");
    same_band(map);
  }
  {
    // A one-row blip (a noise run, row maximum 1.0) 6 rows below a 5-row winner: rows 35-45
    // would hold 4.7 deg in 9.4 deg (0.50) against the winner's 3.9 deg in 6.56 deg (0.60).
    SaliencyMap map = uniform_map(g);
    paint(map, 35, 39, 10, 20, 1.0f);
    paint(map, 45, 45, 50, 52, 1.0f);
    SCOPED_TRACE("noise run");
    same_band(map);
  }
}

TEST(WtaPlanner, DefaultMarginIsAboutHalfAUniformSpacing) {
  EXPECT_NEAR(WtaConfig{}.margin_deg, 0.5 * kSpacingDeg, 0.05);
}

}  // namespace
}  // namespace fovea::planner
