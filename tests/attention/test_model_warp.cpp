// The motion compensation's warp on its own (fovea/attention/model_warp.hpp): a model on the
// default 450 x 80 grid carried by known motions into the new viewpoint.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "fovea/attention/model_warp.hpp"
#include "synthetic.hpp"

namespace fovea::attention {
namespace {

using testing::column_pitch_rad;
using testing::columns_az;
using testing::default_grid;
using testing::Grid;
using testing::paste_plane_patch;
using testing::rows_el;
using testing::translation;
using testing::wall_range;
using testing::yaw;

// A model made of a range image: mean = range, variance and samples given, labels = a test
// pattern (the column index modulo 256), so that every plane's motion can be followed.
struct Model {
  explicit Model(const cv::Mat1f& range, float variance = 4e-4f, float samples = 20.0f) {
    const std::size_t n = static_cast<std::size_t>(range.rows) * range.cols;
    mean.resize(n);
    var.assign(n, variance);
    count.assign(n, samples);
    label.resize(n);
    for (int y = 0; y < range.rows; ++y) {
      for (int x = 0; x < range.cols; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * range.cols + x;
        mean[i] = range(y, x);
        label[i] = static_cast<std::uint8_t>(x % 256);
      }
    }
  }
  std::vector<float> mean, var, count;
  std::vector<std::uint8_t> label;
};

class Warp : public ::testing::Test {
 protected:
  void SetUp() override { warp.set_grid(grid.elevation_rad, grid.azimuth_rad); }
  ModelWarpCounts run(const Model& m, const Pose& current_from_previous) {
    return warp.warp(current_from_previous, m.mean.data(), m.var.data(), m.count.data(),
                     m.label.data());
  }
  std::size_t index(int y, int x) const { return static_cast<std::size_t>(y) * grid.width + x; }
  float mean_at(int y, int x) { return warp.model()[index(y, x)]; }
  float var_at(int y, int x) { return warp.model()[pixels() + index(y, x)]; }
  float samples_at(int y, int x) { return warp.model()[2 * pixels() + index(y, x)]; }
  std::size_t pixels() const { return static_cast<std::size_t>(grid.width) * grid.height; }

  Grid grid = default_grid();
  ModelWarp warp;
};

TEST_F(Warp, IdentityLeavesTheModelAsItIs) {
  cv::Mat1f range = wall_range(grid, 5.0, Pose::Identity());
  const auto [az_lo, az_hi] = columns_az(grid, 200, 250);
  const auto [el_lo, el_hi] = rows_el(grid, 30, 50);
  paste_plane_patch(range, grid, Pose::Identity(), 3.0, az_lo, az_hi, el_lo, el_hi);
  const Model m(range);
  const ModelWarpCounts c = run(m, Pose::Identity());
  EXPECT_EQ(c.projected, static_cast<int>(pixels()));
  EXPECT_EQ(c.reached, static_cast<int>(pixels()));
  EXPECT_EQ(c.outside + c.occluded + c.cracks + c.uncovered, 0);
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      ASSERT_NEAR(mean_at(y, x), range(y, x), 1e-5f * range(y, x)) << y << "," << x;
      ASSERT_EQ(warp.label()[index(y, x)], m.label[index(y, x)]);
    }
  }
}

// A yaw of exactly k column pitches to the left (world_from_sensor = yaw(k pitch)) makes the
// world appear k columns further right: current_from_previous = yaw(-k pitch) moves column j
// of the model to column j + k, ranges unchanged (a rotation about the sensor's centre), and
// the k columns entering at the left edge are uncovered.
TEST_F(Warp, RotationByExactlyKColumnsShiftsTheModelByKColumns) {
  cv::Mat1f range = wall_range(grid, 5.0, Pose::Identity());
  const auto [az_lo, az_hi] = columns_az(grid, 200, 250);
  const auto [el_lo, el_hi] = rows_el(grid, 30, 50);
  paste_plane_patch(range, grid, Pose::Identity(), 3.0, az_lo, az_hi, el_lo, el_hi);
  Model m(range);
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) m.var[index(y, x)] = 1e-4f * (1 + x % 7);
  }
  for (const int k : {1, 3, 7}) {
    const double angle = k * column_pitch_rad(grid);
    const ModelWarpCounts c = run(m, yaw(-angle));
    EXPECT_EQ(c.uncovered, k * grid.height) << k;
    EXPECT_EQ(c.outside, k * grid.height) << k;
    EXPECT_EQ(c.cracks, 0) << k;
    // A yaw keeps every elevation and shifts every azimuth by exactly k pitches.
    for (int y = 0; y < grid.height; ++y) {
      for (int x = 0; x < k; ++x) ASSERT_EQ(samples_at(y, x), 0.0f) << k;
      for (int x = k; x < grid.width; ++x) {
        ASSERT_NEAR(mean_at(y, x), range(y, x - k), 1e-4f) << k << ": " << y << "," << x;
        ASSERT_EQ(var_at(y, x), m.var[index(y, x - k)]);
        ASSERT_EQ(samples_at(y, x), 20.0f);
        ASSERT_EQ(warp.label()[index(y, x)], m.label[index(y, x - k)]);
      }
    }
  }
}

// The sensor drives 0.2 m towards a wall 5 m ahead: every warped pixel holds the range the
// wall has from the new viewpoint (the sub-pixel correction by the model's gradient keeps the
// error to millimetres where the raw |p'| of the nearest point would be off by the gradient
// times up to half a pixel).
TEST_F(Warp, ForwardTranslationGivesTheWallFromTheNewViewpoint) {
  const cv::Mat1f before = wall_range(grid, 5.0, Pose::Identity());
  const cv::Mat1f after = wall_range(grid, 5.0, translation(0.2));
  const ModelWarpCounts c = run(Model(before), translation(-0.2));
  // The image magnifies by 4%: the outer 2% on each side leaves the grid.
  EXPECT_GT(c.reached, static_cast<int>(0.94 * pixels()));
  int compared = 0;
  double worst = 0.0;
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      if (samples_at(y, x) == 0.0f) continue;
      worst = std::max(worst, static_cast<double>(std::fabs(mean_at(y, x) - after(y, x))));
      ++compared;
    }
  }
  EXPECT_GT(compared, static_cast<int>(0.99 * pixels()));
  EXPECT_LT(worst, 0.005);
}

// A floor 0.6 m below the sensor (range changes by tenths of a metre per row) and a wall at
// 8 m: after 0.1 m forward and a pitch of 0.3 deg, the warped model matches the ranges seen
// from the new pose to within 3 cm on the floor (the linear correction leaves the floor's
// curvature: up to 2.4 cm at 6.4 m); without the correction, the 0.4 row the pitch moves
// is about 0.1 m at 3.5 m (0.27 m per row there).
TEST_F(Warp, SubPixelMotionOverASteepFloorIsCorrectedByTheGradient) {
  const auto scene = [&](const Pose& world_from_sensor) {
    cv::Mat1f r(grid.height, grid.width);
    for (int y = 0; y < grid.height; ++y) {
      for (int x = 0; x < grid.width; ++x) {
        const Eigen::Vector3d d = world_from_sensor.linear() *
                                  ray_direction(grid.azimuth_rad[static_cast<std::size_t>(x)],
                                                grid.elevation_rad[static_cast<std::size_t>(y)]);
        const Eigen::Vector3d o = world_from_sensor.translation();
        double s = (8.0 - o.x()) / d.x();
        if (d.z() < 0.0) s = std::min(s, (-0.6 - o.z()) / d.z());
        r(y, x) = static_cast<float>(s);
      }
    }
    return r;
  };
  Pose moved = translation(0.1);
  moved.linear() = Eigen::AngleAxisd(0.3 * M_PI / 180.0, Eigen::Vector3d::UnitY()).matrix();
  const cv::Mat1f before = scene(Pose::Identity());
  const cv::Mat1f after = scene(moved);
  run(Model(before), moved.inverse());
  int floor_pixels = 0, within = 0;
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      if (samples_at(y, x) == 0.0f || after(y, x) > 7.0f) continue;  // the floor only
      // Not the rows where floor meets wall (a crease, the gradient changes there).
      if (std::fabs(after(y, x) - before(y, x)) > 1.0f) continue;
      ++floor_pixels;
      within += std::fabs(mean_at(y, x) - after(y, x)) < 0.03f;
    }
  }
  EXPECT_GT(floor_pixels, 10000);
  EXPECT_GT(within, 0.98 * floor_pixels) << within << " of " << floor_pixels;
}

// A box 2 m away in front of a wall at 5 m; the sensor moves 0.2 m to its left (+y): the box
// slides right by about 0.1 rad (29 columns), the wall by 0.04 rad (11 columns). Where the box
// now covers wall pixels the nearer surface (the box) wins; the strip of wall that was behind
// the box and is now seen (18 columns) has no model.
TEST_F(Warp, NearestSurfaceWinsAndUncoveredPixelsHaveNoModel) {
  cv::Mat1f range = wall_range(grid, 5.0, Pose::Identity());
  testing::paste_plane_rect(range, grid, Pose::Identity(), 2.0, -0.3, 0.3, -0.3, 0.3);
  const Pose moved = translation(0.0, 0.2);
  cv::Mat1f after = wall_range(grid, 5.0, moved);
  testing::paste_plane_rect(after, grid, moved, 2.0, -0.3, 0.3, -0.3, 0.3);
  const ModelWarpCounts c = run(Model(range), moved.inverse());
  EXPECT_GT(c.occluded, 0);
  const int y = grid.height / 2;
  int box_pixels = 0, box_right = 0, uncovered = 0;
  for (int x = 0; x < grid.width; ++x) {
    const bool box_now = after(y, x) < 3.0f;
    if (box_now) {
      ++box_pixels;
      box_right += std::fabs(mean_at(y, x) - after(y, x)) < 0.01f;
    }
    if (samples_at(y, x) == 0.0f) {
      ++uncovered;
      // Only wall pixels newly seen at the box's left edge (or entering at the image's left).
      EXPECT_GT(after(y, x), 4.0f) << x;
    }
  }
  EXPECT_GT(box_pixels, 60);
  EXPECT_GE(box_right, box_pixels - 1);
  // Entering at the left: the old field's edge ray (45 deg) hits the wall at y = 5 m, seen
  // from the new pose at atan(4.8 / 5) = 0.765 rad, 0.020 rad (5.7 columns) inside the new
  // edge. Revealed: from the box's new edge, atan(0.1 / 2) = 0.050 rad, to where the old ray
  // grazing the box (0.149 rad) met the wall (y = 0.75 m), atan(0.55 / 5) = 0.110 rad: 0.060 rad
  // (17.1 columns). About 23 in all.
  EXPECT_GE(uncovered, 21);
  EXPECT_LE(uncovered, 24);
}

// The AVX2 build is the same code compiled wider, without FMA: the same bits as the baseline
// build on a model with depth edges, unmodelled holes and a motion that is neither a pure shift
// nor a pure translation (so every branch of the scatter and the crack filling runs).
TEST_F(Warp, BothBuildsGiveTheSameBits) {
  if (!warp.use_wide_build(true)) GTEST_SKIP() << "this CPU has no AVX2 (or the build has one)";
  cv::Mat1f range = wall_range(grid, 5.0, Pose::Identity());
  testing::paste_plane_rect(range, grid, Pose::Identity(), 2.0, -0.3, 0.3, -0.3, 0.3);
  testing::paste_plane_rect(range, grid, Pose::Identity(), 3.1, 0.4, 0.9, -0.5, 0.1);
  Model m(range);
  for (std::size_t i = 0; i < m.count.size(); i += 37) m.count[i] = 0.0f;  // no model here
  for (std::size_t i = 0; i < m.var.size(); ++i) m.var[i] = 1e-4f * static_cast<float>(i % 13);
  Pose motion = yaw(0.37 * column_pitch_rad(grid)) * translation(0.031, -0.012, 0.004);
  motion.linear() = motion.linear() * Eigen::AngleAxisd(0.002, Eigen::Vector3d::UnitY()).matrix();
  const ModelWarpCounts wide = run(m, motion);
  const std::vector<float> wide_model = warp.model();
  const std::vector<std::uint8_t> wide_label = warp.label();
  ASSERT_FALSE(warp.use_wide_build(false));
  const ModelWarpCounts base = run(m, motion);
  EXPECT_GT(base.cracks + base.uncovered + base.occluded, 0);
  EXPECT_EQ(wide.projected, base.projected);
  EXPECT_EQ(wide.outside, base.outside);
  EXPECT_EQ(wide.occluded, base.occluded);
  EXPECT_EQ(wide.reached, base.reached);
  EXPECT_EQ(wide.cracks, base.cracks);
  EXPECT_EQ(wide.uncovered, base.uncovered);
  ASSERT_EQ(wide_model.size(), warp.model().size());
  int differing = 0;
  for (std::size_t i = 0; i < wide_model.size(); ++i) {
    differing += std::memcmp(&wide_model[i], &warp.model()[i], sizeof(float)) != 0;
  }
  EXPECT_EQ(differing, 0);
  EXPECT_EQ(wide_label, warp.label());
}

TEST(WarpGrid, BadGridsAreRejected) {
  ModelWarp warp;
  EXPECT_THROW(warp.set_grid({}, {0.1, 0.0}), std::invalid_argument);
  EXPECT_THROW(warp.set_grid({0.1, 0.1}, {0.1, 0.0}), std::invalid_argument);
  EXPECT_THROW(warp.set_grid({0.1, 0.0, 0.05}, {0.1, 0.0}), std::invalid_argument);
  EXPECT_THROW(warp.set_grid({0.1, NAN}, {0.1, 0.0}), std::invalid_argument);
  EXPECT_NO_THROW(warp.set_grid({0.1}, {0.1, 0.0}));
  EXPECT_EQ(warp.width(), 2);
  EXPECT_EQ(warp.height(), 1);
}

}  // namespace
}  // namespace fovea::attention
