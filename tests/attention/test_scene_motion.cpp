// Step 4 (overall scene motion) of "background-mc" on synthetic frames: a wall at 5 m on the
// default 450 x 80 grid with 12 mm range noise. On a frame whose model is in its viewpoint, a
// big close object is not scene motion; motion the odometry does not explain still is.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <optional>
#include <random>

#include "fovea/attention/attention.hpp"
#include "fovea/attention/background_attention.hpp"
#include "synthetic.hpp"

namespace fovea::attention {
namespace {

using testing::add_noise;
using testing::default_grid;
using testing::Grid;
using testing::make_frame;
using testing::mean_in;
using testing::rect_mask;
using testing::translation;
using testing::wall_range;
using testing::yaw;

constexpr double kNoiseM = 0.012;
constexpr double kWallM = 5.0;

std::unique_ptr<BackgroundAttention> make_mc() {
  BackgroundModelConfig c;
  c.motion_compensation = true;
  return make_background_attention(c);
}

class SceneMotion : public ::testing::Test {
 protected:
  cv::Mat1f wall(const Pose& pose) {
    cv::Mat1f r = wall_range(grid, kWallM, pose);
    add_noise(r, rng, kNoiseM);
    return r;
  }
  Frame frame(const cv::Mat1f& range, std::optional<Pose> odometry) {
    return make_frame(grid, number++, range, odometry);
  }
  cv::Size size() const { return {grid.width, grid.height}; }

  Grid grid = default_grid();
  std::mt19937 rng{4};
  std::uint64_t number = 0;
};

// A close panel (1.5 m) enters from the left until it fills 40% of the image (80% of the rows,
// half of the columns), a truck passing the sensor, while a small robot (3 m) crosses on the
// right. The model is in each frame's viewpoint (a still sensor with its odometry, or a moving
// one with exact odometry): the panel is one span of azimuth, not scene motion, so step 4 does
// not fire and the robot stays salient. The paper's share test alone drops every candidate
// from the frame the panel passes 35%.
TEST_F(SceneMotion, BigCloseObjectIsNotSceneMotion) {
  for (const bool moving : {false, true}) {
    SCOPED_TRACE(moving ? "moving sensor" : "still sensor");
    auto a = make_mc();
    const auto pose_at = [&](int k) { return moving ? translation(0.024 * k) : Pose::Identity(); };
    int k = 0;
    for (; k < 30; ++k) a->process(frame(wall(pose_at(k)), pose_at(k)));
    const int full = grid.width / 2;  // 64 rows x 225 columns = 40% of 450 x 80
    for (int step = 1; step <= 10; ++step, ++k) {
      const Pose pose = pose_at(k);
      cv::Mat1f r = wall(pose);
      const cv::Rect panel(0, 8, std::min(full, full * step / 6), 64);
      const cv::Rect robot(330 + 3 * step, 30, 30, 20);
      r(panel).setTo(1.5f);
      r(robot).setTo(3.0f);
      const SaliencyMap s = a->process(frame(r, pose));
      const BackgroundModelStats st = a->stats();
      EXPECT_FALSE(st.last.scene_motion) << "step " << step;
      EXPECT_GT(mean_in(s.saliency, rect_mask(size(), robot)), 0.99) << "step " << step;
      if (step == 6) {
        // The panel's first frame at 40%: over the share, but in one span (later frames learn
        // it at step 5's fast rate).
        EXPECT_TRUE(st.last.scene_motion_compact) << "step " << step;
        EXPECT_EQ(st.last.warped, moving);
        EXPECT_TRUE(st.last.compensated);
      }
    }
    EXPECT_EQ(a->stats().scene_motion_events, 0u);
  }
}

// A still sensor whose odometry reports it still (the model is taken to be in place) lurches
// unreported: 0.3 m forward and 3 deg of yaw. Every part of the field moves, so step 4 still
// fires and the model restarts from the new view.
TEST_F(SceneMotion, UnreportedJoltOfAStillSensorIsSceneMotion) {
  auto a = make_mc();
  for (int k = 0; k < 30; ++k) a->process(frame(wall(Pose::Identity()), Pose::Identity()));
  Pose jolted = translation(0.3);
  jolted.linear() = yaw(3.0 * M_PI / 180.0).linear();
  const SaliencyMap s = a->process(frame(wall(jolted), Pose::Identity()));
  const BackgroundModelStats st = a->stats();
  EXPECT_TRUE(st.last.compensated);
  EXPECT_TRUE(st.last.scene_motion);
  EXPECT_FALSE(st.last.scene_motion_compact);
  EXPECT_EQ(st.scene_motion_events, 1u);
  EXPECT_EQ(cv::countNonZero(s.saliency), 0);
  // Relearnt at rate 1: the next frames of the new view are quiet.
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(mean_in(a->process(frame(wall(jolted), Pose::Identity())).saliency), 0.001);
  }
  EXPECT_EQ(a->stats().scene_motion_events, 1u);
}

// Where the model is not in the frame's viewpoint the share alone decides, as in the paper,
// however the candidates lie: a moving sensor without odometry, and one whose odometry the
// image rejects (it reports 1 m forward; the sensor turned 4 deg).
TEST_F(SceneMotion, UnexplainedMotionWithoutAWarpIsSceneMotion) {
  {
    auto a = make_mc();
    for (int k = 0; k < 30; ++k) a->process(frame(wall(Pose::Identity()), std::nullopt));
    a->process(frame(wall(translation(0.5)), std::nullopt));
    EXPECT_FALSE(a->stats().last.compensated);
    EXPECT_TRUE(a->stats().last.scene_motion);
  }
  {
    auto a = make_mc();
    for (int k = 0; k < 30; ++k) a->process(frame(wall(Pose::Identity()), Pose::Identity()));
    Pose turned = Pose::Identity();
    turned.linear() = yaw(4.0 * M_PI / 180.0).linear();
    a->process(frame(wall(turned), translation(1.0)));
    const BackgroundModelStats st = a->stats();
    EXPECT_TRUE(st.last.compensation_rejected);
    EXPECT_FALSE(st.last.compensated);
    EXPECT_TRUE(st.last.scene_motion);
    EXPECT_EQ(st.compensation_rejected_frames, 1u);
  }
}

// A full turn of azimuth (360 columns of 1 deg, a sphere of 5 m round the sensor): a close
// object over the columns' seam (the last 90 columns and the first 90, 80% of the rows: 40% of
// the image) is one span round the seam, not two halves of the field; the same object in the
// middle of the columns is judged alike.
TEST_F(SceneMotion, ASpanWrapsRoundAFullTurn) {
  Grid turn;
  turn.width = 360;
  turn.height = 40;
  for (int i = 0; i < turn.height; ++i) turn.elevation_rad.push_back((15.0 - i) * M_PI / 180.0);
  for (int j = 0; j < turn.width; ++j) {
    turn.azimuth_rad.push_back(M_PI - (j + 0.5) * M_PI / 180.0);
  }
  const auto sphere = [&] {
    cv::Mat1f r(turn.height, turn.width, static_cast<float>(kWallM));
    add_noise(r, rng, kNoiseM);
    return r;
  };
  for (const int first : {270, 90}) {
    SCOPED_TRACE(first == 270 ? "over the seam" : "in the middle");
    auto a = make_mc();
    std::uint64_t n = 0;
    for (; n < 30; ++n) a->process(make_frame(turn, n, sphere(), Pose::Identity()));
    cv::Mat1f r = sphere();
    for (int c = first; c < first + 180; ++c) {
      for (int i = 4; i < 36; ++i) r(i, c % turn.width) = 1.5f;
    }
    a->process(make_frame(turn, n, r, Pose::Identity()));
    EXPECT_FALSE(a->stats().last.scene_motion);
    EXPECT_TRUE(a->stats().last.scene_motion_compact);
  }
}

}  // namespace
}  // namespace fovea::attention
