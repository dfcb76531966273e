// "background-mc" and small distant objects (background_attention.cpp, size_at_range and
// wide_at_range): a sensor driving forward at 0.8 m per frame towards a wall 80 m ahead, a small
// patch (0.25 m x 0.5 m, a pedestrian's head and shoulders) 36 m ahead moving sideways and
// closing in. At that range it is 2 columns wide and 3 rows tall, under step 5's 12-pixel noise
// size and the warped frames' 4-column sliver width, so without the size tests in metres it
// is never salient. Range noise alone (no patch) must make nothing salient. 450 x 200 grid
// (0.2 deg columns, 0.31 deg rows), 12 mm range noise, exact odometry.

#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "fovea/attention/background_attention.hpp"
#include "synthetic.hpp"

namespace fovea::attention {
namespace {

using namespace testing;  // the synthetic frames (synthetic.hpp)

constexpr double kWallX = 80.0;       // the wall ahead at the first frame, metres
constexpr double kDrive = 0.8;        // the sensor's forward motion per frame, metres
constexpr double kPatchX = 36.0;      // the patch ahead of the sensor at the first frame
constexpr double kPatchClose = 0.15;  // it closes in by this beyond the sensor's motion
constexpr double kPatchSide = 0.12;   // and moves sideways by this per frame
constexpr int kFrames = 24;

struct Outcome {
  double patch_saliency = 0.0;  // mean over the patch's pixels, frames 8 and later
  double rest_saliency = 0.0;   // mean over every other pixel, the same frames
};

// Frame k's range from the sensor at `pose` (before noise): the wall and, in front of it, the
// patch moving sideways and closing in, its face from -half_height_m to +half_height_m.
cv::Mat1f with_patch(const Grid& grid, const Pose& pose, const cv::Mat1f& wall, int k,
                     double half_height_m) {
  cv::Mat1f r = wall.clone();
  const double x = kDrive * k + kPatchX - kPatchClose * k;
  const double y = -1.0 + kPatchSide * k;
  paste_plane_rect(r, grid, pose, x, y, y + 0.25, -half_height_m, half_height_m);
  return r;
}

Outcome run(bool patch) {
  const Grid grid = default_grid(450, 200);
  std::mt19937 rng{11};
  auto a = make_background(true);
  Outcome out;
  SplitSaliency split;
  for (int k = 0; k < kFrames; ++k) {
    const Pose pose = translation(kDrive * k);
    const cv::Mat1f wall = wall_range(grid, kWallX, pose);
    cv::Mat1f r = patch ? with_patch(grid, pose, wall, k, 0.25) : wall.clone();
    add_noise(r, rng, 0.012);
    const Frame f = make_frame(grid, static_cast<std::uint64_t>(k), r, pose);
    const SaliencyMap map = a->process(f);
    if (k < 8) continue;
    const cv::Mat1b on_patch = f.range_m < (wall - 5.0f);
    if (patch) {
      const int pixels = cv::countNonZero(on_patch);
      EXPECT_GE(pixels, 4) << k;
      EXPECT_LT(pixels, 12) << k;  // below the noise size in pixels
    }
    split.add(map.saliency, on_patch, patch);
  }
  out.patch_saliency = split.object_mean();
  out.rest_saliency = split.rest_mean();
  return out;
}

TEST(SmallObjects, DistantPatchUnderThePixelSizesIsSalient) {
  const Outcome o = run(true);
  std::printf("patch saliency %.3f, rest %.5f\n", o.patch_saliency, o.rest_saliency);
  EXPECT_GT(o.patch_saliency, 0.5);
  EXPECT_LT(o.rest_saliency, 0.001);
}

TEST(SmallObjects, RangeNoiseAloneIsNotSalient) {
  const Outcome o = run(false);
  EXPECT_EQ(o.rest_saliency, 0.0);
}

// A strip as narrow (2 columns at 36 m) but 3.6 m tall, moving the same way: what a facade's
// edge misregistered by the warp looks like, many metres tall. It stays a sliver.
TEST(SmallObjects, TallNarrowStripStaysASliver) {
  const Grid grid = default_grid(450, 200);
  std::mt19937 rng{11};
  auto a = make_background(true);
  SplitSaliency split;
  for (int k = 0; k < kFrames; ++k) {
    const Pose pose = translation(kDrive * k);
    const cv::Mat1f wall = wall_range(grid, kWallX, pose);
    cv::Mat1f r = with_patch(grid, pose, wall, k, 1.8);
    add_noise(r, rng, 0.012);
    const Frame f = make_frame(grid, static_cast<std::uint64_t>(k), r, pose);
    const SaliencyMap map = a->process(f);
    if (k < 8) continue;
    split.add(map.saliency, f.range_m < (wall - 5.0f));
  }
  EXPECT_EQ(split.object_mean(), 0.0);
}

}  // namespace
}  // namespace fovea::attention
