// "background-mc" and objects closing in slowly (background_attention.cpp, hold_trends): a box
// in view from the first frame, learnt as background, that approaches by 8 cm per frame is
// absorbed by a Gaussian model that learns at 1 / n (the lag stays inside a sigma that grows
// with it): only its growing edges are ever salient, and on a panning sensor, where the warp
// carries its model with it, nothing. The trend rule finds more of it on a still sensor and
// finds it on a panning one; noise alone makes no salient pixel. Default 450 x 80 grid, 12 mm
// range noise, exact odometry.

#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <random>

#include "fovea/attention/background_attention.hpp"
#include "fovea/core/units.hpp"
#include "synthetic.hpp"

namespace fovea::attention {
namespace {

using namespace testing;  // the synthetic frames (synthetic.hpp)

constexpr double kWallX = 20.0;
constexpr double kBoxX = 12.0;       // the box's face at the first frame, metres
constexpr double kBoxStep = 0.08;    // it comes nearer by this per frame
constexpr int kFrames = 30;

// The sensor's pose on frame k: still, or panning left by `pan_rad` per frame.
Pose sensor_at(int k, double pan_rad) { return yaw(pan_rad * k); }

struct Outcome {
  double box_saliency = 0.0;   // mean over the box's pixels, frames 10 and later
  double rest_saliency = 0.0;  // mean over every other pixel, the same frames
  int approaching = 0;         // BackgroundFrameCounts::approaching, summed over the run
};

// A 1.2 m x 0.8 m box face straight ahead (in view from the first frame) closing in on the
// sensor, in front of a wall.
Outcome run(bool compensate, double pan_rad, bool box) {
  const Grid grid = default_grid();
  std::mt19937 rng{7};
  auto a = make_background(compensate);
  Outcome out;
  SplitSaliency split;
  for (int k = 0; k < kFrames; ++k) {
    const Pose pose = sensor_at(k, pan_rad);
    cv::Mat1f r = wall_range(grid, kWallX, pose);
    if (box) paste_plane_rect(r, grid, pose, kBoxX - kBoxStep * k, -0.6, 0.6, -0.4, 0.4);
    add_noise(r, rng, 0.012);
    const Frame f = make_frame(grid, static_cast<std::uint64_t>(k), r, pose);
    const SaliencyMap map = a->process(f);
    out.approaching += a->stats().last.approaching;
    if (k < 10) continue;
    const cv::Mat1b on_box = f.range_m < (wall_range(grid, kWallX, pose) - 1.0f);
    if (box) {
      EXPECT_GT(cv::countNonZero(on_box), 20) << k;
    }
    split.add(map.saliency, on_box, box);
  }
  out.box_saliency = split.object_mean();
  out.rest_saliency = split.rest_mean();
  return out;
}

TEST(Approaching, ABoxClosingInWithinTheMatchBandIsFoundOnAStillSensor) {
  const Outcome plain = run(false, 0.0, true);
  const Outcome compensated = run(true, 0.0, true);
  std::printf("still sensor: box saliency %.3f (rest %.4f, %d approaching), background %.3f\n",
              compensated.box_saliency, compensated.rest_saliency, compensated.approaching,
              plain.box_saliency);
  // The paper's model learns the approach into its variance: only the edges the box grows
  // into are salient (a third of its pixels' saliency).
  EXPECT_LT(plain.box_saliency, 0.34);
  EXPECT_GT(compensated.approaching, 0);
  EXPECT_GT(compensated.box_saliency, plain.box_saliency + 0.05);
  EXPECT_LT(compensated.rest_saliency, 0.001);
}

TEST(Approaching, ABoxClosingInIsFoundOnAPanningSensor) {
  // 0.6 deg per frame (15 deg/s at 25 Hz): three columns of 0.2 deg; the model is warped.
  const double pan = 0.6 * kPi / 180.0;
  const Outcome compensated = run(true, pan, true);
  std::printf("panning sensor: box saliency %.3f (rest %.4f, %d approaching)\n",
              compensated.box_saliency, compensated.rest_saliency, compensated.approaching);
  // Without the trend rule the warped model carries the box as background: saliency 0.
  EXPECT_GT(compensated.approaching, 0);
  EXPECT_GT(compensated.box_saliency, 0.1);
  EXPECT_LT(compensated.rest_saliency, 0.001);
}

TEST(Approaching, RangeNoiseAloneIsNoTrend) {
  for (const double pan : {0.0, 0.6 * kPi / 180.0}) {
    const Outcome wall = run(true, pan, false);
    std::printf("wall only, pan %.4f rad: %d approaching, saliency %.5f\n", pan, wall.approaching,
                wall.rest_saliency);
    EXPECT_EQ(wall.rest_saliency, 0.0) << pan;
    // Scattered noise runs may complete (odds 0.16^3 per pixel), none becomes salient.
    EXPECT_LT(wall.approaching, kFrames * 450 * 80 / 1000) << pan;
  }
}

}  // namespace
}  // namespace fovea::attention
