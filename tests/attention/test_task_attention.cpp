// Task-driven attention: "depth-edges" and "normals" on synthetic frames of the
// default 450 x 80 grid (noise-free unless stated, so that expectations are exact).

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "fovea/attention/attention.hpp"
#include "synthetic.hpp"

namespace fovea::attention {
namespace {

using testing::columns_az;
using testing::default_grid;
using testing::Grid;
using testing::make_frame;
using testing::paste_plane_patch;
using testing::rows_el;
using testing::wall_range;

class TaskAttention : public ::testing::Test {
 protected:
  // The wall at 5 m with a patch at 3 m covering columns [200, 250) and rows [30, 50).
  Frame box_frame() {
    cv::Mat1f r = wall_range(grid, 5.0, Pose::Identity());
    const auto [az_lo, az_hi] = columns_az(grid, 200, 250);
    const auto [el_lo, el_hi] = rows_el(grid, 30, 50);
    paste_plane_patch(r, grid, Pose::Identity(), 3.0, az_lo, az_hi, el_lo, el_hi);
    return make_frame(grid, 0, r, Pose::Identity());
  }
  // Range along every ray to a floor 0.6 m below the sensor, or to a wall at 8 m.
  Frame floor_frame() {
    cv::Mat1f r(grid.height, grid.width);
    for (int y = 0; y < grid.height; ++y) {
      for (int x = 0; x < grid.width; ++x) {
        const Eigen::Vector3d d = ray_direction(grid.azimuth_rad[static_cast<std::size_t>(x)],
                                                grid.elevation_rad[static_cast<std::size_t>(y)]);
        double s = 8.0 / d.x();
        if (d.z() < 0.0) s = std::min(s, -0.6 / d.z());
        r(y, x) = static_cast<float>(s);
      }
    }
    return make_frame(grid, 0, r, Pose::Identity());
  }
  SaliencyMap run(const std::string& algorithm, const Frame& f,
                  AttentionConfig c = AttentionConfig{}) {
    c.algorithm = algorithm;
    return make_attention(c)->process(f);
  }
  Grid grid = default_grid();
};

// The near side of the box's outline is salient, one pixel wide (jump log(5/3) = 0.51: excess
// 0.51 - 0.51 / 2 = 0.26, beyond full_excess): columns 200 and 249 and rows 30 and 49 of the
// box. The wall beside it (the far side) and the box's and wall's insides are not.
TEST_F(TaskAttention, DepthEdgesMarkTheNearSideOfRangeSteps) {
  const SaliencyMap m = run("depth-edges", box_frame());
  for (int y = 31; y < 49; ++y) {
    EXPECT_FLOAT_EQ(m.saliency(y, 200), 1.0f) << y;
    EXPECT_FLOAT_EQ(m.saliency(y, 249), 1.0f) << y;
    EXPECT_FLOAT_EQ(m.saliency(y, 199), 0.0f) << y;  // the wall, far side
    EXPECT_FLOAT_EQ(m.saliency(y, 250), 0.0f) << y;
    EXPECT_FLOAT_EQ(m.saliency(y, 201), 0.0f) << y;  // inside the box
  }
  for (int x = 201; x < 249; ++x) {
    EXPECT_FLOAT_EQ(m.saliency(30, x), 1.0f) << x;
    EXPECT_FLOAT_EQ(m.saliency(49, x), 1.0f) << x;
    EXPECT_FLOAT_EQ(m.saliency(29, x), 0.0f) << x;
  }
  // Nothing else: the outline only (4 sides of 50 x 20, corners once).
  EXPECT_EQ(cv::countNonZero(m.saliency > 0.0f), 2 * 50 + 2 * 18);
}

// A step of 4% gives an excess of 2% (min_excess): nothing; 8% gives 4%: half way.
TEST_F(TaskAttention, DepthEdgeSaliencyRampsWithTheStep) {
  for (const auto& [near_m, expected] :
       {std::pair{5.0 / std::exp(0.04), 0.0f}, std::pair{5.0 / std::exp(0.08), 0.5f}}) {
    cv::Mat1f r = wall_range(grid, 5.0, Pose::Identity());
    const auto [az_lo, az_hi] = columns_az(grid, 200, 250);
    const auto [el_lo, el_hi] = rows_el(grid, 30, 50);
    // A patch at a constant range along every ray (not a plane): the step is exactly
    // log(5 / near) at the central column's... use the wall's own range times the factor.
    for (int y = 30; y < 50; ++y) {
      for (int x = 200; x < 250; ++x) r(y, x) *= static_cast<float>(near_m / 5.0);
    }
    (void)az_lo, (void)az_hi, (void)el_lo, (void)el_hi;
    const SaliencyMap m = run("depth-edges", make_frame(grid, 0, r));
    // Column 200, row 40: the horizontal excess is the step minus half the wall's own (tiny)
    // curvature term.
    EXPECT_NEAR(m.saliency(40, 200), expected, 0.02f);
  }
}

// A floor at grazing incidence (range changes by up to 18% per row) is not an edge; the far
// floor's curvature stays below min_excess.
TEST_F(TaskAttention, DepthEdgesIgnoreSmoothSlopes) {
  const Frame f = floor_frame();
  const SaliencyMap m = run("depth-edges", f);
  int floor_pixels = 0, salient = 0;
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      // The floor well away from where it meets the wall (a crease there, not a step).
      if (f.range_m(y, x) > 6.5f) continue;
      ++floor_pixels;
      salient += m.saliency(y, x) > 0.0f;
    }
  }
  EXPECT_GT(floor_pixels, 10000);
  EXPECT_EQ(salient, 0);
}

// Invalid pixels never take part: a hole in the wall gives no edge.
TEST_F(TaskAttention, InvalidPixelsAreNotEdges) {
  cv::Mat1f r = wall_range(grid, 5.0, Pose::Identity());
  r(cv::Rect(100, 20, 30, 10)).setTo(0.0f);  // no return
  const SaliencyMap m = run("depth-edges", make_frame(grid, 0, r));
  EXPECT_EQ(cv::countNonZero(m.saliency > 0.0f), 0);
}

// A wedge whose apex points at the sensor along azimuth 0 (the solid x >= 4 + |y|): its two
// faces meet at 90 deg, a crease at the central columns; the faces themselves are flat.
TEST_F(TaskAttention, NormalsMarkCreasesNotFlatFaces) {
  cv::Mat1f r(grid.height, grid.width);
  for (int y = 0; y < grid.height; ++y) {
    for (int x = 0; x < grid.width; ++x) {
      const Eigen::Vector3d d = ray_direction(grid.azimuth_rad[static_cast<std::size_t>(x)],
                                              grid.elevation_rad[static_cast<std::size_t>(y)]);
      r(y, x) = static_cast<float>(4.0 / (d.x() - std::abs(d.y())));
    }
  }
  const SaliencyMap m = run("normals", make_frame(grid, 0, r));
  // Columns 224 and 225 straddle azimuth 0. The normals next to the crease are computed
  // across it (their 5-column smoothing and 4-column baseline span both faces), so they turn
  // gradually: the largest angle to a neighbour 2 columns away is about 37 deg at columns
  // 223-226 (saliency 0.36 measured) and just over 25 deg at 222 and 227.
  for (int y = 10; y < 70; ++y) {
    for (int x = 223; x <= 226; ++x) EXPECT_GT(m.saliency(y, x), 0.3f) << y << "," << x;
    EXPECT_GT(m.saliency(y, 222), 0.0f) << y;
    EXPECT_GT(m.saliency(y, 227), 0.0f) << y;
    EXPECT_FLOAT_EQ(m.saliency(y, 150), 0.0f) << y;
    EXPECT_FLOAT_EQ(m.saliency(y, 300), 0.0f) << y;
  }
  // Away from the crease (more than 4 columns), nothing.
  cv::Mat1f away = m.saliency.clone();
  away.colRange(219, 231).setTo(0.0f);
  EXPECT_EQ(cv::countNonZero(away > 0.0f), 0);
}

// Mode "horizontal": the floor's normals point up (full saliency), the wall's sideways (none).
TEST_F(TaskAttention, NormalsHorizontalModeMarksUpFacingSurfaces) {
  const Frame f = floor_frame();
  AttentionConfig c;
  c.normals.mode = "horizontal";
  const SaliencyMap m = run("normals", f, c);
  int floor_full = 0, floor_pixels = 0, wall_salient = 0;
  for (int y = 2; y < grid.height - 2; ++y) {
    for (int x = 3; x < grid.width - 3; ++x) {
      const bool floor = f.range_m(y, x) < 6.0f;
      const bool wall = f.range_m(y, x) >= 8.0f && y < 30;
      floor_pixels += floor;
      floor_full += floor && m.saliency(y, x) == 1.0f;
      wall_salient += wall && m.saliency(y, x) > 0.0f;
    }
  }
  EXPECT_GT(floor_pixels, 10000);
  EXPECT_EQ(floor_full, floor_pixels);
  EXPECT_EQ(wall_salient, 0);
  // Up comes from the odometry: the same frame reported upside down (roll 180 deg) has its
  // floor facing "down".
  Frame flipped = f;
  Pose roll = Pose::Identity();
  roll.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).matrix();
  flipped.odometry = StampedPose{0.02, roll};
  EXPECT_EQ(cv::countNonZero(run("normals", flipped, c).saliency > 0.0f), 0);
}

// Malformed frames get a zero map of the range image's size, from every algorithm.
TEST_F(TaskAttention, MalformedFramesGiveAZeroMap) {
  Frame f = box_frame();
  f.col_azimuth_rad.pop_back();
  for (const char* name : {"depth-edges", "normals"}) {
    const SaliencyMap m = run(name, f);
    EXPECT_EQ(m.saliency.size(), f.range_m.size()) << name;
    EXPECT_EQ(cv::countNonZero(m.saliency), 0) << name;
  }
}

}  // namespace
}  // namespace fovea::attention
