// Multi-region planner and prediction. Default scanner: V = 62.5 deg, N = 80 lines, uniform
// spacing 0.78125 deg; maps on the uniform grid of 80 rows (row i's cell
// [31.25 - (i + 1) 0.78125, 31.25 - i 0.78125] deg).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "fovea/core/errors.hpp"
#include "fovea/core/mirror_plan.hpp"
#include "fovea/core/units.hpp"
#include "fovea/planner/planner.hpp"

namespace fovea::planner {
namespace {

constexpr double kSpacingDeg = 62.5 / 80.0;
constexpr double kTol = 1e-9;

SaliencyMap grid_map(const ScanGeometry& g, std::uint64_t frame) {
  SaliencyMap map;
  map.frame = frame;
  map.saliency = cv::Mat1f(80, 60, 0.0f);
  for (int i = 0; i < 80; ++i) map.row_elevation_rad.push_back(g.uniform_elevation_rad(i, 80));
  return map;
}

void paint_rows(SaliencyMap& map, int row0, int row1, float value) {
  map.saliency(cv::Range(row0, row1 + 1), cv::Range(10, 40)).setTo(value);
}

int count_in(const std::vector<double>& el, const ElevationInterval& iv) {
  return static_cast<int>(std::count_if(el.begin(), el.end(), [&](double e) {
    return e <= iv.top_rad + kTol && e >= iv.bottom_rad - kTol;
  }));
}

void expect_valid(const PlanResult& r, const ScanGeometry& g) {
  const auto why = check_plan(r.plan, g);
  EXPECT_FALSE(why.has_value()) << *why;
  EXPECT_TRUE(r.error.empty()) << r.error;
}

double centre_deg(const ElevationInterval& iv) {
  return rad_to_deg(0.5 * (iv.top_rad + iv.bottom_rad));
}

PlannerConfig multi_config() {
  PlannerConfig c;
  c.algorithm = "multi";
  c.wta.margin_deg = 1.5;
  c.multi.min_outside_share = 0.1;
  return c;
}

// Blob A: rows 10..19 ([23.4375, 15.625] deg), blob B: rows 50..54 ([-7.8125, -11.71875] deg),
// both 0.8. Bands with the 1.5 deg margin: A [24.9375, 14.125], B [-6.3125, -13.21875].
// Outside: round(0.1 * 80) = 8 lines over the gaps 6.3125 (top), 20.4375 (middle) and
// 18.03125 (bottom) deg of 44.78125: shares 1.128, 3.651, 3.221 -> 1, 4 (largest remainder),
// 3. The 72 others split by the runs' totals of smoothed score.
TEST(MultiPlanner, TwoBlobsBothGetLinesInProportionToTheirScore) {
  const ScanGeometry g;
  SaliencyMap map = grid_map(g, 4);
  paint_rows(map, 10, 19, 0.8f);
  paint_rows(map, 50, 54, 0.8f);
  const PlanResult r = make_planner(multi_config())->plan(map, g, 9);
  expect_valid(r, g);
  ASSERT_TRUE(r.salient);
  ASSERT_EQ(r.regions.size(), 2u);
  EXPECT_NEAR(rad_to_deg(r.regions[0].top_rad), 24.9375, 1e-9);
  EXPECT_NEAR(rad_to_deg(r.regions[0].bottom_rad), 14.125, 1e-9);
  EXPECT_NEAR(rad_to_deg(r.regions[1].top_rad), -6.3125, 1e-9);
  EXPECT_NEAR(rad_to_deg(r.regions[1].bottom_rad), -13.21875, 1e-9);
  const int in_a = count_in(r.plan.elevation_rad, r.regions[0]);
  const int in_b = count_in(r.plan.elevation_rad, r.regions[1]);
  EXPECT_EQ(in_a + in_b, 72);
  double total_a = 0, total_b = 0;
  for (int i = 10; i <= 19; ++i) total_a += r.row_score[static_cast<std::size_t>(i)];
  for (int i = 50; i <= 54; ++i) total_b += r.row_score[static_cast<std::size_t>(i)];
  const double expected_a = 72.0 * total_a / (total_a + total_b);
  EXPECT_LE(std::abs(in_a - expected_a), 1.0);  // largest remainder: within one line
  // The outside lines: 1 above A, 4 between, 3 below B.
  EXPECT_EQ(count_in(r.plan.elevation_rad, {deg_to_rad(31.25), r.regions[0].top_rad}), 1);
  EXPECT_EQ(count_in(r.plan.elevation_rad, {r.regions[0].bottom_rad, r.regions[1].top_rad}), 4);
  EXPECT_EQ(count_in(r.plan.elevation_rad, {r.regions[1].bottom_rad, deg_to_rad(-31.25)}), 3);

  // The paper's planner serves only the winner: B gets no line.
  PlannerConfig wta = multi_config();
  wta.algorithm = "wta";
  const PlanResult w = make_planner(wta)->plan(map, g, 9);
  ASSERT_EQ(w.regions.size(), 1u);
  EXPECT_EQ(count_in(w.plan.elevation_rad, r.regions[1]), 0);
}

TEST(MultiPlanner, WeakRunsAndRegionsBeyondTheLimitAreDropped) {
  const ScanGeometry g;
  SaliencyMap map = grid_map(g, 4);
  paint_rows(map, 10, 19, 0.9f);  // strong
  paint_rows(map, 40, 44, 0.9f);  // about half A's total
  paint_rows(map, 70, 70, 0.5f);  // one weak row: well under 15% of A's total
  PlannerConfig c = multi_config();
  c.wta.margin_deg = 0.0;
  c.wta.row_filter_sigma_deg = 0.0;
  const PlanResult r = make_planner(c)->plan(map, g, 1);
  expect_valid(r, g);
  ASSERT_EQ(r.regions.size(), 2u);  // row 70: total 0.5 < 0.15 * 9
  EXPECT_NEAR(rad_to_deg(r.regions[1].top_rad), 31.25 - 40 * kSpacingDeg, 1e-9);
  c.multi.max_regions = 1;
  const PlanResult one = make_planner(c)->plan(map, g, 1);
  ASSERT_EQ(one.regions.size(), 1u);
  EXPECT_NEAR(rad_to_deg(one.regions[0].top_rad), 31.25 - 10 * kSpacingDeg, 1e-9);
}

TEST(MultiPlanner, StepLimitFillsTheGapsBetweenRegions) {
  ScannerConfig sc;
  sc.max_line_step_deg = 2.0;
  const ScanGeometry g(sc);
  SaliencyMap map = grid_map(g, 4);
  paint_rows(map, 5, 9, 0.8f);
  paint_rows(map, 60, 64, 0.8f);
  PlannerConfig c = multi_config();
  c.multi.min_outside_share = 0.0;
  const PlanResult r = make_planner(c)->plan(map, g, 1);
  expect_valid(r, g);  // check_plan includes the step limit
  ASSERT_EQ(r.regions.size(), 2u);
  const double gap_deg = rad_to_deg(r.regions[0].bottom_rad - r.regions[1].top_rad);
  // The gap between the regions needs ceil(gap / 2 deg) lines.
  EXPECT_GE(count_in(r.plan.elevation_rad, {r.regions[0].bottom_rad, r.regions[1].top_rad}),
            static_cast<int>(std::ceil(gap_deg / 2.0)) - 1);
}

// A region too short for its lines at the optical resolution is widened about its centre into
// the gaps beside it, which keep their lines outside it (they used to be merged with it, and
// every line went uniformly over the whole field).
TEST(MultiPlanner, ANarrowRegionIsWidenedIntoTheGapsNotMergedWithThem) {
  const ScanGeometry g;  // 80 lines, optical resolution 0.082 deg
  SaliencyMap map = grid_map(g, 4);
  paint_rows(map, 38, 40, 0.9f);  // [1.5625, -0.78125] deg: 2.34 deg
  PlannerConfig c = multi_config();
  c.wta.margin_deg = 0.0;
  c.wta.row_filter_sigma_deg = 0.0;
  c.multi.min_outside_share = 0.05;  // 4 lines outside, 76 in the region: 6.232 deg needed
  const PlanResult r = make_planner(c)->plan(map, g, 1);
  expect_valid(r, g);
  ASSERT_EQ(r.regions.size(), 1u);
  const double centre = 0.5 * (1.5625 - 0.78125);
  EXPECT_NEAR(rad_to_deg(r.regions[0].top_rad), centre + 0.5 * 76 * 0.082, 1e-6);
  EXPECT_NEAR(rad_to_deg(r.regions[0].bottom_rad), centre - 0.5 * 76 * 0.082, 1e-6);
  EXPECT_EQ(count_in(r.plan.elevation_rad, r.regions[0]), 76);
  EXPECT_EQ(count_in(r.plan.elevation_rad, {deg_to_rad(31.25), r.regions[0].top_rad}) +
                count_in(r.plan.elevation_rad, {r.regions[0].bottom_rad, deg_to_rad(-31.25)}),
            4);
  for (std::size_t i = 1; i < r.plan.elevation_rad.size(); ++i) {
    EXPECT_GE(rad_to_deg(r.plan.elevation_rad[i - 1] - r.plan.elevation_rad[i]), 0.082 - 1e-9);
  }
}

TEST(MultiPlanner, ValidateNamesTheField) {
  PlannerConfig c = multi_config();
  c.multi.max_regions = 0;
  try {
    c.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "planner.multi.max_regions");
  }
  c = multi_config();
  c.multi.min_outside_share = 0.95;
  EXPECT_THROW(c.validate(), ConfigError);
  c = multi_config();
  c.predict.widen_sigmas = -1.0;
  try {
    c.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "planner.predict.widen_sigmas");
  }
}

TEST(FrameMidTime, FollowsTheScanTiming) {
  ScannerConfig sc;
  sc.flyback_s = 0.002;  // 76 lines of 0.5 ms after 2 ms
  const ScanGeometry g(sc);
  EXPECT_NEAR(frame_mid_time_s(g, 3), 3 * 0.04 + 0.002 + 38 * 0.0005, 1e-12);
}

// A blob of 8 rows moving down one row (0.78125 deg) per uniform frame (every 80 ms):
// -9.765625 deg/s. Planned for the zoomed frame 120 ms after the map (pipeline depth 1), the
// object will be 1.171875 deg lower than in the map. Margin 0 and no widening, so the bands
// show the prediction alone.
TEST(Prediction, PredictedBandLeadsAMovingBlob) {
  const ScanGeometry g;
  PlannerConfig c;
  c.wta.margin_deg = 0.0;
  c.predict.enabled = true;
  c.predict.widen_sigmas = 0.0;
  auto predictor = make_planner(c);
  PlannerConfig plain = c;
  plain.predict.enabled = false;
  auto wta = make_planner(plain);
  PlanResult predicted, now;
  double blob_centre_deg = 0.0;
  for (int k = 0; k < 12; ++k) {
    SaliencyMap map = grid_map(g, 2 * static_cast<std::uint64_t>(k));
    paint_rows(map, 20 + k, 27 + k, 0.9f);
    blob_centre_deg = 31.25 - (24 + k) * kSpacingDeg;  // centre of rows 20+k .. 27+k
    PlanContext context;
    context.map_time_s = 0.08 * k;
    context.target_time_s = 0.08 * k + 0.12;
    predicted = predictor->plan(map, g, 1, context);
    now = wta->plan(map, g, 1);
    expect_valid(predicted, g);
  }
  ASSERT_EQ(predicted.regions.size(), 1u);
  ASSERT_EQ(now.regions.size(), 1u);
  const double target_centre_deg = blob_centre_deg - 1.171875;
  EXPECT_NEAR(centre_deg(now.regions[0]), blob_centre_deg, 1e-6);
  // The predicted band is below the blob, by the 1.17 deg it will move (rows quantise the band
  // to half a row either way at each end).
  EXPECT_LT(centre_deg(predicted.regions[0]), blob_centre_deg - 0.5);
  EXPECT_NEAR(centre_deg(predicted.regions[0]), target_centre_deg, 0.5 * kSpacingDeg + 1e-6);
  EXPECT_NEAR(rad_to_deg(predicted.regions[0].extent_rad()), 8 * kSpacingDeg, kSpacingDeg + 1e-6);
}

// A new track knows nothing of its rate (sigma 10 deg/s): predicted 120 ms ahead, each end's
// sigma grows by sqrt(1.25 (0.12^2 * 100 + 100 * 0.12^4 / 4)) = 1.344 deg (centre and half the
// extent, accel sigma 10 deg/s^2). widen_sigmas 1 grows the band by that at each end, rows
// quantising it to within one row.
TEST(Prediction, BandIsWidenedByThePredictionsUncertainty) {
  const ScanGeometry g;
  PlannerConfig c;
  c.wta.margin_deg = 0.0;
  c.predict.enabled = true;
  c.predict.widen_sigmas = 1.0;
  SaliencyMap map = grid_map(g, 10);
  paint_rows(map, 30, 39, 0.9f);
  const PlanResult r = make_planner(c)->plan(map, g, 1);
  expect_valid(r, g);
  ASSERT_EQ(r.regions.size(), 1u);
  const double grown_deg = rad_to_deg(r.regions[0].extent_rad()) - 10 * kSpacingDeg;
  EXPECT_NEAR(grown_deg, 2 * 1.344, 2 * kSpacingDeg);
  EXPECT_GT(grown_deg, 1.5);
  EXPECT_NEAR(centre_deg(r.regions[0]), 31.25 - 35 * kSpacingDeg, 0.5 * kSpacingDeg + 1e-6);
  // Capped by max_widen_deg.
  c.predict.max_widen_deg = 0.0;
  const PlanResult capped = make_planner(c)->plan(map, g, 1);
  EXPECT_NEAR(rad_to_deg(capped.regions[0].extent_rad()), 10 * kSpacingDeg, 1e-6);
}

TEST(Prediction, TwoMovingBlobsAreTrackedSeparately) {
  const ScanGeometry g;
  PlannerConfig c = multi_config();
  c.wta.margin_deg = 0.0;
  c.multi.min_outside_share = 0.0;
  c.predict.enabled = true;
  c.predict.widen_sigmas = 0.0;
  auto predictor = make_planner(c);
  PlanResult r;
  for (int k = 0; k < 12; ++k) {  // A moves down a row per map, B up a row per map
    SaliencyMap map = grid_map(g, 2 * static_cast<std::uint64_t>(k));
    paint_rows(map, 5 + k, 10 + k, 0.9f);
    paint_rows(map, 70 - k, 75 - k, 0.9f);
    PlanContext context;
    context.map_time_s = 0.08 * k;
    context.target_time_s = 0.08 * k + 0.12;
    r = predictor->plan(map, g, 1, context);
    expect_valid(r, g);
  }
  ASSERT_EQ(r.regions.size(), 2u);
  const double a_now = 31.25 - (8 + 11) * kSpacingDeg;   // centre of rows 16..21
  const double b_now = 31.25 - (73 - 11) * kSpacingDeg;  // centre of rows 59..64 + 0.5
  EXPECT_NEAR(centre_deg(r.regions[0]), a_now - 1.171875, 0.5 * kSpacingDeg + 1e-6);
  EXPECT_NEAR(centre_deg(r.regions[1]), b_now + 1.171875, 0.5 * kSpacingDeg + 1e-6);
}

}  // namespace
}  // namespace fovea::planner
