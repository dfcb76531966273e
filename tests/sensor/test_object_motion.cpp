// Scene::moving_object_motion: each moving object's range and range rate from the sensor, and
// its own motion along the line of sight, against hand-computed values.

#include <gtest/gtest.h>

#include <cmath>

#include "fovea/sensor/scene.hpp"
#include "scene_fixtures.hpp"

namespace fovea::sensor {
namespace {

using Eigen::Vector3d;
using testing::object;

Pose at(double x, double y = 0.0) {
  Pose p = Pose::Identity();
  p.translation() = Vector3d(x, y, 0.0);
  return p;
}

// The sensor drives along +x at 8 m/s from the origin; a car ahead starts at 14 m and drives
// the same way at 10.5 m/s (range rate +2.5, own motion +10.5); an oncoming one from 70 m at
// -9 m/s (range rate -17, own -9); a static moving-flagged box beside the road at (20, 5) and
// a static wall that is not a moving object (left out).
TEST(ObjectMotion, RangeRateFromTheSensorAndOwnMotion) {
  SceneDefinition d;
  d.frames = 10;
  d.frame_rate_hz = 10.0;
  SceneObject ahead = object(100, {Primitive::sphere({0, 0, 0}, 0.5, 0.5f)}, true);
  ahead.name = "car ahead";
  ahead.motion = PoseTrack({{0.0, at(14.0)}, {1.0, at(24.5)}});
  SceneObject oncoming = object(101, {Primitive::sphere({0, 0, 0}, 0.5, 0.5f)}, true);
  oncoming.motion = PoseTrack({{0.0, at(70.0)}, {1.0, at(61.0)}});
  SceneObject standing = object(102, {Primitive::sphere({20, 5, 0}, 0.5, 0.5f)}, true);
  SceneObject wall = object(1, {Primitive::sphere({30, -5, 0}, 1.0, 0.5f)});
  d.objects = {wall, ahead, oncoming, standing};
  d.sensor = PoseTrack({{0.0, at(0.0)}, {1.0, at(8.0)}});
  const Scene s(std::move(d));
  const auto m = s.moving_object_motion(0.5, 5);
  ASSERT_TRUE(m.has_value());
  ASSERT_EQ(m->size(), 3u);
  EXPECT_EQ((*m)[0].name, "car ahead");
  EXPECT_EQ((*m)[0].id, 100);
  EXPECT_NEAR((*m)[0].range_m, 14.0 + 2.5 * 0.5, 1e-9);
  EXPECT_NEAR((*m)[0].range_rate_mps, 2.5, 1e-6);
  EXPECT_NEAR((*m)[0].own_range_rate_mps, 10.5, 1e-6);
  EXPECT_NEAR((*m)[1].range_rate_mps, -17.0, 1e-6);
  EXPECT_NEAR((*m)[1].own_range_rate_mps, -9.0, 1e-6);
  // The standing box at (20, 5) seen from (4, 0): range rate -8 cos(angle), no own motion.
  const double dx = 16.0, dy = 5.0;
  EXPECT_NEAR((*m)[2].range_m, std::hypot(dx, dy), 1e-9);
  EXPECT_NEAR((*m)[2].range_rate_mps, -8.0 * dx / std::hypot(dx, dy), 1e-5);
  EXPECT_NEAR((*m)[2].own_range_rate_mps, 0.0, 1e-9);
}

// Parts sharing an id are one object: its point is the mean of their centres.
TEST(ObjectMotion, PartsOfOneIdAreOneObject) {
  SceneDefinition d;
  SceneObject a = object(7, {Primitive::sphere({10, 1, 0}, 0.5, 0.5f)}, true);
  SceneObject b = object(7, {Primitive::sphere({10, -1, 0}, 0.5, 0.5f)}, true);
  d.objects = {a, b};
  d.sensor = PoseTrack::constant(Pose::Identity());
  const Scene s(std::move(d));
  const auto m = s.moving_object_motion(0.0, 0);
  ASSERT_TRUE(m.has_value());
  ASSERT_EQ(m->size(), 1u);
  EXPECT_NEAR((*m)[0].range_m, 10.0, 1e-9);
  EXPECT_NEAR((*m)[0].range_rate_mps, 0.0, 1e-9);
}

}  // namespace
}  // namespace fovea::sensor
