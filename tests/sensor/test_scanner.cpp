// Tests of the simulated TACO scanner against small analytic worlds written here, whose every
// range is known in closed form (a wall x = d: range = d / (cos el cos az)).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fovea/core/errors.hpp"
#include "fovea/core/geometry.hpp"
#include "fovea/core/mirror_plan.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/core/units.hpp"
#include "fovea/sensor/scanner.hpp"
#include "fovea/sensor/world.hpp"

namespace fovea::sensor {
namespace {

// x component of the unit ray: the wall's range factor and cos_incidence.
double ray_x(double azimuth_rad, double elevation_rad) {
  return ray_direction(azimuth_rad, elevation_rad).x();
}

// A wall x = x0_m + speed_m_s * t facing the sensor (normal -x), reflectivity 0.5, object 3.
// Optional true pose (a function of time) and world flags.
class WallWorld final : public World {
 public:
  double x0_m = 5.0;
  double speed_m_s = 0.0;
  bool moving = false;
  bool hit_has_truth = true;
  std::function<std::optional<Pose>(double)> pose = [](double) {
    return std::optional<Pose>(Pose::Identity());
  };
  WorldInfo world_info;

  WallWorld() {
    world_info.name = "wall";
    world_info.frames = 50;
    world_info.has_truth = true;
    world_info.max_range_m = 100.0;
  }
  const WorldInfo& info() const override { return world_info; }
  WorldHit cast(double time_s, std::uint32_t, double az, double el) const override {
    WorldHit hit;
    const double dx = ray_x(az, el);
    const double x = x0_m + speed_m_s * time_s;
    if (dx <= 0.0 || x <= 0.0) return hit;
    hit.hit = true;
    hit.range_m = x / dx;
    hit.reflectivity = 0.5f;
    hit.cos_incidence = dx;
    hit.object = 3;
    hit.moving = moving;
    hit.has_truth = hit_has_truth;
    return hit;
  }
  std::optional<Pose> true_pose(double time_s, std::uint32_t) const override {
    return pose(time_s);
  }
  std::optional<std::vector<ElevationInterval>> moving_extent(double, std::uint32_t,
                                                              const Field&) const override {
    return std::vector<ElevationInterval>{};
  }
};

// A depth edge: for azimuth > edge_rad a wall at x = 3 m (object 1), else one at x = 8 m
// (object 2).
class EdgeWorld final : public World {
 public:
  explicit EdgeWorld(double edge_rad) : edge_rad_(edge_rad) {
    info_.name = "edge";
    info_.frames = 10;
    info_.has_truth = true;
  }
  const WorldInfo& info() const override { return info_; }
  WorldHit cast(double, std::uint32_t, double az, double el) const override {
    WorldHit hit;
    const double dx = ray_x(az, el);
    if (dx <= 0.0) return hit;
    const bool near = az > edge_rad_;
    hit.hit = true;
    hit.range_m = (near ? 3.0 : 8.0) / dx;
    hit.reflectivity = 0.5f;
    hit.cos_incidence = dx;
    hit.object = near ? 1 : 2;
    return hit;
  }
  std::optional<Pose> true_pose(double, std::uint32_t) const override { return std::nullopt; }
  std::optional<std::vector<ElevationInterval>> moving_extent(double, std::uint32_t,
                                                              const Field&) const override {
    return std::nullopt;
  }
  double expected_range_m(double az, double el) const {
    return (az > edge_rad_ ? 3.0 : 8.0) / ray_x(az, el);
  }

 private:
  double edge_rad_;
  WorldInfo info_;
};

NoiseConfig noiseless() {
  NoiseConfig n;
  n.range_sigma_m = 0.0;
  n.dropout_probability = 0.0;
  return n;
}

OdometryConfig odometry_off() {
  OdometryConfig o;
  o.enabled = false;
  return o;
}

// 100 kHz at 25 Hz with a 1 kHz mirror: 80 lines of 50 slots, 45 active. For tests that scan
// many frames only for their metadata.
ScannerConfig small_scanner() {
  ScannerConfig c;
  c.sample_rate_hz = 1.0e5;
  return c;
}

// The commanded (az, el) of a sample, recomputed from the geometry in double precision.
Angles commanded(const ScanGeometry& g, const MirrorPlan& plan, std::uint64_t frame,
                 const Sample& s) {
  return {g.sample_azimuth_rad(s.index, g.sweeps_left_to_right(frame, s.line)),
          plan.elevation_rad[s.line]};
}

void expect_same_samples(const std::vector<Sample>& a, const std::vector<Sample>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].time_s, b[i].time_s) << i;
    ASSERT_EQ(a[i].line, b[i].line) << i;
    ASSERT_EQ(a[i].index, b[i].index) << i;
    ASSERT_EQ(a[i].azimuth_rad, b[i].azimuth_rad) << i;
    ASSERT_EQ(a[i].elevation_rad, b[i].elevation_rad) << i;
    ASSERT_EQ(a[i].range_m, b[i].range_m) << i;
    ASSERT_EQ(a[i].intensity, b[i].intensity) << i;
    ASSERT_EQ(a[i].valid, b[i].valid) << i;
    ASSERT_EQ(a[i].truth_object, b[i].truth_object) << i;
  }
}

// A zoomed plan: 80 lines evenly from +0.3 to -0.3 rad (denser than uniform's +-0.54 rad).
MirrorPlan zoomed_plan(const ScanGeometry& g) {
  MirrorPlan plan;
  plan.kind = FrameKind::zoomed;
  plan.sequence = 7;
  plan.source_uniform_frame = 4;
  const int n = g.lines_per_frame();
  for (int i = 0; i < n; ++i) plan.elevation_rad.push_back(0.3 - 0.6 * i / (n - 1));
  return plan;
}

// ---------------------------------------------------------------- sampling pattern

TEST(SimulatedScanner, EmitsEveryActiveSampleWithItsTimeLineAndIndex) {
  auto world = std::make_shared<WallWorld>();
  SimulatedScanner scanner(world, {}, noiseless(), odometry_off());
  const ScanGeometry& g = scanner.geometry();
  const ScannedFrame f = scanner.scan(2, nullptr);
  ASSERT_EQ(f.samples.size(), 80u * 450u);
  EXPECT_EQ(f.info.frame, 2u);
  EXPECT_EQ(f.info.kind, FrameKind::uniform);
  EXPECT_DOUBLE_EQ(f.info.start_time_s, 0.08);
  EXPECT_FALSE(f.info.plan_fallback);
  for (std::size_t i = 0; i < f.samples.size(); ++i) {
    const Sample& s = f.samples[i];
    ASSERT_EQ(s.frame, 2u);
    ASSERT_EQ(s.line, i / 450);
    ASSERT_EQ(s.index, 25 + i % 450);  // blanked slots 0..24 and 475..499 emit nothing
    ASSERT_DOUBLE_EQ(s.time_s, g.sample_time_s(2, s.line, s.index));
    ASSERT_EQ(s.elevation_rad, static_cast<float>(g.uniform_elevation_rad(s.line, 80)));
    if (i > 0) {
      ASSERT_GT(s.time_s, f.samples[i - 1].time_s);
    }
  }
  // Frame 2 starts at 80 ms; line 1 sample 25 is at 80 ms + 0.5 ms + 25.5 us.
  EXPECT_NEAR(f.samples[450].time_s, 0.08 + 0.0005 + 25.5e-6, 1e-12);
}

TEST(SimulatedScanner, FirstActiveSampleStartsAtTheSweepsOwnSide) {
  auto world = std::make_shared<WallWorld>();
  SimulatedScanner scanner(world, {}, noiseless(), odometry_off());
  const ScannedFrame f = scanner.scan(0, nullptr);
  // Line 0 (half-period 0) sweeps left to right: starts on the left, azimuth +A cos(pi 25.5/500)
  // with A = 45 deg / sin(81 deg) = 45.5609 deg, i.e. +44.9774 deg; line 1 mirrors it.
  ASSERT_TRUE(scanner.geometry().sweeps_left_to_right(0, 0));
  EXPECT_NEAR(rad_to_deg(f.samples[0].azimuth_rad), 44.97739, 1e-4);
  EXPECT_NEAR(rad_to_deg(f.samples[450].azimuth_rad), -44.97739, 1e-4);
  // Along a left-to-right line the azimuth decreases, and the last active sample is on the right.
  EXPECT_LT(f.samples[1].azimuth_rad, f.samples[0].azimuth_rad);
  EXPECT_NEAR(rad_to_deg(f.samples[449].azimuth_rad), -44.97739, 1e-4);
}

// ---------------------------------------------------------------- return model

TEST(SimulatedScanner, NoiselessRangesAndIntensitiesAreExact) {
  auto world = std::make_shared<WallWorld>();
  SimulatedScanner scanner(world, {}, noiseless(), odometry_off());
  const ScanGeometry& g = scanner.geometry();
  const ScannedFrame f = scanner.scan(0, nullptr);
  // Hand-computed: line 0 el = 31.25 - 62.5/160 = 30.859375 deg, first az 44.97739 deg:
  // range 5 / (cos el cos az) = 8.233972 m, intensity 0.5 cos el cos az = 0.303620.
  EXPECT_TRUE(f.samples[0].valid);
  EXPECT_NEAR(f.samples[0].range_m, 8.233972, 1e-5);
  EXPECT_NEAR(f.samples[0].intensity, 0.303620, 1e-6);
  for (const Sample& s : f.samples) {
    const Angles a = commanded(g, f.info.plan, 0, s);
    ASSERT_TRUE(s.valid);
    ASSERT_NEAR(s.range_m, 5.0 / ray_x(a.azimuth_rad, a.elevation_rad), 2e-6);
    ASSERT_NEAR(s.intensity, 0.5 * ray_x(a.azimuth_rad, a.elevation_rad), 1e-6);
    ASSERT_EQ(s.azimuth_rad, static_cast<float>(a.azimuth_rad));
    ASSERT_TRUE(s.has_truth);
    ASSERT_EQ(s.truth_object, 3);
    ASSERT_FALSE(s.truth_moving);
  }
}

TEST(SimulatedScanner, RangeNoiseHasTheConfiguredSpread) {
  auto world = std::make_shared<WallWorld>();
  NoiseConfig noise;  // range_sigma_m = 0.012 by default
  noise.dropout_probability = 0.0;
  SimulatedScanner scanner(world, {}, noise, odometry_off());
  const ScannedFrame f = scanner.scan(0, nullptr);
  double sum = 0.0, sum2 = 0.0;
  for (const Sample& s : f.samples) {
    const Angles a = commanded(scanner.geometry(), f.info.plan, 0, s);
    const double e = s.range_m - 5.0 / ray_x(a.azimuth_rad, a.elevation_rad);
    sum += e;
    sum2 += e * e;
  }
  const double n = static_cast<double>(f.samples.size());
  const double mean = sum / n;
  const double sd = std::sqrt(sum2 / n - mean * mean);
  // 36,000 samples: the standard error of the sd is 0.4%, of the mean 6.3e-5 m.
  EXPECT_NEAR(sd, 0.012, 0.03 * 0.012);
  EXPECT_NEAR(mean, 0.0, 3e-4);
}

struct ReturnCounts {
  int valid = 0;
  int invalid = 0;
};

// Scans the wall 5 m ahead once with `noise`. For each sample, x is its commanded ray's x
// component (the cosine of its incidence on the wall; its range is 5 / x): `returns(x)` says
// whether it must have a return (nullopt: on the limit, not checked), and each checked sample
// without one also goes to `dropped` when given. A fatal failure ends the scan.
void check_returns(const NoiseConfig& noise,
                   const std::function<std::optional<bool>(double)>& returns,
                   const std::function<void(const Sample&)>& dropped, ReturnCounts& counts) {
  auto world = std::make_shared<WallWorld>();
  SimulatedScanner scanner(world, {}, noise, odometry_off());
  const ScannedFrame f = scanner.scan(0, nullptr);
  for (const Sample& s : f.samples) {
    const Angles a = commanded(scanner.geometry(), f.info.plan, 0, s);
    const double x = ray_x(a.azimuth_rad, a.elevation_rad);
    const std::optional<bool> expected = returns(x);
    if (!expected) continue;
    ASSERT_EQ(s.valid, *expected) << "ray x " << x << ", range " << 5.0 / x;
    if (!s.valid && dropped) {
      dropped(s);
      if (::testing::Test::HasFatalFailure()) return;
    }
    (s.valid ? counts.valid : counts.invalid)++;
  }
}

TEST(SimulatedScanner, NoReturnBeyondMaxRange) {
  NoiseConfig noise = noiseless();
  noise.max_range_m = 6.0;
  ReturnCounts n;
  const auto within = [](double x) -> std::optional<bool> {
    const double r = 5.0 / x;
    if (std::abs(r - 6.0) < 1e-6) return std::nullopt;
    return r < 6.0;
  };
  const auto carries_no_return = [](const Sample& s) {
    ASSERT_EQ(s.range_m, 0.0f);
    ASSERT_EQ(s.intensity, 0.0f);
    ASSERT_EQ(s.truth_object, 3);  // truth says what is there, returned or not
  };
  ASSERT_NO_FATAL_FAILURE(check_returns(noise, within, carries_no_return, n));
  EXPECT_GT(n.valid, 1000);
  EXPECT_GT(n.invalid, 1000);
}

TEST(SimulatedScanner, NoReturnAtGrazingIncidence) {
  NoiseConfig noise = noiseless();
  noise.grazing_limit_deg = 40.0;
  const double cos_limit = std::cos(deg_to_rad(40.0));
  ReturnCounts n;
  const auto steep_enough = [cos_limit](double x) -> std::optional<bool> {
    if (std::abs(x - cos_limit) < 1e-9) return std::nullopt;
    return x > cos_limit;
  };
  ASSERT_NO_FATAL_FAILURE(check_returns(noise, steep_enough, nullptr, n));
  EXPECT_GT(n.valid, 1000);
  EXPECT_GT(n.invalid, 1000);
}

TEST(SimulatedScanner, DropoutProbabilityIsHonoured) {
  auto world = std::make_shared<WallWorld>();
  NoiseConfig noise = noiseless();
  noise.dropout_probability = 0.2;
  SimulatedScanner scanner(world, {}, noise, odometry_off());
  const ScannedFrame f = scanner.scan(0, nullptr);
  const auto dropped =
      std::count_if(f.samples.begin(), f.samples.end(), [](const Sample& s) { return !s.valid; });
  // Binomial(36000, 0.2): sd 0.0021 of the share.
  EXPECT_NEAR(static_cast<double>(dropped) / f.samples.size(), 0.2, 0.01);
}

TEST(SimulatedScanner, NoReturnWhenTheWorldMisses) {
  auto world = std::make_shared<WallWorld>();
  world->x0_m = -5.0;  // behind the sensor
  SimulatedScanner scanner(world, {}, noiseless(), odometry_off());
  const ScannedFrame f = scanner.scan(0, nullptr);
  for (const Sample& s : f.samples) {
    ASSERT_FALSE(s.valid);
    ASSERT_EQ(s.range_m, 0.0f);
    ASSERT_EQ(s.truth_object, kNoObject);
    ASSERT_FALSE(s.truth_moving);
  }
}

TEST(SimulatedScanner, TruthFollowsTheWorld) {
  auto world = std::make_shared<WallWorld>();
  world->moving = true;
  SimulatedScanner moving(world, {}, noiseless(), odometry_off());
  EXPECT_TRUE(moving.has_truth());
  EXPECT_EQ(moving.frames(), std::optional<std::uint64_t>(50));
  for (const Sample& s : moving.scan(0, nullptr).samples) ASSERT_TRUE(s.truth_moving);

  auto blind = std::make_shared<WallWorld>();
  blind->world_info.has_truth = false;
  SimulatedScanner no_truth(blind, {}, noiseless(), odometry_off());
  EXPECT_FALSE(no_truth.has_truth());
  for (const Sample& s : no_truth.scan(0, nullptr).samples) ASSERT_FALSE(s.has_truth);
}

// ---------------------------------------------------------------- determinism

TEST(SimulatedScanner, FrameIsTheSameWhateverWasScannedBefore) {
  auto world = std::make_shared<WallWorld>();
  NoiseConfig noise;
  noise.dropout_probability = 0.05;
  noise.vibration_sigma_deg = 0.2;
  noise.mixed_pixels = true;
  SimulatedScanner a(world, {}, noise, {});
  SimulatedScanner b(world, {}, noise, {});
  a.scan(3, nullptr);
  const ScannedFrame a5 = a.scan(5, nullptr);
  const ScannedFrame b5 = b.scan(5, nullptr);
  expect_same_samples(a5.samples, b5.samples);
  expect_same_samples(a.scan(3, nullptr).samples, b.scan(3, nullptr).samples);

  // Each frame draws its own noise: without vibration, frames 3 and 5 of this static wall
  // (same plan, same angles) differ by range noise only.
  SimulatedScanner plain(world, {}, NoiseConfig{}, odometry_off());
  const ScannedFrame p3 = plain.scan(3, nullptr);
  const ScannedFrame p5 = plain.scan(5, nullptr);
  int noise_differs = 0;
  for (std::size_t i = 0; i < p3.samples.size(); ++i) {
    noise_differs += p3.samples[i].range_m != p5.samples[i].range_m;
  }
  EXPECT_GT(noise_differs, 30000);

  noise.seed = 99;
  SimulatedScanner c(world, {}, noise, {});
  const ScannedFrame c5 = c.scan(5, nullptr);
  int differ = 0;
  for (std::size_t i = 0; i < c5.samples.size(); ++i) {
    differ += c5.samples[i].range_m != a5.samples[i].range_m;
  }
  EXPECT_GT(differ, 30000);
}

// ---------------------------------------------------------------- plans and slots

TEST(SimulatedScanner, ValidZoomedPlanIsScanned) {
  auto world = std::make_shared<WallWorld>();
  SimulatedScanner scanner(world, {}, noiseless(), odometry_off());
  const MirrorPlan plan = zoomed_plan(scanner.geometry());
  ASSERT_FALSE(check_plan(plan, scanner.geometry()));
  const ScannedFrame f = scanner.scan(5, &plan);
  EXPECT_EQ(f.info.kind, FrameKind::zoomed);
  EXPECT_FALSE(f.info.plan_fallback);
  EXPECT_EQ(scanner.fallbacks(), 0u);
  EXPECT_EQ(f.info.plan.sequence, 7u);
  EXPECT_EQ(f.info.plan.source_uniform_frame, 4);
  EXPECT_EQ(f.info.plan.elevation_rad, plan.elevation_rad);
  ASSERT_EQ(f.samples.size(), 36000u);
  for (const Sample& s : f.samples) {
    ASSERT_EQ(s.elevation_rad, static_cast<float>(0.3 - 0.6 * s.line / 79.0));
  }
  // The wall's ranges follow the zoomed elevations (line 0 at 0.3 rad).
  const Angles a = commanded(scanner.geometry(), plan, 5, f.samples[0]);
  EXPECT_NEAR(a.elevation_rad, 0.3, 1e-15);
  EXPECT_NEAR(f.samples[0].range_m, 5.0 / ray_x(a.azimuth_rad, 0.3), 2e-6);
}

TEST(SimulatedScanner, MissingOrInvalidPlanFallsBackToUniformAndCounts) {
  auto world = std::make_shared<WallWorld>();
  SimulatedScanner scanner(world, {}, noiseless(), odometry_off());
  const ScanGeometry& g = scanner.geometry();
  MirrorPlan short_plan = zoomed_plan(g);
  short_plan.elevation_rad.pop_back();  // 79 lines
  MirrorPlan rising = zoomed_plan(g);
  std::reverse(rising.elevation_rad.begin(), rising.elevation_rad.end());
  const MirrorPlan* plans[] = {&short_plan, nullptr, &rising};
  std::uint64_t expected_fallbacks = 0;
  for (const MirrorPlan* plan : plans) {
    const ScannedFrame f = scanner.scan(7, plan);
    EXPECT_TRUE(f.info.plan_fallback);
    EXPECT_EQ(scanner.fallbacks(), ++expected_fallbacks);
    EXPECT_EQ(f.info.plan.kind, FrameKind::uniform);
    EXPECT_EQ(f.info.plan.source_uniform_frame, -1);
    ASSERT_EQ(f.samples.size(), 36000u);
    EXPECT_EQ(f.samples[0].elevation_rad, static_cast<float>(g.uniform_elevation_rad(0, 80)));
    EXPECT_EQ(f.samples.back().elevation_rad, static_cast<float>(g.uniform_elevation_rad(79, 80)));
  }
}

TEST(SimulatedScanner, UniformSlotIgnoresThePlan) {
  auto world = std::make_shared<WallWorld>();
  SimulatedScanner scanner(world, {}, noiseless(), odometry_off());
  const ScanGeometry& g = scanner.geometry();
  const MirrorPlan plan = zoomed_plan(g);
  const ScannedFrame f = scanner.scan(4, &plan);
  EXPECT_EQ(f.info.kind, FrameKind::uniform);
  EXPECT_FALSE(f.info.plan_fallback);
  EXPECT_EQ(scanner.fallbacks(), 0u);
  EXPECT_EQ(f.info.plan.elevation_rad, uniform_plan(g).elevation_rad);
  for (const Sample& s : f.samples) {
    ASSERT_EQ(s.elevation_rad, static_cast<float>(g.uniform_elevation_rad(s.line, 80)));
  }
}

// ---------------------------------------------------------------- rolling shutter

TEST(SimulatedScanner, EachSampleSeesTheWorldAtItsOwnTime) {
  auto world = std::make_shared<WallWorld>();
  world->speed_m_s = 10.0;  // the wall recedes 0.4 m during one 40 ms frame
  SimulatedScanner scanner(world, {}, noiseless(), odometry_off());
  const ScannedFrame f = scanner.scan(0, nullptr);
  for (const Sample& s : f.samples) {
    const Angles a = commanded(scanner.geometry(), f.info.plan, 0, s);
    ASSERT_NEAR(s.range_m, (5.0 + 10.0 * s.time_s) / ray_x(a.azimuth_rad, a.elevation_rad), 2e-6);
  }
  // Wall distance seen on the first line ~5.000 m, on the last (t ~ 39.75 ms) ~5.397 m.
  const Sample& first = f.samples.front();
  const Sample& last = f.samples.back();
  const Angles af = commanded(scanner.geometry(), f.info.plan, 0, first);
  const Angles al = commanded(scanner.geometry(), f.info.plan, 0, last);
  EXPECT_NEAR(first.range_m * ray_x(af.azimuth_rad, af.elevation_rad), 5.0003, 1e-4);
  EXPECT_NEAR(last.range_m * ray_x(al.azimuth_rad, al.elevation_rad), 5.3997, 1e-4);
}

// ---------------------------------------------------------------- odometry

Pose pose_at(double x, double y, double z, double yaw_deg) {
  Pose p = Pose::Identity();
  p.linear() = Eigen::AngleAxisd(deg_to_rad(yaw_deg), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.translation() = Eigen::Vector3d(x, y, z);
  return p;
}

TEST(SimulatedScanner, StaticSensorReportsItsTruePoseExactly) {
  auto world = std::make_shared<WallWorld>();
  world->pose = [](double t) { return std::optional<Pose>(pose_at(1.0 + t, 2.0, 3.0, 30.0)); };
  SimulatedScanner scanner(world, {}, noiseless(), {});
  for (std::uint64_t frame : {0u, 1u, 17u}) {
    const ScannedFrame f = scanner.scan(frame, nullptr);
    ASSERT_TRUE(f.info.odometry.has_value());
    const double mid_s = 0.04 * frame + 0.02;
    EXPECT_DOUBLE_EQ(f.info.odometry->time_s, mid_s);
    EXPECT_TRUE(f.info.odometry->world_from_sensor.isApprox(pose_at(1.0 + mid_s, 2, 3, 30), 0))
        << frame;
  }
}

TEST(SimulatedScanner, MovingSensorOdometryWalksWithTheConfiguredSteps) {
  auto world = std::make_shared<WallWorld>();
  world->world_info.camera_moving = true;
  world->pose = [](double t) { return std::optional<Pose>(pose_at(1.0 * t, 0.5 * t, 0, 20 * t)); };
  OdometryConfig odometry;  // 3 mm and 0.05 deg per frame
  SimulatedScanner scanner(world, small_scanner(), noiseless(), odometry);
  constexpr int kFrames = 400;
  std::vector<Pose> error;  // E(f) = true^-1 * reported
  for (int f = 0; f < kFrames; ++f) {
    const ScannedFrame frame = scanner.scan(static_cast<std::uint64_t>(f), nullptr);
    ASSERT_TRUE(frame.info.odometry.has_value());
    const double mid_s = 0.04 * f + 0.02;
    ASSERT_DOUBLE_EQ(frame.info.odometry->time_s, mid_s);
    ASSERT_TRUE(is_valid_pose(frame.info.odometry->world_from_sensor));
    error.push_back(pose_at(mid_s, 0.5 * mid_s, 0, 20 * mid_s).inverse() *
                    frame.info.odometry->world_from_sensor);
  }
  // Per-frame increments D_f = E(f-1)^-1 E(f) (D_0 = E(0)): their spread is the configured step.
  std::vector<double> x, y, z, yaw, pitch;
  for (int f = 0; f < kFrames; ++f) {
    const Pose d = f == 0 ? error[0] : Pose(error[f - 1].inverse() * error[f]);
    x.push_back(d.translation().x());
    y.push_back(d.translation().y());
    z.push_back(d.translation().z());
    // R = Rz(yaw) Ry(pitch) Rx(roll): R(1,0)/R(0,0) = tan yaw, R(2,0) = -sin pitch.
    const Eigen::Matrix3d r = d.linear();
    yaw.push_back(std::atan2(r(1, 0), r(0, 0)));
    pitch.push_back(std::asin(-r(2, 0)));
  }
  const auto rms = [](const std::vector<double>& v) {
    double s = 0.0;
    for (double e : v) s += e * e;
    return std::sqrt(s / v.size());
  };
  // 400 draws: the rms has a 3.5% standard error; 15% tolerance.
  EXPECT_NEAR(rms(x), 0.003, 0.15 * 0.003);
  EXPECT_NEAR(rms(y), 0.003, 0.15 * 0.003);
  EXPECT_NEAR(rms(z), 0.001, 0.15 * 0.001);
  EXPECT_NEAR(rad_to_deg(rms(yaw)), 0.05, 0.15 * 0.05);
  EXPECT_NEAR(rad_to_deg(rms(pitch)), 0.05 / 3.0, 0.15 * 0.05 / 3.0);
  // The walk accumulates: after 400 steps the error is many steps wide, yet bounded by ~5 sd
  // of the walk (sqrt(400) * 3 mm = 6 cm per axis).
  const double drift = error.back().translation().head<2>().norm();
  EXPECT_GT(drift, 0.003);
  EXPECT_LT(drift, 0.3);

  // Out of order: a fresh scanner asked for frame 250, then 100, reports the same poses.
  SimulatedScanner fresh(world, small_scanner(), noiseless(), odometry);
  for (int f : {250, 100, 399}) {
    const auto o = fresh.scan(static_cast<std::uint64_t>(f), nullptr).info.odometry;
    ASSERT_TRUE(o.has_value());
    const double mid_s = 0.04 * f + 0.02;
    const Pose e = pose_at(mid_s, 0.5 * mid_s, 0, 20 * mid_s).inverse() * o->world_from_sensor;
    EXPECT_TRUE(e.isApprox(error[static_cast<std::size_t>(f)], 1e-12)) << f;
  }
}

TEST(SimulatedScanner, OdometryMissingWhenDisabledUnknownOrInvalid) {
  auto world = std::make_shared<WallWorld>();
  SimulatedScanner off(world, small_scanner(), noiseless(), odometry_off());
  EXPECT_FALSE(off.scan(0, nullptr).info.odometry.has_value());

  auto unknown = std::make_shared<WallWorld>();
  unknown->pose = [](double) { return std::optional<Pose>(); };
  SimulatedScanner no_pose(unknown, small_scanner(), noiseless(), {});
  EXPECT_FALSE(no_pose.scan(0, nullptr).info.odometry.has_value());
  EXPECT_EQ(no_pose.invalid_poses(), 0u);

  auto broken = std::make_shared<WallWorld>();
  broken->pose = [](double t) {
    Pose p = Pose::Identity();
    p.linear() *= t > 0.05 ? 2.0 : 1.0;  // a scaled "rotation" from frame 1 on
    return std::optional<Pose>(p);
  };
  SimulatedScanner invalid(broken, small_scanner(), noiseless(), {});
  EXPECT_TRUE(invalid.scan(0, nullptr).info.odometry.has_value());
  EXPECT_FALSE(invalid.scan(1, nullptr).info.odometry.has_value());
  EXPECT_FALSE(invalid.scan(2, nullptr).info.odometry.has_value());
  EXPECT_EQ(invalid.invalid_poses(), 2u);
}

// ---------------------------------------------------------------- vibration

TEST(SimulatedScanner, VibrationMovesTheBeamButNotTheCommandedAngles) {
  auto world = std::make_shared<WallWorld>();
  NoiseConfig shaky = noiseless();
  shaky.vibration_sigma_deg = 0.5;
  shaky.vibration_hz = 15.0;
  SimulatedScanner still(world, {}, noiseless(), odometry_off());
  SimulatedScanner scanner(world, {}, shaky, odometry_off());
  EXPECT_EQ(still.mount_jitter_rad(0.123).azimuth_rad, 0.0);
  const ScannedFrame a = still.scan(0, nullptr);
  const ScannedFrame b = scanner.scan(0, nullptr);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  int changed = 0;
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    const Sample& s = b.samples[i];
    ASSERT_EQ(s.azimuth_rad, a.samples[i].azimuth_rad);
    ASSERT_EQ(s.elevation_rad, a.samples[i].elevation_rad);
    changed += std::abs(s.range_m - a.samples[i].range_m) > 1e-4f;
    // The true beam = commanded + mount_jitter_rad(time).
    const Angles c = commanded(scanner.geometry(), b.info.plan, 0, s);
    const Angles j = scanner.mount_jitter_rad(s.time_s);
    ASSERT_NEAR(s.range_m,
                5.0 / ray_x(c.azimuth_rad + j.azimuth_rad, c.elevation_rad + j.elevation_rad),
                2e-6);
  }
  EXPECT_GT(changed, 30000);

  // Over 100 s the jitter has the configured sd per axis and is band-limited: it changes by
  // at most 8 tones * amplitude * 2 pi 15 Hz per second.
  double s_az = 0.0, s_el = 0.0;
  const int n = 100000;
  const double amplitude = deg_to_rad(0.5) * std::sqrt(2.0 / 8.0);
  const double max_rate = 8 * amplitude * 2.0 * kPi * 15.0;
  Angles previous = scanner.mount_jitter_rad(0.0);
  for (int i = 1; i <= n; ++i) {
    const Angles j = scanner.mount_jitter_rad(i * 1e-3);
    s_az += j.azimuth_rad * j.azimuth_rad;
    s_el += j.elevation_rad * j.elevation_rad;
    ASSERT_LE(std::abs(j.azimuth_rad - previous.azimuth_rad), max_rate * 1e-3);
    previous = j;
  }
  EXPECT_NEAR(rad_to_deg(std::sqrt(s_az / n)), 0.5, 0.1 * 0.5);
  EXPECT_NEAR(rad_to_deg(std::sqrt(s_el / n)), 0.5, 0.1 * 0.5);
}

// ---------------------------------------------------------------- mixed pixels

TEST(SimulatedScanner, MixedPixelsAppearOnlyAtADepthEdge) {
  const ScanGeometry g;
  // The edge 0.02 deg left of sample 200's azimuth: that sample's beam (+-0.041 deg) straddles
  // it on every line (right-to-left lines put sample 299 on the same azimuth); no other does.
  const double edge_rad = g.sample_azimuth_rad(200, true) + deg_to_rad(0.02);
  auto world = std::make_shared<EdgeWorld>(edge_rad);
  NoiseConfig noise = noiseless();
  noise.mixed_pixels = true;
  noise.mixed_pixel_probability = 1.0;
  SimulatedScanner scanner(world, {}, noise, odometry_off());
  const ScannedFrame f = scanner.scan(0, nullptr);
  const double half_res = deg_to_rad(0.041);
  int mixed = 0;
  for (const Sample& s : f.samples) {
    const Angles a = commanded(g, f.info.plan, 0, s);
    const double exact = world->expected_range_m(a.azimuth_rad, a.elevation_rad);
    if (std::abs(s.range_m - exact) < 1e-4) continue;
    ++mixed;
    ASSERT_EQ(s.index, g.sweeps_left_to_right(0, s.line) ? 200 : 299);
    const double r_near = 3.0 / ray_x(a.azimuth_rad + half_res, a.elevation_rad);
    const double r_far = 8.0 / ray_x(a.azimuth_rad - half_res, a.elevation_rad);
    ASSERT_GT(s.range_m, r_near);
    ASSERT_LT(s.range_m, r_far);
    ASSERT_EQ(s.truth_object, 1);  // the nearer surface
  }
  EXPECT_EQ(mixed, 80);

  noise.mixed_pixel_probability = 0.5;
  SimulatedScanner half(world, {}, noise, odometry_off());
  const ScannedFrame h = half.scan(0, nullptr);
  int half_mixed = 0;
  for (const Sample& s : h.samples) {
    const Angles a = commanded(g, h.info.plan, 0, s);
    half_mixed +=
        std::abs(s.range_m - world->expected_range_m(a.azimuth_rad, a.elevation_rad)) > 1e-4;
  }
  EXPECT_GT(half_mixed, 20);  // Binomial(80, 0.5): 40 +- 4.5
  EXPECT_LT(half_mixed, 60);

  // Without the option, or on a plain wall, every range is exact.
  SimulatedScanner plain(world, {}, noiseless(), odometry_off());
  for (const Sample& s : plain.scan(0, nullptr).samples) {
    const Angles a = commanded(g, f.info.plan, 0, s);
    ASSERT_NEAR(s.range_m, world->expected_range_m(a.azimuth_rad, a.elevation_rad), 1e-4);
  }
  SimulatedScanner wall(std::make_shared<WallWorld>(), {}, noise, odometry_off());
  for (const Sample& s : wall.scan(0, nullptr).samples) {
    const Angles a = commanded(g, f.info.plan, 0, s);
    ASSERT_NEAR(s.range_m, 5.0 / ray_x(a.azimuth_rad, a.elevation_rad), 2e-6);
  }
}

// ---------------------------------------------------------------- configuration

template <typename Config>
void expect_rejected(Config config, const std::string& field) {
  try {
    config.validate();
    ADD_FAILURE() << field << " accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), field);
  }
}

TEST(NoiseConfig, RejectsEveryBadFieldByName) {
  EXPECT_NO_THROW(NoiseConfig{}.validate());
  const auto bad = [](auto mutate, const std::string& field) {
    NoiseConfig c;
    mutate(c);
    expect_rejected(c, "sensor.noise." + field);
  };
  bad([](NoiseConfig& c) { c.range_sigma_m = -0.001; }, "range_sigma_m");
  bad([](NoiseConfig& c) { c.range_sigma_m = std::nan(""); }, "range_sigma_m");
  bad([](NoiseConfig& c) { c.max_range_m = 0.0; }, "max_range_m");
  bad([](NoiseConfig& c) { c.max_range_m = 1000.5; }, "max_range_m");
  bad([](NoiseConfig& c) { c.grazing_limit_deg = 0.0; }, "grazing_limit_deg");
  bad([](NoiseConfig& c) { c.grazing_limit_deg = 90.5; }, "grazing_limit_deg");
  bad([](NoiseConfig& c) { c.dropout_probability = 1.1; }, "dropout_probability");
  bad([](NoiseConfig& c) { c.mixed_pixel_probability = -0.1; }, "mixed_pixel_probability");
  bad([](NoiseConfig& c) { c.vibration_sigma_deg = 5.5; }, "vibration_sigma_deg");
  bad([](NoiseConfig& c) { c.vibration_hz = 0.0; }, "vibration_hz");
  bad([](NoiseConfig& c) { c.vibration_hz = 1001.0; }, "vibration_hz");
  NoiseConfig edge;
  edge.grazing_limit_deg = 90.0;
  edge.dropout_probability = 1.0;
  edge.vibration_sigma_deg = 5.0;
  EXPECT_NO_THROW(edge.validate());
}

TEST(OdometryConfig, RejectsEveryBadFieldByName) {
  EXPECT_NO_THROW(OdometryConfig{}.validate());
  OdometryConfig c;
  c.translation_sigma_m = -1e-3;
  expect_rejected(c, "sensor.odometry.translation_sigma_m");
  c = {};
  c.translation_sigma_m = 1.5;
  expect_rejected(c, "sensor.odometry.translation_sigma_m");
  c = {};
  c.rotation_sigma_deg = 10.5;
  expect_rejected(c, "sensor.odometry.rotation_sigma_deg");
  c = {};
  c.rotation_sigma_deg = std::nan("");
  expect_rejected(c, "sensor.odometry.rotation_sigma_deg");
}

TEST(SimulatedScanner, ConstructorValidatesEverything) {
  auto world = std::make_shared<WallWorld>();
  EXPECT_THROW(SimulatedScanner(nullptr, {}, {}, {}), std::invalid_argument);
  ScannerConfig bad_scanner;
  bad_scanner.fov_h_deg = -3.0;
  try {
    SimulatedScanner s(world, bad_scanner, {}, {});
    ADD_FAILURE() << "bad scanner config accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "scanner.fov_h_deg");
  }
  ScannerConfig too_fine;
  too_fine.sample_rate_hz = 2.0e8;  // 100,000 slots per line: Sample::index is 16-bit
  try {
    SimulatedScanner s(world, too_fine, {}, {});
    ADD_FAILURE() << "100,000 slots per line accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "scanner.sample_rate_hz");
  }
  NoiseConfig bad_noise;
  bad_noise.max_range_m = -1.0;
  try {
    SimulatedScanner s(world, {}, bad_noise, {});
    ADD_FAILURE() << "bad noise config accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "sensor.noise.max_range_m");
  }
  OdometryConfig bad_odometry;
  bad_odometry.rotation_sigma_deg = 20.0;
  try {
    SimulatedScanner s(world, {}, {}, bad_odometry);
    ADD_FAILURE() << "bad odometry config accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "sensor.odometry.rotation_sigma_deg");
  }
}

}  // namespace
}  // namespace fovea::sensor
