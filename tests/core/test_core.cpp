#include <gtest/gtest.h>

#include <cmath>

#include "fovea/core/errors.hpp"
#include "fovea/core/geometry.hpp"
#include "fovea/core/mirror_plan.hpp"
#include "fovea/core/saliency.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/core/units.hpp"

namespace fovea {
namespace {

TEST(ScanGeometry, DefaultsFollowThePaper) {
  const ScanGeometry g;
  EXPECT_EQ(g.samples_per_frame(), 40000);   // 1 MHz at 25 Hz
  EXPECT_EQ(g.samples_per_line(), 500);      // 1 MHz / (2 * 1 kHz)
  EXPECT_EQ(g.lines_per_frame(), 80);        // 40 ms / 0.5 ms
  EXPECT_EQ(g.active_samples_per_line(), 450);
  EXPECT_EQ(g.first_active_sample(), 25);
  EXPECT_DOUBLE_EQ(g.line_period_s(), 0.0005);
}

TEST(ScanGeometry, ActiveWindowSpansExactlyTheField) {
  const ScanGeometry g;
  const int first = g.first_active_sample();
  const int last = first + g.active_samples_per_line() - 1;
  // The active window's edges (half a sample beyond the outermost centres) are +-fov/2.
  const double half_step = 0.5 * kPi / g.samples_per_line();
  const double edge = g.amplitude_rad() * std::sin(0.5 * kPi * 450.0 / 500.0);
  EXPECT_NEAR(edge, 0.5 * g.fov_h_rad(), 1e-12);
  EXPECT_GT(g.sample_azimuth_rad(first, true), -0.5 * g.fov_h_rad());
  EXPECT_LT(g.sample_azimuth_rad(first, true), 0.5 * g.fov_h_rad());
  EXPECT_NEAR(g.sample_azimuth_rad(first, true), -g.sample_azimuth_rad(last, true), 1e-12);
  (void)half_step;
}

TEST(ScanGeometry, SinusoidIsDensestNearTurnarounds) {
  const ScanGeometry g;
  const int first = g.first_active_sample();
  const int mid = g.samples_per_line() / 2;
  const double edge_step = std::abs(g.sample_azimuth_rad(first + 1, true) -
                                    g.sample_azimuth_rad(first, true));
  const double centre_step = std::abs(g.sample_azimuth_rad(mid, true) -
                                      g.sample_azimuth_rad(mid - 1, true));
  EXPECT_LT(edge_step, 0.2 * centre_step);
  // Left to right: azimuth decreases along the line (azimuth grows to the left).
  EXPECT_GT(g.sample_azimuth_rad(first, true), g.sample_azimuth_rad(first + 1, true));
  EXPECT_LT(g.sample_azimuth_rad(first, false), g.sample_azimuth_rad(first + 1, false));
}

TEST(ScanGeometry, TimingAndDirectionsAlternate) {
  const ScanGeometry g;
  EXPECT_DOUBLE_EQ(g.frame_start_s(3), 0.12);
  EXPECT_NEAR(g.sample_time_s(1, 2, 0), 0.04 + 2 * 0.0005 + 0.5e-6, 1e-12);
  EXPECT_NE(g.sweeps_left_to_right(0, 0), g.sweeps_left_to_right(0, 1));
  EXPECT_EQ(g.sweeps_left_to_right(0, 0), g.sweeps_left_to_right(1, 0));  // 80 lines: even
}

TEST(ScanGeometry, FlybackTakesLines) {
  ScannerConfig c;
  c.flyback_s = 0.001;
  const ScanGeometry g(c);
  EXPECT_EQ(g.lines_per_frame(), 78);
  EXPECT_NEAR(g.line_start_s(0, 0), 0.001, 1e-12);
}

TEST(ScannerConfig, BadValuesNameTheField) {
  ScannerConfig c;
  c.fov_h_deg = -3;
  try {
    c.validate();
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "scanner.fov_h_deg");
    EXPECT_NE(std::string(e.what()).find("(0, 180]"), std::string::npos);
  }
  ScannerConfig odd;
  odd.mirror_frequency_hz = 1234.5;
  EXPECT_THROW(odd.validate(), ConfigError);
  ScannerConfig nan;
  nan.blanking_share = std::nan("");
  EXPECT_THROW(nan.validate(), ConfigError);
  ScannerConfig fly;
  fly.flyback_s = 0.05;
  EXPECT_THROW(fly.validate(), ConfigError);
}

TEST(MirrorPlan, UniformPlanIsValidAndEven) {
  const ScanGeometry g;
  const MirrorPlan p = uniform_plan(g);
  ASSERT_EQ(p.elevation_rad.size(), 80u);
  EXPECT_FALSE(check_plan(p, g).has_value());
  EXPECT_NEAR(p.elevation_rad.front(), g.fov_v_rad() / 2 - g.uniform_spacing_rad() / 2, 1e-12);
  EXPECT_NEAR(p.elevation_rad[0] - p.elevation_rad[1], g.uniform_spacing_rad(), 1e-12);
}

TEST(MirrorPlan, CheckRejectsEachViolation) {
  const ScanGeometry g;
  MirrorPlan p = uniform_plan(g);
  p.elevation_rad.pop_back();
  EXPECT_NE(check_plan(p, g)->find("79 lines"), std::string::npos);
  p = uniform_plan(g);
  p.elevation_rad[5] = std::nan("");
  EXPECT_NE(check_plan(p, g)->find("not finite"), std::string::npos);
  p = uniform_plan(g);
  p.elevation_rad[0] = 1.0;  // 57 deg > 31.25
  EXPECT_NE(check_plan(p, g)->find("outside the field"), std::string::npos);
  p = uniform_plan(g);
  std::swap(p.elevation_rad[3], p.elevation_rad[4]);
  EXPECT_NE(check_plan(p, g)->find("scan order"), std::string::npos);
  ScannerConfig c;
  c.max_line_step_deg = 0.8;  // the uniform spacing is 62.5 / 80 = 0.78125 deg
  const ScanGeometry limited(c);
  EXPECT_FALSE(check_plan(uniform_plan(limited), limited));
  p = uniform_plan(limited);
  p.elevation_rad[0] = deg_to_rad(31.25);  // 31.25 - 30.078125 = 1.171875 deg above line 1
  EXPECT_NE(check_plan(p, limited)->find("max_line_step_deg"), std::string::npos);
}

TEST(Geometry, RayDirectionRoundTrips) {
  for (double az : {-0.7, 0.0, 0.3, 0.78}) {
    for (double el : {-0.5, 0.0, 0.2, 0.54}) {
      const Angles a = direction_angles(ray_direction(az, el) * 3.0);
      EXPECT_NEAR(a.azimuth_rad, az, 1e-12);
      EXPECT_NEAR(a.elevation_rad, el, 1e-12);
    }
  }
  EXPECT_NEAR(ray_direction(kPi / 2, 0).y(), 1.0, 1e-12);  // azimuth grows to the left (+y)
}

TEST(Geometry, PoseValidity) {
  Pose p = Pose::Identity();
  EXPECT_TRUE(is_valid_pose(p));
  p.translation().x() = std::nan("");
  EXPECT_FALSE(is_valid_pose(p));
  Pose scaled = Pose::Identity();
  scaled.linear() *= 1.1;
  EXPECT_FALSE(is_valid_pose(scaled));
}

TEST(Intervals, MergeAndMeasure) {
  const auto merged = merge_intervals({{0.1, 0.0}, {0.5, 0.3}, {0.35, 0.2}});
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_DOUBLE_EQ(merged[0].top_rad, 0.5);
  EXPECT_DOUBLE_EQ(merged[0].bottom_rad, 0.2);
  EXPECT_NEAR(total_extent_rad(merged), 0.4, 1e-12);
}

}  // namespace
}  // namespace fovea
