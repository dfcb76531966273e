// Ego-motion from the scans on synthetic frames the test ray-casts itself: a room (its inside
// faces) with boxes in it, or a single wall, seen by a 450 x 80 grid over 90 x 62.5 deg.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "../support/param_table_checks.hpp"
#include "fovea/core/errors.hpp"
#include "fovea/core/frame.hpp"
#include "fovea/odometry/ego_motion.hpp"

namespace fovea::odometry {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct Box {
  Eigen::Vector3d lo, hi;
};

struct World {
  std::optional<Box> room;  ///< seen from inside
  std::vector<Box> boxes;   ///< solid
};

World furnished_room() {
  World w;
  w.room = Box{{-1.0, -3.5, 0.0}, {9.0, 3.5, 2.8}};
  w.boxes = {{{3.0, -1.0, 0.0}, {3.6, -0.4, 0.7}},
             {{5.0, 1.2, 0.0}, {5.8, 2.0, 1.2}},
             {{6.5, -2.5, 0.0}, {7.0, -1.5, 2.0}},
             {{2.0, 1.5, 0.0}, {2.4, 1.9, 0.4}}};
  return w;
}

World single_wall() {
  World w;
  w.boxes = {{{5.0, -100.0, -100.0}, {6.0, 100.0, 100.0}}};
  return w;
}

double cast(const World& w, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double best = std::numeric_limits<double>::infinity();
  if (w.room) {
    double exit = best;
    for (int a = 0; a < 3; ++a) {
      if (d[a] == 0.0) continue;
      exit = std::min(exit, std::max((w.room->lo[a] - o[a]) / d[a], (w.room->hi[a] - o[a]) / d[a]));
    }
    best = exit;
  }
  for (const Box& b : w.boxes) {
    double enter = -std::numeric_limits<double>::infinity(), exit = best;
    for (int a = 0; a < 3; ++a) {
      const double t1 = (b.lo[a] - o[a]) / d[a], t2 = (b.hi[a] - o[a]) / d[a];
      enter = std::max(enter, std::min(t1, t2));
      exit = std::min(exit, std::max(t1, t2));
    }
    if (enter > 0.0 && enter <= exit && enter < best) best = enter;
  }
  return best;
}

/// Frame `number` seen from world_from_sensor `pose` (at the frame's mid time), range noise
/// N(0, sigma) seeded by number. With `rate_rad_s` (sensor frame), a rolling shutter: row r is
/// scanned at (r + 1/2) / 80 of the 40 ms frame, the sensor turning at that rate meanwhile.
Frame render(const World& w, const Pose& pose, std::uint64_t number, double sigma_m = 0.0,
             double max_range_m = 20.0,
             const Eigen::Vector3d& rate_rad_s = Eigen::Vector3d::Zero()) {
  constexpr int kWidth = 450, kHeight = 80;
  Frame f;
  f.number = number;
  f.start_time_s = 0.04 * static_cast<double>(number);
  f.end_time_s = f.start_time_s + 0.04;
  for (int c = 0; c < kWidth; ++c)
    f.col_azimuth_rad.push_back((45.0 - 90.0 * (c + 0.5) / kWidth) * kDeg);
  for (int r = 0; r < kHeight; ++r)
    f.row_elevation_rad.push_back((31.25 - 62.5 * (r + 0.5) / kHeight) * kDeg);
  f.range_m = cv::Mat1f(kHeight, kWidth, 0.0f);
  f.intensity = cv::Mat1f(kHeight, kWidth, 0.5f);
  f.valid = cv::Mat1b(kHeight, kWidth, std::uint8_t{0});
  std::mt19937 rng(static_cast<unsigned>(number + 17));
  std::normal_distribution<double> noise(0.0, sigma_m);
  for (int r = 0; r < kHeight; ++r) {
    const double t = 0.04 * ((r + 0.5) / kHeight - 0.5);
    Eigen::Matrix3d row_rotation = pose.linear();
    if (rate_rad_s.norm() > 0.0)
      row_rotation *= Eigen::AngleAxisd(rate_rad_s.norm() * t, rate_rad_s.normalized()).matrix();
    for (int c = 0; c < kWidth; ++c) {
      const Eigen::Vector3d d =
          row_rotation * ray_direction(f.col_azimuth_rad[c], f.row_elevation_rad[r]);
      double range = cast(w, pose.translation(), d);
      if (!std::isfinite(range) || range > max_range_m) continue;
      if (sigma_m > 0.0) range += noise(rng);
      f.range_m(r, c) = static_cast<float>(range);
      f.valid(r, c) = 255;
    }
  }
  return f;
}

Pose motion(double x, double y, double z, double yaw_deg, double pitch_deg, double roll_deg) {
  Pose p = Pose::Identity();
  p.linear() = (Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch_deg * kDeg, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll_deg * kDeg, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  p.translation() = Eigen::Vector3d(x, y, z);
  return p;
}

const Pose kStart = motion(0.0, 0.0, 0.6, 0.0, 0.0, 0.0);

struct Error {
  double mm, deg;
};
Error step_error(const Pose& true_step, const Pose& estimated_step) {
  const Pose e = true_step.inverse() * estimated_step;
  return {1e3 * e.translation().norm(), Eigen::AngleAxisd(e.rotation()).angle() / kDeg};
}

EgoMotionConfig scan_config() {
  EgoMotionConfig c;
  c.mode = EgoMotionMode::scan;
  return c;
}

TEST(EgoMotion, RecoversAKnownMotionOfASyntheticRoom) {
  const World room = furnished_room();
  const Pose step = motion(0.03, 0.01, 0.004, 0.5, 0.2, -0.15);
  EgoMotionEstimator estimator(scan_config());
  const EgoMotionEstimate a = estimator.register_frame(render(room, kStart, 0));
  ASSERT_EQ(a.status, RegistrationStatus::first_frame);
  ASSERT_TRUE(a.pose);
  EXPECT_TRUE(a.pose->world_from_sensor.isApprox(Pose::Identity()));
  const EgoMotionEstimate b = estimator.register_frame(render(room, kStart * step, 2));
  ASSERT_EQ(b.status, RegistrationStatus::registered) << to_string(b.status);
  EXPECT_TRUE(b.quality.converged);
  EXPECT_GT(b.quality.inliers, b.quality.points / 3);
  EXPECT_DOUBLE_EQ(b.pose->time_s, 0.5 * (0.08 + 0.12));
  const Error e = step_error(step, a.pose->world_from_sensor.inverse() * b.pose->world_from_sensor);
  EXPECT_LT(e.mm, 5.0);
  EXPECT_LT(e.deg, 0.05);
}

TEST(EgoMotion, FollowsAConstantVelocitySequenceWithRangeNoise) {
  const World room = furnished_room();
  const Pose step = motion(0.025, 0.0, 0.0, 0.3, 0.0, 0.0);
  EgoMotionEstimator estimator(scan_config());
  Pose truth = kStart;
  std::optional<Pose> previous;
  for (std::uint64_t k = 0; k < 12; ++k) {
    const EgoMotionEstimate e = estimator.register_frame(render(room, truth, 2 * k, 0.012));
    ASSERT_TRUE(e.pose) << "frame " << k << ": " << to_string(e.status);
    if (previous) {
      const Error err = step_error(step, previous->inverse() * e.pose->world_from_sensor);
      EXPECT_LT(err.mm, 10.0) << "frame " << k;
      EXPECT_LT(err.deg, 0.1) << "frame " << k;
      // The constant-velocity prediction is right: a few iterations suffice after the start.
      if (k >= 3) {
        EXPECT_LE(e.quality.iterations, 10) << "frame " << k;
      }
    }
    previous = e.pose->world_from_sensor;
    truth = truth * step;
  }
  EXPECT_EQ(estimator.stats().registered, 12u);
  EXPECT_GT(estimator.map_points(), 0u);
}

// From a standing start the first registration knows nothing of the motion: a first step of
// several voxels (a car's 1.6 m between uniform frames on a street) must be found, not
// under-estimated towards standing still, and the next steps must follow from it.
TEST(EgoMotion, FindsALargeFirstStepFromNothingKnown) {
  const World room = furnished_room();
  const Pose step = motion(0.9, 0.05, 0.0, 1.0, 0.0, 0.0);
  EgoMotionEstimator estimator(scan_config());
  Pose truth = motion(-0.5, 0.0, 0.6, 0.0, 0.0, 0.0);
  std::optional<Pose> previous;
  for (std::uint64_t k = 0; k < 4; ++k) {
    const EgoMotionEstimate e = estimator.register_frame(render(room, truth, 2 * k, 0.005));
    ASSERT_TRUE(e.pose) << "frame " << k << ": " << to_string(e.status);
    if (k == 1) {
      // The step is several voxels of the map (the scale comes from the room).
      ASSERT_GT(step.translation().norm(), 3.0 * e.quality.voxel_size_m);
    }
    if (previous) {
      const Error err = step_error(step, previous->inverse() * e.pose->world_from_sensor);
      EXPECT_LT(err.mm, 20.0) << "frame " << k;
      EXPECT_LT(err.deg, 0.1) << "frame " << k;
    }
    previous = e.pose->world_from_sensor;
    truth = truth * step;
  }
}

// A sensor tilting back and forth on a bumpy floor turns during each frame at a rate that
// changes from frame to frame: the rows are scanned at different tilts. Registered as rigid
// frames, the tilt steps are off by a large share of the tilt within a frame; with the rate
// estimated with the pose they are not.
TEST(EgoMotion, FollowsTheTiltWithinAFrame) {
  const World room = furnished_room();
  const Pose step = motion(0.02, 0.0, 0.0, 0.3, 0.0, 0.0);
  const auto run = [&](double rate_prior) {
    EgoMotionConfig config = scan_config();
    config.rate_prior = rate_prior;
    EgoMotionEstimator estimator(config);
    Pose truth = kStart;
    std::optional<Pose> previous;
    double sse = 0.0;
    int steps = 0;
    for (std::uint64_t k = 0; k < 10; ++k) {
      const Eigen::Vector3d rate =
          Eigen::Vector3d(8.0 * std::cos(0.9 * k), 10.0 * std::sin(1.3 * k), 0.0) * kDeg;
      const EgoMotionEstimate e =
          estimator.register_frame(render(room, truth, 2 * k, 0.005, 20.0, rate));
      EXPECT_TRUE(e.pose) << "frame " << k << ": " << to_string(e.status);
      if (!e.pose) return 1e9;
      if (previous) {
        const double deg = step_error(step, previous->inverse() * e.pose->world_from_sensor).deg;
        sse += deg * deg;
        ++steps;
      }
      previous = e.pose->world_from_sensor;
      truth = truth * step;
    }
    return std::sqrt(sse / steps);
  };
  const double rigid = run(0.0), with_rate = run(EgoMotionConfig{}.rate_prior);
  EXPECT_GT(rigid, 0.1);
  EXPECT_LT(with_rate, 0.05);
  EXPECT_LT(with_rate, 0.3 * rigid);
}

// A frame that is one instant (a replayed recording's, Frame::instant; or one without a
// period) carries no row times: it is registered rigid, whatever the rate prior, so every
// consumer of the frame (the loop, a node behind a replaying sensor, the benchmarks) does.
TEST(EgoMotion, AFrameThatIsOneInstantIsRegisteredRigid) {
  const World room = furnished_room();
  const Pose step = motion(0.02, 0.0, 0.0, 0.3, 0.0, 0.0);
  const auto run = [&](double rate_prior, int instant_how) {
    EgoMotionConfig config = scan_config();
    config.rate_prior = rate_prior;
    EgoMotionEstimator estimator(config);
    Pose truth = kStart;
    std::vector<Pose> poses;
    for (std::uint64_t k = 0; k < 6; ++k) {
      const Eigen::Vector3d rate =
          Eigen::Vector3d(8.0 * std::cos(0.9 * k), 10.0 * std::sin(1.3 * k), 0.0) * kDeg;
      Frame f = render(room, truth, 2 * k, 0.005, 20.0, rate);
      if (instant_how == 1) f.instant = true;
      if (instant_how == 2) f.end_time_s = f.start_time_s;
      const EgoMotionEstimate e = estimator.register_frame(f);
      EXPECT_TRUE(e.pose) << "frame " << k << ": " << to_string(e.status);
      if (e.pose) poses.push_back(e.pose->world_from_sensor);
      truth = truth * step;
    }
    return poses;
  };
  const double prior = EgoMotionConfig{}.rate_prior;
  ASSERT_GT(prior, 0.0);
  const std::vector<Pose> rigid = run(0.0, 0), with_rate = run(prior, 0),
                          instant = run(prior, 1), no_period = run(prior, 2);
  ASSERT_EQ(rigid.size(), 6u);
  ASSERT_EQ(with_rate.size(), 6u);
  ASSERT_EQ(instant.size(), 6u);
  ASSERT_EQ(no_period.size(), 6u);
  double rate_differs = 0.0;
  for (std::size_t i = 0; i < rigid.size(); ++i) {
    EXPECT_TRUE(instant[i].isApprox(rigid[i], 1e-12)) << "frame " << i;
    EXPECT_TRUE(no_period[i].translation().isApprox(rigid[i].translation(), 1e-9))
        << "frame " << i;
    rate_differs = std::max(rate_differs, (with_rate[i].translation() - rigid[i].translation()).norm());
  }
  // The frames do turn within themselves: fitted with the rate they register elsewhere.
  EXPECT_GT(rate_differs, 1e-4);
}

// The loop checks every pose it is given (is_valid_pose, 1e-6): a long track of composed
// poses must stay a rigid motion, not drift out of orthonormality and be dropped.
TEST(EgoMotion, ALongTrackStaysARigidMotion) {
  const World room = furnished_room();
  const Pose forward = motion(0.02, 0.0, 0.0, 0.2, 0.0, 0.0);
  const Pose back = motion(-0.02, 0.0, 0.0, -0.2, 0.0, 0.0);
  EgoMotionEstimator estimator(scan_config());
  Pose truth = kStart;
  for (std::uint64_t k = 0; k < 120; ++k) {
    const EgoMotionEstimate e = estimator.register_frame(render(room, truth, 2 * k, 0.005));
    ASSERT_TRUE(e.pose) << "frame " << k << ": " << to_string(e.status);
    ASSERT_TRUE(is_valid_pose(e.pose->world_from_sensor)) << "frame " << k;
    truth = truth * ((k / 20) % 2 == 0 ? forward : back);
  }
}

World scaled(World w, double k) {
  if (w.room) w.room = Box{w.room->lo * k, w.room->hi * k};
  for (Box& b : w.boxes) b = Box{b.lo * k, b.hi * k};
  return w;
}

// One default configuration at two scales: the same room eight times larger (a hall seen to
// 80 m), with eight times the motion and the noise, registers as well relative to its size.
TEST(EgoMotion, TheScaleFollowsTheData) {
  constexpr double kScale = 8.0;
  const Pose small_step = motion(0.025, 0.005, 0.0, 0.3, 0.1, 0.0);
  double small_range = 0.0;
  for (const double k : {1.0, kScale}) {
    SCOPED_TRACE(k);
    const World room = scaled(furnished_room(), k);
    Pose step = small_step;
    step.translation() *= k;
    Pose start = kStart;
    start.translation() *= k;
    EgoMotionEstimator estimator(scan_config());
    Pose truth = start;
    std::optional<Pose> previous;
    for (std::uint64_t f = 0; f < 6; ++f) {
      const EgoMotionEstimate e =
          estimator.register_frame(render(room, truth, 2 * f, 0.012 * k, 20.0 * k));
      ASSERT_TRUE(e.pose) << "frame " << f << ": " << to_string(e.status);
      if (previous) {
        const Error err = step_error(step, previous->inverse() * e.pose->world_from_sensor);
        EXPECT_LT(err.mm, 10.0 * k) << "frame " << f;
        EXPECT_LT(err.deg, 0.1) << "frame " << f;
      }
      previous = e.pose->world_from_sensor;
      truth = truth * step;
    }
    if (k == 1.0) {
      small_range = estimator.scale_range_m();
    } else {
      EXPECT_NEAR(estimator.scale_range_m(), kScale * small_range, 0.05 * kScale * small_range);
    }
  }
}

TEST(EgoMotion, AnEmptyFrameIsRejectedAndLeavesTheMapAlone) {
  const World room = furnished_room();
  EgoMotionEstimator estimator(scan_config());
  ASSERT_TRUE(estimator.register_frame(render(room, kStart, 0)).pose);
  const std::size_t map_points = estimator.map_points();
  Frame empty = render(room, kStart, 2);
  empty.valid.setTo(0);
  const EgoMotionEstimate e = estimator.register_frame(empty);
  EXPECT_EQ(e.status, RegistrationStatus::too_few_points);
  EXPECT_FALSE(e.pose);
  EXPECT_EQ(e.quality.input_points, 0u);
  EXPECT_EQ(estimator.map_points(), map_points);
  EXPECT_EQ(estimator.stats().too_few_points, 1u);
  // A frame with no pixels at all (a default Frame) is the same.
  EXPECT_EQ(estimator.register_frame(Frame{}).status, RegistrationStatus::too_few_points);
  // The next good frame registers against the untouched map.
  const EgoMotionEstimate next = estimator.register_frame(render(room, kStart, 4));
  ASSERT_EQ(next.status, RegistrationStatus::registered);
  EXPECT_LT(step_error(Pose::Identity(), next.pose->world_from_sensor).mm, 3.0);
}

// A jump the motion model cannot follow (the sensor knocked to another viewpoint): the frames
// after it are rejected until the map restarts from one of them, which still gets no pose;
// from then on each frame's step is right again. Without the restart the track stays lost.
TEST(EgoMotion, RestartsTheMapAfterRepeatedRejections) {
  const World room = furnished_room();
  const Pose step = motion(0.02, 0.0, 0.0, 0.2, 0.0, 0.0);
  const Pose jump = motion(1.5, -0.5, 0.0, 35.0, 0.0, 0.0);
  constexpr std::uint64_t kJump = 6, kFrames = 16;
  for (const int reseed : {3, 0}) {
    SCOPED_TRACE("reseed_after_rejections " + std::to_string(reseed));
    EgoMotionConfig config = scan_config();
    config.reseed_after_rejections = reseed;
    EgoMotionEstimator estimator(config);
    Pose truth = kStart;
    std::optional<Pose> previous;
    int rejected = 0, right_steps = 0;
    for (std::uint64_t k = 0; k < kFrames; ++k) {
      if (k == kJump) truth = truth * jump;
      const EgoMotionEstimate e = estimator.register_frame(render(room, truth, 2 * k, 0.005));
      if (k < kJump) {
        ASSERT_TRUE(e.pose) << "frame " << k << ": " << to_string(e.status);
      }
      if (k == kJump) {
        EXPECT_FALSE(e.pose) << "the jump itself is not trusted";
      }
      if (!e.pose) ++rejected;
      if (k > kJump && e.pose && previous) {
        const Error err = step_error(step, previous->inverse() * e.pose->world_from_sensor);
        EXPECT_LT(err.mm, 5.0) << "frame " << k;
        EXPECT_LT(err.deg, 0.05) << "frame " << k;
        ++right_steps;
      }
      previous = e.pose ? std::optional<Pose>(e.pose->world_from_sensor) : std::nullopt;
      truth = truth * step;
    }
    if (reseed > 0) {
      EXPECT_EQ(rejected, reseed);  // the restart frame is the last without a pose
      EXPECT_EQ(estimator.stats().reseeds, 1u);
      EXPECT_EQ(right_steps, static_cast<int>(kFrames - kJump) - reseed - 1);
    } else {
      EXPECT_EQ(rejected, static_cast<int>(kFrames - kJump));
      EXPECT_EQ(estimator.stats().reseeds, 0u);
    }
  }
}

TEST(EgoMotion, NonFinitePointsAreCountedAndDropped) {
  const World room = furnished_room();
  EgoMotionEstimator estimator(scan_config());
  ASSERT_TRUE(estimator.register_frame(render(room, kStart, 0)).pose);
  Frame f = render(room, kStart, 2);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::size_t poisoned = 0;
  for (int r = 0; r < f.height(); r += 2) {
    for (int c = 0; c < f.width(); ++c) {
      if (!f.valid(r, c)) continue;
      f.range_m(r, c) = (c % 2 == 0) ? nan : std::numeric_limits<float>::infinity();
      ++poisoned;
    }
  }
  const EgoMotionEstimate e = estimator.register_frame(f);
  EXPECT_EQ(e.quality.rejected_points, poisoned);
  ASSERT_EQ(e.status, RegistrationStatus::registered);
  ASSERT_TRUE(e.pose->world_from_sensor.matrix().allFinite());
  EXPECT_LT(step_error(Pose::Identity(), e.pose->world_from_sensor).mm, 3.0);
  // Every point non-finite: rejected as too few.
  f.range_m.setTo(nan);
  EXPECT_EQ(estimator.register_frame(f).status, RegistrationStatus::too_few_points);
}

TEST(EgoMotion, ASinglePlaneIsFlaggedDegenerate) {
  const World wall = single_wall();
  EgoMotionEstimator estimator(scan_config());
  ASSERT_TRUE(estimator.register_frame(render(wall, kStart, 0, 0.005)).pose);
  const std::size_t map_points = estimator.map_points();
  const EgoMotionEstimate e = estimator.register_frame(
      render(wall, kStart * motion(0.0, 0.05, 0.0, 0.0, 0.0, 0.0), 2, 0.005));
  EXPECT_EQ(e.status, RegistrationStatus::degenerate) << to_string(e.status);
  EXPECT_FALSE(e.pose);
  EXPECT_LT(e.quality.constraint_ratio, estimator.config().min_constraint_ratio);
  EXPECT_EQ(estimator.map_points(), map_points);
  EXPECT_EQ(estimator.stats().degenerate, 1u);
}

TEST(EgoMotion, RefineCorrectsABiasedOdometryPrior) {
  const World room = furnished_room();
  const Pose step = motion(0.02, 0.005, 0.0, -0.4, 0.1, 0.0);
  // The odometry over-reports each step by 15 mm forward and 0.25 deg of yaw.
  const Pose bias = motion(0.015, 0.0, 0.0, 0.25, 0.0, 0.0);
  EgoMotionConfig config;
  config.mode = EgoMotionMode::refine;
  EgoMotionEstimator estimator(config);
  Pose truth = kStart, reported = kStart;
  std::optional<Pose> previous;
  for (std::uint64_t k = 0; k < 8; ++k) {
    const EgoMotionEstimate e =
        estimator.register_frame(render(room, truth, 2 * k, 0.012), reported);
    ASSERT_TRUE(e.pose) << "frame " << k << ": " << to_string(e.status);
    if (k == 0) {
      EXPECT_TRUE(e.pose->world_from_sensor.isApprox(kStart));  // the odometry's world
    }
    if (previous) {
      const Error err = step_error(step, previous->inverse() * e.pose->world_from_sensor);
      EXPECT_LT(err.mm, 10.0) << "frame " << k;
      EXPECT_LT(err.deg, 0.1) << "frame " << k;
    }
    previous = e.pose->world_from_sensor;
    truth = truth * step;
    reported = reported * step * bias;
  }
  // The prior alone is wrong by the bias on every step.
  EXPECT_GT(step_error(step, step * bias).mm, 14.0);
}

TEST(EgoMotion, AnInvalidPriorIsCountedAndIgnored) {
  const World room = furnished_room();
  EgoMotionConfig config;
  config.mode = EgoMotionMode::refine;
  EgoMotionEstimator estimator(config);
  Pose bad = kStart;
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  const EgoMotionEstimate e = estimator.register_frame(render(room, kStart, 0), bad);
  ASSERT_TRUE(e.pose);
  EXPECT_TRUE(e.pose->world_from_sensor.isApprox(Pose::Identity()));
  EXPECT_EQ(estimator.stats().invalid_priors, 1u);
}

TEST(EgoMotion, ApplySetsOdometryAsTheModeSays) {
  const World room = furnished_room();
  StampedPose reported{0.02, kStart};
  const auto run = [&](EgoMotionMode mode, bool with_odometry, bool empty) {
    EgoMotionConfig config;
    config.mode = mode;
    EgoMotionEstimator estimator(config);
    Frame f = render(room, kStart, 0);
    if (empty) f.valid.setTo(0);
    if (with_odometry) f.odometry = reported;
    const std::optional<EgoMotionEstimate> e = apply_ego_motion(config, estimator, f);
    return std::make_pair(e.has_value(), f.odometry);
  };
  // off: untouched.
  EXPECT_FALSE(run(EgoMotionMode::off, true, false).first);
  EXPECT_TRUE(run(EgoMotionMode::off, true, false).second->world_from_sensor.isApprox(kStart));
  EXPECT_FALSE(run(EgoMotionMode::off, false, false).second);
  // automatic: the source's odometry when there is one, the scan's otherwise.
  EXPECT_FALSE(run(EgoMotionMode::automatic, true, false).first);
  const auto filled = run(EgoMotionMode::automatic, false, false);
  EXPECT_TRUE(filled.first);
  ASSERT_TRUE(filled.second);
  EXPECT_TRUE(filled.second->world_from_sensor.isApprox(Pose::Identity()));
  // scan: replaces the source's; a rejected frame then has none.
  const auto replaced = run(EgoMotionMode::scan, true, false);
  ASSERT_TRUE(replaced.second);
  EXPECT_TRUE(replaced.second->world_from_sensor.isApprox(Pose::Identity()));
  EXPECT_FALSE(run(EgoMotionMode::scan, true, true).second);
  // refine: a rejected frame keeps the source's.
  const auto kept = run(EgoMotionMode::refine, true, true);
  ASSERT_TRUE(kept.second);
  EXPECT_TRUE(kept.second->world_from_sensor.isApprox(kStart));
}

TEST(EgoMotionConfig, ValidateNamesTheField) {
  const auto field_of = [](const EgoMotionConfig& c) {
    try {
      c.validate();
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("(valid)");
  };
  EXPECT_EQ(field_of(EgoMotionConfig{}), "(valid)");
  EgoMotionConfig c;
  c.voxel_range_share = 0.0;
  EXPECT_EQ(field_of(c), "odometry.voxel_range_share");
  c = {};
  c.voxel_range_share = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(field_of(c), "odometry.voxel_range_share");
  c = {};
  c.max_range_m = 0.1;  // below min_range_m
  EXPECT_EQ(field_of(c), "odometry.max_range_m");
  c = {};
  c.max_iterations = 0;
  EXPECT_EQ(field_of(c), "odometry.max_iterations");
  c = {};
  c.min_inlier_share = 1.5;
  EXPECT_EQ(field_of(c), "odometry.min_inlier_share");
  c = {};
  c.min_points = 2;
  EXPECT_EQ(field_of(c), "odometry.min_points");
  c = {};
  c.mode = static_cast<EgoMotionMode>(9);
  EXPECT_EQ(field_of(c), "odometry.mode");
  c = {};
  c.voxel_range_share = -1.0;
  EXPECT_THROW(EgoMotionEstimator{c}, ConfigError);
}

TEST(EgoMotionConfig, EveryRowIsValidatedAndSettable) {
  // max_range_m's low end is checked with no minimum range (it must exceed min_range_m).
  EgoMotionConfig base;
  base.min_range_m = 0.0;
  test::check_param_table(EgoMotionConfig::params(), "odometry.", base);
}

TEST(EgoMotionConfig, ModesParseByName) {
  for (EgoMotionMode m :
       {EgoMotionMode::off, EgoMotionMode::automatic, EgoMotionMode::scan, EgoMotionMode::refine}) {
    EXPECT_EQ(parse_ego_motion_mode(to_string(m)), m);
  }
  EXPECT_EQ(parse_ego_motion_mode("auto"), EgoMotionMode::automatic);
  EXPECT_FALSE(parse_ego_motion_mode("automatic"));
  EXPECT_FALSE(parse_ego_motion_mode(""));
}

}  // namespace
}  // namespace fovea::odometry
