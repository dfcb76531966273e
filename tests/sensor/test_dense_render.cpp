// render_dense: the range-sequence pixel convention, values, truth and odometry.

#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/core.hpp>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"
#include "fovea/sensor/dense_render.hpp"
#include "fovea/sensor/scene.hpp"
#include "scene_fixtures.hpp"

namespace fovea::sensor {
namespace {

using Eigen::Vector3d;

using testing::object;

/// A wall 4 m ahead (reflectivity 0.8) and, optionally, a moving sphere.
Scene wall_scene(std::optional<Vector3d> sphere = std::nullopt,
                 const PoseTrack& sensor = PoseTrack::constant(Pose::Identity())) {
  SceneDefinition d;
  d.frames = 10;
  d.objects = {object(1, {Primitive::plane({4, 0, 0}, {-1, 0, 0}, 0.8f)}, false)};
  if (sphere) d.objects.push_back(object(2, {Primitive::sphere(*sphere, 0.3, 0.5f)}, true));
  d.sensor = sensor;
  return Scene(std::move(d));
}

/// A world that cannot tell what moves (a replay without masks): the same wall, no truth.
class NoTruthWorld final : public World {
 public:
  NoTruthWorld() { info_.has_truth = false; }
  const WorldInfo& info() const override { return info_; }
  WorldHit cast(double, std::uint32_t, double az, double el) const override {
    WorldHit h;
    h.has_truth = false;
    const Vector3d d = ray_direction(az, el);
    if (d.x() <= 0) return h;
    h.hit = true;
    h.range_m = 4.0 / d.x();
    h.reflectivity = 1.0f;
    h.cos_incidence = d.x();
    return h;
  }
  std::optional<Pose> true_pose(double, std::uint32_t) const override { return std::nullopt; }
  std::optional<std::vector<ElevationInterval>> moving_extent(double, std::uint32_t,
                                                              const Field&) const override {
    return std::nullopt;
  }

 private:
  WorldInfo info_;
};

TEST(DenseRender, GridConvention) {
  DenseGrid grid;
  grid.width = 8;
  grid.height = 4;
  grid.fov_h_deg = 80.0;
  grid.fov_v_deg = 40.0;
  const Frame f = render_dense(wall_scene(), 3, grid);
  ASSERT_EQ(f.col_azimuth_rad.size(), 8u);
  ASSERT_EQ(f.row_elevation_rad.size(), 4u);
  EXPECT_NEAR(f.col_azimuth_rad[0], deg_to_rad(35.0), 1e-12);  // left edge: 40 - 5
  EXPECT_NEAR(f.col_azimuth_rad[7], deg_to_rad(-35.0), 1e-12);
  EXPECT_NEAR(f.row_elevation_rad[0], deg_to_rad(15.0), 1e-12);  // top: 20 - 5
  EXPECT_NEAR(f.row_elevation_rad[3], deg_to_rad(-15.0), 1e-12);
  EXPECT_EQ(f.width(), 8);
  EXPECT_EQ(f.height(), 4);
  EXPECT_EQ(f.number, 3u);
  EXPECT_EQ(f.kind, FrameKind::uniform);
  EXPECT_DOUBLE_EQ(f.start_time_s, 3 / 25.0);
  EXPECT_DOUBLE_EQ(f.end_time_s, 3 / 25.0);
}

TEST(DenseRender, OffCentreGridIsCentredWhereAsked) {
  DenseGrid grid;
  grid.width = 8;
  grid.height = 4;
  grid.fov_h_deg = 80.0;
  grid.fov_v_deg = 40.0;
  grid.az_center_deg = 10.0;
  grid.el_center_deg = -4.75;
  const Frame f = render_dense(wall_scene(), 3, grid);
  EXPECT_NEAR(f.col_azimuth_rad[0], deg_to_rad(45.0), 1e-12);
  EXPECT_NEAR(f.col_azimuth_rad[7], deg_to_rad(-25.0), 1e-12);
  EXPECT_NEAR(f.row_elevation_rad[0], deg_to_rad(10.25), 1e-12);
  EXPECT_NEAR(f.row_elevation_rad[3], deg_to_rad(-19.75), 1e-12);
  grid.el_center_deg = 75.0;  // top edge at 95 deg
  try {
    grid.validate();
    ADD_FAILURE() << "accepted a grid beyond +90 deg";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "export.el_center_deg") << e.what();
  }
}

TEST(DenseRender, RangeAndIntensityOfAWall) {
  DenseGrid grid;
  grid.width = 20;
  grid.height = 10;
  const Frame f = render_dense(wall_scene(), 0, grid);
  for (const auto& [i, j] : {std::pair{0, 0}, std::pair{4, 13}, std::pair{9, 19}}) {
    const double az = f.col_azimuth_rad[static_cast<std::size_t>(j)];
    const double el = f.row_elevation_rad[static_cast<std::size_t>(i)];
    const double c = std::cos(az) * std::cos(el);  // the ray's x component
    EXPECT_NEAR(f.range_m(i, j), 4.0 / c, 1e-4);
    EXPECT_NEAR(f.intensity(i, j), 0.8 * c, 1e-6);
    EXPECT_EQ(f.valid(i, j), 255);
    EXPECT_EQ(f.truth(i, j), kTruthBackground);
  }
}

TEST(DenseRender, NoHitIsZeroAndInvalid) {
  SceneDefinition d;
  d.objects = {object(1, {Primitive::sphere({5, 0, 0}, 0.5, 0.5f)}, false)};
  const Scene s(std::move(d));
  DenseGrid grid;
  grid.width = 9;
  grid.height = 9;
  const Frame f = render_dense(s, 0, grid);
  EXPECT_EQ(f.valid(0, 0), 0);
  EXPECT_FLOAT_EQ(f.range_m(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(f.intensity(0, 0), 0.0f);
  EXPECT_EQ(f.truth(0, 0), kTruthBackground);
  EXPECT_EQ(f.valid(4, 4), 255);  // the centre pixel looks straight at the sphere
  EXPECT_NEAR(f.range_m(4, 4), 4.5, 1e-5);
}

TEST(DenseRender, LeftIsLeftAndUpIsUp) {
  DenseGrid grid;
  grid.width = 90;
  grid.height = 62;
  // +y is the sensor's left: the sphere must appear in the left half only.
  const Frame left = render_dense(wall_scene(Vector3d(3, 1.5, 0)), 0, grid);
  const int cols = grid.width / 2;
  EXPECT_GT(cv::countNonZero(left.truth.colRange(0, cols)), 10);
  EXPECT_EQ(cv::countNonZero(left.truth.colRange(cols, grid.width)), 0);
  // Above the axis: the top rows only.
  const Frame up = render_dense(wall_scene(Vector3d(3, 0, 1.2)), 0, grid);
  const int rows = grid.height / 2;
  EXPECT_GT(cv::countNonZero(up.truth.rowRange(0, rows)), 10);
  EXPECT_EQ(cv::countNonZero(up.truth.rowRange(rows, grid.height)), 0);
  // Truth marks exactly the valid pixels whose ray hits the sphere (range below the wall's).
  for (int i = 0; i < grid.height; ++i) {
    for (int j = 0; j < grid.width; ++j) {
      const double az = up.col_azimuth_rad[static_cast<std::size_t>(j)];
      const double el = up.row_elevation_rad[static_cast<std::size_t>(i)];
      const bool sphere = up.range_m(i, j) < 4.0 / (std::cos(az) * std::cos(el)) - 1e-3;
      EXPECT_EQ(up.truth(i, j) == kTruthMoving, sphere) << i << "," << j;
    }
  }
}

TEST(DenseRender, OdometryIsTheTruePoseAtTheFrameTime) {
  Pose a = Pose::Identity(), b = Pose::Identity();
  b.translation() = Vector3d(1.0, 0.0, 0.0);
  const Scene s = wall_scene(std::nullopt, PoseTrack({{0.0, a}, {0.4, b}}));
  DenseGrid grid;
  grid.width = 4;
  grid.height = 4;
  const Frame f = render_dense(s, 5, grid);  // t = 0.2 s: halfway
  ASSERT_TRUE(f.odometry.has_value());
  EXPECT_DOUBLE_EQ(f.odometry->time_s, 0.2);
  EXPECT_TRUE(f.odometry->world_from_sensor.translation().isApprox(Vector3d(0.5, 0, 0)));
  // And the rays leave from there: the wall is 3.5 m away along each ray's x.
  const double c = std::cos(f.col_azimuth_rad[1]) * std::cos(f.row_elevation_rad[1]);
  EXPECT_NEAR(f.range_m(1, 1), 3.5 / c, 1e-4);
}

TEST(DenseRender, WorldWithoutTruthLeavesTruthEmpty) {
  DenseGrid grid;
  grid.width = 6;
  grid.height = 5;
  const Frame f = render_dense(NoTruthWorld(), 0, grid);
  EXPECT_FALSE(f.has_truth());
  EXPECT_FALSE(f.odometry.has_value());
  EXPECT_EQ(cv::countNonZero(f.valid), 30);
}

TEST(DenseRender, GridValidationNamesTheField) {
  const auto field_of = [](const DenseGrid& g) {
    try {
      g.validate();
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("none");
  };
  DenseGrid g;
  EXPECT_EQ(field_of(g), "none");
  g.width = 0;
  EXPECT_EQ(field_of(g), "export.width");
  g = {};
  g.height = 20001;
  EXPECT_EQ(field_of(g), "export.height");
  g = {};
  g.fov_h_deg = 0.0;
  EXPECT_EQ(field_of(g), "export.fov_h_deg");
  g = {};
  g.fov_v_deg = 180.0;
  EXPECT_EQ(field_of(g), "export.fov_v_deg");
  g.fov_v_deg = std::nan("");
  EXPECT_EQ(field_of(g), "export.fov_v_deg");
  EXPECT_THROW(render_dense(wall_scene(), 0, g), ConfigError);
}

}  // namespace
}  // namespace fovea::sensor
