// "background-mc": the background model with motion compensation (BackgroundModelConfig::
// motion_compensation) on synthetic frames of the default 450 x 80 grid: a wall at 5 m with a
// box 3 m away, 12 mm range noise, and a sensor that moves.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <random>

#include "fovea/attention/attention.hpp"
#include "fovea/attention/background_attention.hpp"
#include "synthetic.hpp"

namespace fovea::attention {
namespace {

using namespace testing;  // the synthetic frames (synthetic.hpp)

class MotionCompensation : public ::testing::Test {
 protected:
  // The static scene seen from `pose`: the wall at 5 m and a 1 m x 1 m box face at 3 m.
  cv::Mat1f scene(const Pose& pose) {
    cv::Mat1f r = wall_range(grid, 5.0, pose);
    paste_plane_rect(r, grid, pose, 3.0, -0.5, 0.5, -0.5, 0.5);
    add_noise(r, rng, 0.012);
    return r;
  }
  // The sensor's pose at frame k: driving forward 0.025 m and sideways 0.01 m per frame and
  // turning left 0.2 deg per frame (0.6 m/s forward and 5 deg/s at 25 Hz: twice the built-in
  // scenes' motion between two processed frames).
  static Pose pose_at(int k) {
    Pose p = translation(0.025 * k, 0.01 * k);
    p.linear() = yaw(0.2 * M_PI / 180.0 * k).linear();
    return p;
  }

  Grid grid = default_grid();
  std::mt19937 rng{6};
};

// The test: a pure sensor translation over a static scene gives near-zero saliency
// after compensation: driving forward 0.024 m per processed frame (0.3 m/s, every second
// frame at 25 Hz) towards the wall and the box, with exact odometry.
TEST_F(MotionCompensation, PureTranslationOverAStaticSceneIsNotSalient) {
  auto compensated = make_background(true);
  double salient = 0.0;
  for (int k = 0; k < 40; ++k) {
    const Pose pose = translation(0.024 * k);
    const Frame f = make_frame(grid, static_cast<std::uint64_t>(k), scene(pose), pose);
    const SaliencyMap a = compensated->process(f);
    if (k >= 5) salient += cv::countNonZero(a.saliency > 0.0f);
  }
  const BackgroundModelStats s = compensated->stats();
  EXPECT_EQ(s.compensated_frames, 39u);  // every frame after the first
  EXPECT_EQ(s.compensation_rejected_frames, 0u);
  // Near zero: under 0.005% of the 35 x 36,000 pixels scored.
  EXPECT_LT(salient, 60.0);
}

// A box moving towards the sensor while the sensor moves is still found.
TEST_F(MotionCompensation, MovingObjectIsFoundUnderSensorMotion) {
  double object_saliency[2] = {0.0, 0.0};
  for (bool mc : {true, false}) {
    auto a = make_background(mc);
    SaliencyMap map;
    Frame f;
    for (int k = 0; k < 25; ++k) {
      const Pose pose = pose_at(k);
      cv::Mat1f r = wall_range(grid, 5.0, pose);
      // A world-fixed patch 0.6 m wide whose distance shrinks 0.1 m per frame from frame 15.
      const double x = k < 15 ? 4.5 : 4.5 - 0.1 * (k - 14);
      paste_plane_rect(r, grid, pose, x, 0.2, 0.8, -0.3, 0.3);
      add_noise(r, rng, 0.012);
      f = make_frame(grid, static_cast<std::uint64_t>(k), r, pose);
      map = a->process(f);
    }
    // The object's pixels: nearer than the wall by more than 0.2 m.
    const cv::Mat1b object = f.range_m < (wall_range(grid, 5.0, pose_at(24)) - 0.2f);
    ASSERT_GT(cv::countNonZero(object), 100);
    cv::Mat1b rest;
    cv::bitwise_not(object, rest);
    EXPECT_LT(mean_in(map.saliency, rest), 0.002);
    object_saliency[mc ? 1 : 0] = mean_in(map.saliency, object);
  }
  // Measured: 0.49 with compensation, 0.00 without (the plain model misses it).
  std::printf("object saliency: compensated %.3f, plain %.3f\n", object_saliency[1],
              object_saliency[0]);
  EXPECT_GT(object_saliency[1], 0.4);
  EXPECT_GT(object_saliency[1], 1.5 * object_saliency[0]);
}

// Pixels the motion uncovers (the wall behind the box, seen as the sensor moves sideways) have
// no model: they are learnt, never salient, and the warp counts them.
TEST_F(MotionCompensation, UncoveredPixelsRelearnWithoutBeingSalient) {
  auto a = make_background(true);
  int uncovered = 0;
  for (int k = 0; k < 12; ++k) {
    const Pose pose = translation(0.0, 0.05 * k);  // sideways, 0.05 m per frame
    const Frame f = make_frame(grid, static_cast<std::uint64_t>(k), scene(pose), pose);
    const SaliencyMap map = a->process(f);
    const BackgroundModelStats s = a->stats();
    if (k > 0) {
      uncovered += s.last.warp_uncovered;
      EXPECT_TRUE(s.last.compensated);
      // Every uncovered pixel is learnt this frame (no model, not a candidate).
      EXPECT_GE(s.last.learnt, s.last.warp_uncovered - 1);
      EXPECT_EQ(cv::countNonZero(map.saliency > 0.0f), 0) << k;
    }
  }
  EXPECT_GE(uncovered, 11 * 80);  // at least a column a frame
}

// Wrong odometry (reporting a 3 deg turn per frame while the sensor stands still) is detected
// from the image: the warped model matches fewer pixels than the unwarped one, the warp is
// not used, the frames are counted, and the static scene stays quiet.
TEST_F(MotionCompensation, WrongOdometryIsDetectedAndFallsBack) {
  auto a = make_background(true);
  int salient = 0;
  for (int k = 0; k < 20; ++k) {
    const Pose reported = yaw(3.0 * M_PI / 180.0 * k);
    const Frame f =
        make_frame(grid, static_cast<std::uint64_t>(k), scene(Pose::Identity()), reported);
    const SaliencyMap map = a->process(f);
    if (k > 3) salient += cv::countNonZero(map.saliency > 0.0f);
  }
  const BackgroundModelStats s = a->stats();
  EXPECT_EQ(s.compensation_rejected_frames, 19u);
  EXPECT_EQ(s.compensated_frames, 0u);
  EXPECT_GT(s.last.matches_unwarped, 30000);
  EXPECT_LT(s.last.matches_warped, s.last.matches_unwarped - 1000);
  EXPECT_EQ(salient, 0);
}

// Without odometry nothing is warped (and nothing is counted as rejected).
TEST_F(MotionCompensation, WithoutOdometryNothingIsWarped) {
  auto a = make_background(true);
  for (int k = 0; k < 5; ++k) {
    a->process(make_frame(grid, static_cast<std::uint64_t>(k), scene(Pose::Identity())));
  }
  EXPECT_EQ(a->stats().compensated_frames, 0u);
  EXPECT_EQ(a->stats().compensation_rejected_frames, 0u);
}

// A still sensor: "background-mc" gives exactly what "background" gives (same saliency, bit for
// bit), since the warp is skipped for the identity motion, when no candidate matches a
// neighbour's model (no depth edge moved: the edge match, test_edge_match.cpp, has nothing to do).
TEST_F(MotionCompensation, StillSensorGivesExactlyTheBackgroundResult) {
  auto compensated = make_background(true);
  auto plain = make_background(false);
  double highest = 0.0;
  for (int k = 0; k < 15; ++k) {
    cv::Mat1f r = scene(Pose::Identity());
    if (k > 8)
      paste_plane_rect(r, grid, Pose::Identity(), 2.0, -0.2 + 0.1 * k, 0.4 + 0.1 * k, -0.3, 0.3);
    const Frame f = make_frame(grid, static_cast<std::uint64_t>(k), r, Pose::Identity());
    const SaliencyMap a = compensated->process(f);
    const SaliencyMap b = plain->process(f);
    ASSERT_EQ(cv::countNonZero(a.saliency != b.saliency), 0) << k;
    double hi = 0.0;
    cv::minMaxLoc(b.saliency, nullptr, &hi);
    highest = std::max(highest, hi);
  }
  EXPECT_GT(highest, 0.5);  // the moving patch was found: the maps compared are not all zero
}

// On a warped frame the sliver test asks for four columns: a candidate exactly three columns
// wide (drawn in image space, 3 m in front of the wall, from frame 10) is cut as a sliver while
// the sensor moves, and kept on a still sensor, whose model is never warped
// (min_component_cols, 3, applies there).
TEST_F(MotionCompensation, WarpedFramesAskForWiderComponents) {
  const auto salient_pixels = [&](bool moving, int* slivers) {
    BackgroundModelConfig c;
    c.motion_compensation = true;
    auto a = make_background_attention(c);
    int salient = 0;
    *slivers = 0;
    for (int k = 0; k < 14; ++k) {
      const Pose pose = moving ? translation(0.01 * k) : Pose::Identity();
      cv::Mat1f r = wall_range(grid, 5.0, pose);
      add_noise(r, rng, 0.012);
      if (k >= 10) r(cv::Rect(200, 30, 3, 12)).setTo(2.0f);
      const SaliencyMap map = a->process(make_frame(grid, static_cast<std::uint64_t>(k), r, pose));
      if (k < 10) continue;
      salient += cv::countNonZero(map.saliency(cv::Rect(200, 30, 3, 12)) > 0.0f);
      *slivers += a->stats().last.slivers;
      EXPECT_EQ(a->stats().last.warped, moving) << k;
    }
    return salient;
  };
  int slivers = 0;
  EXPECT_EQ(salient_pixels(true, &slivers), 0);
  EXPECT_GE(slivers, 4 * 36);
  EXPECT_GE(salient_pixels(false, &slivers), 4 * 30);
}

}  // namespace
}  // namespace fovea::attention
