// Scene::moving_extent against hand-computed angular extents, occlusion and field clipping.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"
#include "fovea/sensor/scene.hpp"
#include "scene_fixtures.hpp"

namespace fovea::sensor {
namespace {

using Eigen::Vector3d;

using testing::object;

std::vector<ElevationInterval> extent(const std::vector<SceneObject>& objects,
                                      const Pose& sensor = Pose::Identity()) {
  SceneDefinition d;
  d.objects = objects;
  d.sensor = PoseTrack::constant(sensor);
  const Scene s(std::move(d));
  const auto e = s.moving_extent(0.0, 0, Field{deg_to_rad(90.0), deg_to_rad(62.5)});
  EXPECT_TRUE(e.has_value());
  return e.value_or(std::vector<ElevationInterval>{});
}

// The documented accuracy: boundaries within 0.01 deg of the truth plus the 0.2 deg column
// spacing's effect on round silhouettes; 0.03 deg covers both.
const double kTol = deg_to_rad(0.03);

TEST(MovingExtent, SphereStraightAheadIsTwoArcsines) {
  const double r = 0.5, d = 5.0;
  const auto e = extent({object(1, {Primitive::sphere({d, 0, 0}, r, 0.5f)}, true)});
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NEAR(e[0].top_rad, std::asin(r / d), kTol);
  EXPECT_NEAR(e[0].bottom_rad, -std::asin(r / d), kTol);
  EXPECT_NEAR(e[0].extent_rad(), 2.0 * std::asin(r / d), 2.0 * kTol);
}

TEST(MovingExtent, RaisedSphereIsCentredOnItsElevation) {
  const Vector3d c(5.0, 1.0, 1.0);
  const double r = 0.4;
  const auto e = extent({object(1, {Primitive::sphere(c, r, 0.5f)}, true)});
  ASSERT_EQ(e.size(), 1u);
  const double el = std::atan2(c.z(), std::hypot(c.x(), c.y()));
  const double half = std::asin(r / c.norm());  // the tangent cone's half angle
  EXPECT_NEAR(e[0].top_rad, el + half, kTol);
  EXPECT_NEAR(e[0].bottom_rad, el - half, kTol);
}

TEST(MovingExtent, OcclusionHidesTheLowerHalf) {
  // A static wall from the floor up to z = 0 (the sensor's height) in front of the sphere hides
  // everything below elevation 0.
  const double r = 0.5, d = 5.0;
  const auto e =
      extent({object(1, {Primitive::sphere({d, 0, 0}, r, 0.5f)}, true),
              object(2, {Primitive::aligned_box({2.5, -3, -2}, {2.6, 3, 0}, 0.5f)}, false)});
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NEAR(e[0].top_rad, std::asin(r / d), kTol);
  EXPECT_NEAR(e[0].bottom_rad, 0.0, kTol);
}

TEST(MovingExtent, StaticObjectsAloneGiveAnEmptyExtent) {
  const auto e = extent({object(1, {Primitive::sphere({5, 0, 0}, 0.5, 0.5f)}, false)});
  EXPECT_TRUE(e.empty());
}

TEST(MovingExtent, OutsideTheHorizontalFieldIsEmpty) {
  // At azimuth 60 deg, beyond the 45 deg half field; its angular radius is 5.7 deg.
  const double az = deg_to_rad(60.0);
  const auto e = extent(
      {object(1, {Primitive::sphere({5 * std::cos(az), 5 * std::sin(az), 0}, 0.5, 0.5f)}, true)});
  EXPECT_TRUE(e.empty());
  // Behind the sensor: empty as well.
  EXPECT_TRUE(extent({object(1, {Primitive::sphere({-5, 0, 0}, 0.5, 0.5f)}, true)}).empty());
}

TEST(MovingExtent, ClippedToTheVerticalField) {
  // A tall pole 2 m ahead from z = -3 to z = 0.5: its foot is below the field's -31.25 deg.
  const auto e =
      extent({object(1, {Primitive::aligned_box({2.0, -0.1, -3.0}, {2.2, 0.1, 0.5}, 0.5f)}, true)});
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NEAR(e[0].top_rad, std::atan2(0.5, 2.0), kTol);
  EXPECT_NEAR(e[0].bottom_rad, -deg_to_rad(62.5) / 2.0, 1e-12);
}

TEST(MovingExtent, TwoObjectsAtDifferentHeightsGiveTwoIntervals) {
  const auto e = extent({object(1, {Primitive::sphere({5, 1, -1}, 0.3, 0.5f)}, true),
                         object(2, {Primitive::sphere({6, -1, 2}, 0.3, 0.5f)}, true)});
  ASSERT_EQ(e.size(), 2u);
  const Vector3d high(6, -1, 2), low(5, 1, -1);
  const auto el = [](const Vector3d& c) { return std::atan2(c.z(), std::hypot(c.x(), c.y())); };
  EXPECT_NEAR(e[0].top_rad, el(high) + std::asin(0.3 / high.norm()), kTol);  // top first
  EXPECT_NEAR(e[1].bottom_rad, el(low) - std::asin(0.3 / low.norm()), kTol);
}

TEST(MovingExtent, BarOverheadPeaksBetweenItsCorners) {
  // A long bar (y in [-10, 10]) passing above the sensor: its corners are at low elevations,
  // but straight ahead its front top edge is at atan(1.1 / 1.95). The lowest visible point in
  // the field is the bar's far bottom edge at the field's edge, az 45 deg: atan(1 / (2.05
  // sqrt 2)).
  const auto e =
      extent({object(1, {Primitive::aligned_box({1.95, -10, 1.0}, {2.05, 10, 1.1}, 0.5f)}, true)});
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NEAR(e[0].top_rad, std::atan2(1.1, 1.95), kTol);
  EXPECT_NEAR(e[0].bottom_rad, std::atan2(1.0, 2.05 * std::sqrt(2.0)), kTol);
}

TEST(MovingExtent, FollowsTheSensorPose) {
  // The sensor 1 m up and pitched 10 deg up: a sphere at the sensor's height straight ahead is
  // seen 10 deg below the optical axis.
  Pose sensor = Pose::Identity();
  sensor.linear() = Eigen::AngleAxisd(deg_to_rad(-10.0), Vector3d::UnitY()).toRotationMatrix();
  sensor.translation() = Vector3d(0, 0, 1);
  const auto e = extent({object(1, {Primitive::sphere({5, 0, 1}, 0.5, 0.5f)}, true)}, sensor);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NEAR(0.5 * (e[0].top_rad + e[0].bottom_rad), -deg_to_rad(10.0), kTol);
  EXPECT_NEAR(e[0].extent_rad(), 2.0 * std::asin(0.1), 2.0 * kTol);
}

TEST(MovingExtent, MatchesABruteForceFineGrid) {
  // Reference: every ray of a 0.02 x 0.05 deg grid over a 20 x 20 deg field, rows kept where
  // any ray hits a moving object. Moving: a turned box, a cylinder and a ball partly hidden by a
  // static bar; a static plate hides the box's middle, splitting its extent in two.
  Pose turned = Pose::Identity();
  turned.linear() =
      (Eigen::AngleAxisd(0.4, Vector3d::UnitZ()) * Eigen::AngleAxisd(0.3, Vector3d::UnitX()))
          .toRotationMatrix();
  turned.translation() = Vector3d(6, 0.6, 0.2);
  Pose lying = Pose::Identity();
  lying.linear() = Eigen::AngleAxisd(1.2, Vector3d::UnitY()).toRotationMatrix();
  lying.translation() = Vector3d(7, -1.2, -1.5);
  const std::vector<SceneObject> objects = {
      object(1, {Primitive::box(turned, Vector3d(0.3, 0.2, 0.4), 0.5f)}, true),
      object(2, {Primitive::cylinder(lying, 0.15, 0.6, 0.5f)}, true),
      object(3, {Primitive::sphere({5, -0.3, 1.1}, 0.25, 0.5f)}, true),
      object(4, {Primitive::aligned_box({3, -3, 0.12}, {3.05, 3, 0.2}, 0.5f)}, false),
      object(5, {Primitive::aligned_box({4, -0.6, 0.95}, {4.1, 0.1, 1.0}, 0.5f)}, false)};
  SceneDefinition d;
  d.objects = objects;
  const Scene s(std::move(d));
  const double fov = deg_to_rad(20.0);
  const auto got = s.moving_extent(0.0, 0, Field{fov, fov});
  ASSERT_TRUE(got.has_value());

  const double row_step = deg_to_rad(0.02), col_step = deg_to_rad(0.05);
  const int rows = static_cast<int>(std::round(fov / row_step)) + 1;
  const int cols = static_cast<int>(std::round(fov / col_step)) + 1;
  std::vector<ElevationInterval> expected;
  bool inside = false;
  for (int i = 0; i < rows; ++i) {
    const double el = fov / 2 - i * row_step;
    bool hit = false;
    for (int j = 0; j < cols && !hit; ++j) {
      const WorldHit h = s.cast(0.0, 0, fov / 2 - j * col_step, el);
      hit = h.hit && h.moving;
    }
    if (hit && !inside) expected.push_back({el + (i > 0 ? row_step / 2 : 0.0), 0.0});
    if (hit) expected.back().bottom_rad = el - (i + 1 < rows ? row_step / 2 : 0.0);
    inside = hit;
  }
  ASSERT_EQ(got->size(), expected.size());
  ASSERT_GE(expected.size(), 3u);  // ball, upper and lower box parts (+ cylinder, merged or not)
  for (std::size_t k = 0; k < expected.size(); ++k) {
    EXPECT_NEAR((*got)[k].top_rad, expected[k].top_rad, deg_to_rad(0.03)) << k;
    EXPECT_NEAR((*got)[k].bottom_rad, expected[k].bottom_rad, deg_to_rad(0.03)) << k;
  }
}

TEST(MovingExtent, RejectsBadFields) {
  SceneDefinition d;
  d.objects = {object(1, {Primitive::sphere({5, 0, 0}, 0.5, 0.5f)}, true)};
  const Scene s(std::move(d));
  EXPECT_THROW(s.moving_extent(0.0, 0, Field{0.0, 1.0}), ConfigError);
  EXPECT_THROW(s.moving_extent(0.0, 0, Field{1.0, std::nan("")}), ConfigError);
}

}  // namespace
}  // namespace fovea::sensor
