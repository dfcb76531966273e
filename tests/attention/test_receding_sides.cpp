// "background-mc", the receding test's sides (background_attention.cpp, accept_receding, step 3
// on warped frames) on static structure whose edges the warp uncovers and misregisters: a box
// and a thin post seen from a sensor driving forward at 0.5 m per frame and drifting sideways.
// Default 450 x 80 grid, 12 mm range noise, exact odometry.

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
constexpr double kSensorStep = 0.5;  // m per frame forward

std::unique_ptr<BackgroundAttention> make_mc() {
  BackgroundModelConfig c;
  c.motion_compensation = true;
  return make_background_attention(c);
}

// A static scene seen from the moving sensor: a box in front of the wall and a thin post
// beside it. Their depth edges uncover wall and misregister by fractions of a pixel on every
// frame: farther candidates, none of which the receding test may take for an object moving
// away.
TEST(RecedingSides, StaticBoxesAndAPostFromAMovingSensorTakeNoRecedingPixels) {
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

}  // namespace
}  // namespace fovea::attention
