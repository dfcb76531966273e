// "background-mc", the receding test's sides (background_attention.cpp, accept_receding, step 3
// on warped frames): a nearer moving object in front of one side of an object moving away, and
// static structure whose edges the warp uncovers and misregisters. Default 450 x 80 grid, 12 mm
// range noise, exact odometry, the sensor driving forward at 0.5 m per frame.

#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <random>

#include "fovea/attention/background_attention.hpp"
#include "synthetic.hpp"

namespace fovea::attention {
namespace {

using testing::add_noise;
using testing::default_grid;
using testing::Grid;
using testing::make_frame;
using testing::mean_in;
using testing::paste_plane_rect;
using testing::translation;
using testing::wall_range;

constexpr double kWallX = 40.0;
constexpr double kSensorStep = 0.5;  // m per frame forward

std::unique_ptr<BackgroundAttention> make_mc() {
  BackgroundModelConfig c;
  c.motion_compensation = true;
  return make_background_attention(c);
}

Pose sensor_at(int k) { return translation(kSensorStep * k); }

// Pixels of a face at x = face_x (metres, world) seen from `pose`: nearer than the wall by
// more than 0.5 m and within 0.3 m of the face's range.
cv::Mat1b face_pixels(const Grid& grid, const cv::Mat1f& range, const Pose& pose,
                      double face_x, double y_lo, double y_hi, double z_lo, double z_hi) {
  cv::Mat1f face(range.size(), 0.0f);
  paste_plane_rect(face, grid, pose, face_x, y_lo, y_hi, z_lo, z_hi);
  return (face > 0.0f) & (cv::abs(range - face) < 0.3f);
}

// A static scene seen from the moving sensor: a box in front of the wall and a thin post
// beside it. Their depth edges uncover wall and misregister by fractions of a pixel on every
// frame: farther candidates, which the receding test takes for no object moving away (the
// post's far side is its wall, a few centimetres behind the post's edge pixels).
TEST(RecedingSides, StaticBoxesAndAPostFromAMovingSensorStayUnsalient) {
  const Grid grid = default_grid();
  std::mt19937 rng{22};
  auto a = make_mc();
  int farther = 0;
  for (int k = 0; k < 30; ++k) {
    const Pose pose = translation(kSensorStep * k, 0.05 * k);  // forward and drifting left
    cv::Mat1f r = wall_range(grid, kWallX, pose);
    paste_plane_rect(r, grid, pose, 24.0, -3.0, -1.0, -1.5, 1.0);
    paste_plane_rect(r, grid, pose, 22.0, 1.0, 1.08, -1.5, 2.0);  // a post 8 cm wide
    add_noise(r, rng, 0.012);
    a->process(make_frame(grid, static_cast<std::uint64_t>(k), r, pose));
    if (k < 10) continue;
    const BackgroundModelStats s = a->stats();
    ASSERT_TRUE(s.last.warped) << k;
    farther += s.last.farther;
    EXPECT_EQ(s.last.receding, 0) << k;
  }
  std::printf("farther candidates %d, none receding\n", farther);
  EXPECT_GT(farther, 0);  // the receding test saw the uncovered and misregistered edges
}

// Two faces moving away fast (1 m per frame farther than predicted; ranges 4-16 m and 8-20 m,
// the wall 28-40 m), the nearer one covering the lower two thirds of the farther one's left
// side, as a car ahead covers the cyclist it is about to pass. There the farther face ends at a
// nearer moving object, which says nothing about what it stands in front of; above it, and on
// its right, it stands in front of the wall. It is receding (counting the nearer object as
// "not behind" leaves a third of the left side behind, and it would be relearnt).
TEST(RecedingSides, AFaceMovingAwayBehindAnotherOneIsStillReceding) {
  const Grid grid = default_grid();
  std::mt19937 rng{23};
  auto a = make_mc();
  double far_saliency = 0.0;
  int scored = 0;
  for (int k = 0; k < 24; ++k) {
    const Pose pose = sensor_at(k);
    const double far_x = 8.0 + 1.0 * k, near_x = 4.0 + 1.0 * k;
    cv::Mat1f r = wall_range(grid, kWallX, pose);
    paste_plane_rect(r, grid, pose, far_x, -2.0, 0.0, -0.8, 0.8);
    paste_plane_rect(r, grid, pose, near_x, -0.5, 1.5, -1.0, 0.2);
    add_noise(r, rng, 0.012);
    const SaliencyMap map = a->process(make_frame(grid, static_cast<std::uint64_t>(k), r, pose));
    if (k < 12) continue;
    const cv::Mat1b far_face = face_pixels(grid, r, pose, far_x, -2.0, 0.0, -0.8, 0.8);
    ASSERT_GT(cv::countNonZero(far_face), 30) << k;
    far_saliency += mean_in(map.saliency, far_face);
    ++scored;
  }
  std::printf("farther face saliency %.3f\n", far_saliency / scored);
  EXPECT_GT(far_saliency / scored, 0.5);
}

}  // namespace
}  // namespace fovea::attention
