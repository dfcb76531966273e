// "background-mc" and objects moving away from a moving sensor (background_attention.cpp, step 3
// on warped frames): a box the model learnt that drives away ahead of the sensor is farther
// than the carried model predicts on every frame, yet it stays salient; a wall revealed where a
// learnt box has gone is farther too, and is relearnt, not salient. Default 450 x 80 grid,
// 12 mm range noise, exact odometry.

#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <random>

#include "fovea/attention/background_attention.hpp"
#include "synthetic.hpp"

namespace fovea::attention {
namespace {

using namespace testing;  // the synthetic frames (synthetic.hpp)

constexpr double kWallX = 40.0;
constexpr double kSensorStep = 0.5;  // m per frame forward (5 m/s at 10 Hz)

Pose sensor_at(int k) { return translation(kSensorStep * k); }

// The box's pixels: nearer than the wall by more than 0.5 m.
cv::Mat1b box_pixels(const Grid& grid, const cv::Mat1f& range, const Pose& pose) {
  return range < (wall_range(grid, kWallX, pose) - 0.5f);
}

// A 2 m x 1.6 m box face ahead, from 4 m, driving away at 1 m per frame (10 m/s at 10 Hz,
// faster than the sensor): its range grows 0.5 m per frame, and the model carried as a static
// scene predicts it 0.5 m nearer each frame, so it is 1 m farther than predicted.
TEST(Receding, ABoxDrivingAwayAheadOfAMovingSensorStaysSalient) {
  const Grid grid = default_grid();
  double saliency[2] = {0.0, 0.0}, rest[2] = {1.0, 1.0};
  int receding = 0;
  for (const bool mc : {false, true}) {
    std::mt19937 rng{11};
    auto a = make_background(mc);
    SplitSaliency split;
    for (int k = 0; k < 24; ++k) {
      const Pose pose = sensor_at(k);
      cv::Mat1f r = wall_range(grid, kWallX, pose);
      paste_plane_rect(r, grid, pose, 4.0 + 1.0 * k, -1.0, 1.0, -0.8, 0.8);
      add_noise(r, rng, 0.012);
      const Frame f = make_frame(grid, static_cast<std::uint64_t>(k), r, pose);
      const SaliencyMap map = a->process(f);
      if (k < 12) continue;
      const cv::Mat1b box = box_pixels(grid, f.range_m, pose);
      ASSERT_GT(cv::countNonZero(box), 100) << k;
      split.add(map.saliency, box);
      if (mc) receding += a->stats().last.receding;
    }
    saliency[mc ? 1 : 0] = split.object_mean();
    rest[mc ? 1 : 0] = split.rest_mean();
  }
  std::printf("box saliency: compensated %.3f (rest %.4f), plain step 2 %.3f\n", saliency[1],
              rest[1], saliency[0]);
  EXPECT_GT(receding, 0);
  EXPECT_GT(saliency[1], 0.5);
  EXPECT_LT(rest[1], 0.005);
  // The paper's closer / farther rule alone relearns it as background.
  EXPECT_LT(saliency[0], 0.1);
}

// A static box learnt by the model is taken away at frame 12: the wall it hid is farther than
// the model there, and joins the wall around it, so it is background change: not salient.
TEST(Receding, TheWallRevealedWhereABoxWasIsNotSalient) {
  const Grid grid = default_grid();
  std::mt19937 rng{12};
  auto a = make_background(true);
  int farther = 0;
  for (int k = 0; k < 18; ++k) {
    const Pose pose = sensor_at(k);
    cv::Mat1f r = wall_range(grid, kWallX, pose);
    cv::Mat1f with_box = r.clone();
    paste_plane_rect(with_box, grid, pose, 6.0, -0.5, 0.5, -0.4, 0.4);
    const cv::Mat1b revealed = box_pixels(grid, with_box, pose);
    if (k < 12) r = with_box;
    add_noise(r, rng, 0.012);
    const SaliencyMap map =
        a->process(make_frame(grid, static_cast<std::uint64_t>(k), r, pose));
    if (k < 12) continue;
    const BackgroundModelStats s = a->stats();
    EXPECT_TRUE(s.last.warped) << k;
    EXPECT_EQ(s.last.receding, 0) << k;
    farther += s.last.farther;
    EXPECT_LT(mean_in(map.saliency, revealed), 0.01) << k;
    EXPECT_LT(mean_in(map.saliency), 0.001) << k;
  }
  EXPECT_GT(farther, 500);  // the revealed wall was farther than the model, and relearnt
}

}  // namespace
}  // namespace fovea::attention
