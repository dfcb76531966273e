// "background-mc" and a small object closing in from the first frame (background_attention.cpp,
// fill_trend_holes): a robot-sized box (0.5 m x 0.7 m, four rows of 0.78 deg at 12.7 m) learnt
// as background at start-up, approaching by 8 cm per frame. Its evidence is a patchwork: pixels
// beyond the match band, and between them matches closer than their model whose run of such
// frames is still short. Step 5 on warped frames asks for runs 4 columns wide and 2 rows tall,
// so a patchwork is cut into slivers and noise and relearnt. Filling the holes between closer
// candidates makes it one object early in the run, on a still and on a panning sensor; noise
// alone still makes nothing salient. Default 450 x 80 grid, 12 mm range noise, exact odometry.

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
constexpr double kBoxX = 12.7;     // the box's face at the first frame, metres
constexpr double kBoxStep = 0.08;  // it comes nearer by this per frame
constexpr int kFrames = 16;

struct Outcome {
  int salient_frames = 0;   // frames on which some box pixel is salient
  int first_salient = -1;   // the first of them, -1: none
  double rest_salient = 0;  // salient pixels off the box, summed over the run
  int approaching = 0;      // BackgroundFrameCounts::approaching, summed over the run
};

// The box straight ahead (world y, z in [-0.25, 0.25] x [-0.35, 0.35]) before a wall; the
// sensor still or panning left by `pan_rad` per frame (the box stays in view).
Outcome run(double pan_rad, bool box, std::uint32_t seed) {
  const Grid grid = default_grid();
  std::mt19937 rng{seed};
  auto a = make_background(true);
  Outcome out;
  for (int k = 0; k < kFrames; ++k) {
    const Pose pose = yaw(pan_rad * k);
    const cv::Mat1f wall = wall_range(grid, kWallX, pose);
    cv::Mat1f r = wall.clone();
    if (box) paste_plane_rect(r, grid, pose, kBoxX - kBoxStep * k, -0.25, 0.25, -0.35, 0.35);
    add_noise(r, rng, 0.012);
    const Frame f = make_frame(grid, static_cast<std::uint64_t>(k), r, pose);
    const SaliencyMap map = a->process(f);
    out.approaching += a->stats().last.approaching;
    const cv::Mat1b on_box = r < (wall - 1.0f);
    const cv::Mat1b salient = map.saliency > 0.0f;
    const int on = cv::countNonZero(salient & on_box);
    out.rest_salient += cv::countNonZero(salient) - on;
    if (on > 0) {
      ++out.salient_frames;
      if (out.first_salient < 0) out.first_salient = k;
    }
  }
  return out;
}

TEST(ApproachingSmall, ARobotSizedBoxInViewFromStartUpIsFoundEarly) {
  for (const double pan_deg : {0.0, 0.4, 0.6, 0.8}) {  // 0, 10, 15, 20 deg/s at 25 Hz
    for (const std::uint32_t seed : {3u, 11u}) {
      const Outcome o = run(deg_to_rad(pan_deg), true, seed);
      std::printf("pan %.1f deg/frame, seed %u: box salient on %d of %d frames (first %d), %d "
                  "approaching, %.0f salient pixels off the box\n",
                  pan_deg, seed, o.salient_frames, kFrames, o.first_salient, o.approaching,
                  o.rest_salient);
      // Found within the first half of the run and kept: the patchwork is one object.
      EXPECT_GE(o.first_salient, 0) << pan_deg << " " << seed;
      EXPECT_LE(o.first_salient, kFrames / 2) << pan_deg << " " << seed;
      EXPECT_GE(o.salient_frames, kFrames / 3) << pan_deg << " " << seed;
      EXPECT_EQ(o.rest_salient, 0.0) << pan_deg << " " << seed;
    }
  }
}

TEST(ApproachingSmall, HolesAreFilledOnlyBetweenCandidates) {
  // The wall alone: closer-than-model matches are scattered noise, and filling needs a
  // candidate at both ends of a hole, so nothing becomes salient.
  for (const double pan_deg : {0.0, 0.6}) {
    const Outcome o = run(deg_to_rad(pan_deg), false, 5);
    EXPECT_EQ(o.rest_salient, 0.0) << pan_deg;
    EXPECT_EQ(o.salient_frames, 0) << pan_deg;
  }
}

}  // namespace
}  // namespace fovea::attention
