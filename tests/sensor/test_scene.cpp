// Scene: ray casting against hand-computed distances, keyframes, joints, sensor pose, truth.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"
#include "fovea/sensor/scene.hpp"
#include "scene_fixtures.hpp"

namespace fovea::sensor {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

Pose make_pose(const Vector3d& t, double yaw_deg = 0.0, double pitch_deg = 0.0) {
  Pose p = Pose::Identity();
  p.linear() = (Eigen::AngleAxisd(deg_to_rad(yaw_deg), Vector3d::UnitZ()) *
                Eigen::AngleAxisd(deg_to_rad(pitch_deg), Vector3d::UnitY()))
                   .toRotationMatrix();
  p.translation() = t;
  return p;
}

using testing::object;

/// A scene with the sensor at `sensor` (default: the origin, level, looking along +x).
Scene make_scene(std::vector<SceneObject> objects, const Pose& sensor = Pose::Identity()) {
  SceneDefinition d;
  d.name = "test";
  d.objects = std::move(objects);
  d.sensor = PoseTrack::constant(sensor);
  return Scene(std::move(d));
}

WorldHit cast_deg(const Scene& s, double az_deg, double el_deg, double time_s = 0.0) {
  return s.cast(time_s, 0, deg_to_rad(az_deg), deg_to_rad(el_deg));
}

constexpr double kTol = 1e-9;

TEST(SceneCast, InfinitePlaneBelow) {
  const Scene s = make_scene({object(1, {Primitive::plane({0, 0, -1}, {0, 0, 1}, 0.3f)})});
  const WorldHit h = cast_deg(s, 10.0, -30.0);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.range_m, 2.0, kTol);        // 1 / sin 30
  EXPECT_NEAR(h.cos_incidence, 0.5, kTol);  // sin 30
  EXPECT_FLOAT_EQ(h.reflectivity, 0.3f);
  EXPECT_EQ(h.object, 1);
  EXPECT_FALSE(h.moving);
  EXPECT_FALSE(cast_deg(s, 0.0, 10.0).hit);  // looking up: nothing
  // Nearly horizontal: the hit lies beyond max_range (20 m): 1 / sin(2 deg) = 28.7 m.
  EXPECT_FALSE(cast_deg(s, 0.0, -2.0).hit);
}

TEST(SceneCast, RectangleHasEdges) {
  // A 2 m wide (y), 1 m high (z) rectangle at x = 3 facing the sensor.
  Pose p = Pose::Identity();
  p.linear().col(0) = Vector3d::UnitY();
  p.linear().col(1) = Vector3d::UnitZ();
  p.linear().col(2) = Vector3d::UnitX();
  p.translation() = Vector3d(3, 0, 0);
  const Scene s = make_scene({object(2, {Primitive::rectangle(p, Vector2d(1.0, 0.5), 0.7f)})});
  EXPECT_NEAR(cast_deg(s, 0, 0).range_m, 3.0, kTol);
  const WorldHit inside = s.cast(0, 0, std::atan2(0.9, 3.0), 0.0);
  ASSERT_TRUE(inside.hit);
  EXPECT_NEAR(inside.range_m, std::hypot(3.0, 0.9), kTol);
  EXPECT_NEAR(inside.cos_incidence, 3.0 / std::hypot(3.0, 0.9), kTol);
  EXPECT_FALSE(s.cast(0, 0, std::atan2(1.1, 3.0), 0.0).hit);
  EXPECT_FALSE(s.cast(0, 0, 0.0, std::atan2(0.6, 3.0)).hit);
  EXPECT_TRUE(s.cast(0, 0, 0.0, std::atan2(0.4, 3.0)).hit);
}

TEST(SceneCast, BoxFromOutsideAndOblique) {
  const Scene s = make_scene({object(3, {Primitive::aligned_box({2, -1, -1}, {4, 1, 1}, 0.5f)})});
  const WorldHit front = cast_deg(s, 0, 0);
  ASSERT_TRUE(front.hit);
  EXPECT_NEAR(front.range_m, 2.0, kTol);
  EXPECT_NEAR(front.cos_incidence, 1.0, kTol);
  const WorldHit oblique = cast_deg(s, 20, 0);
  ASSERT_TRUE(oblique.hit);
  EXPECT_NEAR(oblique.range_m, 2.0 / std::cos(deg_to_rad(20)), kTol);
  EXPECT_NEAR(oblique.cos_incidence, std::cos(deg_to_rad(20)), kTol);
  // A box off to the left (y in [1, 3]) shows its side face y = 1 for az in (atan 1/4,
  // atan 1/2) and its front face x = 2 beyond.
  const Scene left = make_scene({object(3, {Primitive::aligned_box({2, 1, -1}, {4, 3, 1}, 0.5f)})});
  const WorldHit side = cast_deg(left, 20, 0);
  ASSERT_TRUE(side.hit);
  EXPECT_NEAR(side.range_m, 1.0 / std::sin(deg_to_rad(20)), kTol);
  EXPECT_NEAR(side.cos_incidence, std::sin(deg_to_rad(20)), kTol);
  const WorldHit face = cast_deg(left, 40, 0);
  EXPECT_NEAR(face.range_m, 2.0 / std::cos(deg_to_rad(40)), kTol);
  EXPECT_NEAR(face.cos_incidence, std::cos(deg_to_rad(40)), kTol);
  EXPECT_FALSE(cast_deg(left, 10, 0).hit);
  EXPECT_FALSE(cast_deg(s, 180, 0).hit);  // behind the sensor
}

TEST(SceneCast, BoxFromInsideHitsItsInnerWall) {
  const Scene s =
      make_scene({object(4, {Primitive::aligned_box({-1, -2, -0.5}, {3, 2, 0.5}, 0.5f)})});
  EXPECT_NEAR(cast_deg(s, 0, 0).range_m, 3.0, kTol);
  EXPECT_NEAR(cast_deg(s, 90, 0).range_m, 2.0, kTol);
  EXPECT_NEAR(cast_deg(s, 180, 0).range_m, 1.0, kTol);
  const WorldHit up = cast_deg(s, 0, 30);
  EXPECT_NEAR(up.range_m, 1.0, kTol);  // 0.5 / sin 30, at x = cos 30 < 3
  EXPECT_NEAR(up.cos_incidence, 0.5, kTol);
}

TEST(SceneCast, RotatedBoxShowsItsEdge) {
  // A 2 m cube at x = 5 turned 45 deg about z: the ray along x meets its vertical edge.
  const Scene s = make_scene(
      {object(5, {Primitive::box(make_pose({5, 0, 0}, 45.0), Vector3d(1, 1, 1), 0.5f)})});
  const WorldHit h = cast_deg(s, 0.0, 0.0);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.range_m, 5.0 - std::sqrt(2.0), kTol);
  EXPECT_NEAR(h.cos_incidence, std::sqrt(0.5), 1e-6);
  // Slightly to the left the ray meets the face y' = +1 (normal (-1, 1, 0) / sqrt2), whose
  // plane is (-px + 5 + py) / sqrt2 = 1: t = (5 / sqrt2 - 1) / ((cos a - sin a) / sqrt2).
  const double az = std::atan2(0.2, 5.0);
  const WorldHit f = s.cast(0, 0, az, 0.0);
  ASSERT_TRUE(f.hit);
  const double c = (std::cos(az) - std::sin(az)) / std::sqrt(2.0);
  EXPECT_NEAR(f.range_m, (5.0 / std::sqrt(2.0) - 1.0) / c, kTol);
  EXPECT_NEAR(f.cos_incidence, c, kTol);
}

TEST(SceneCast, CylinderSide) {
  const Scene s =
      make_scene({object(6, {Primitive::cylinder(make_pose({4, 0, 0}), 1.0, 1.0, 0.5f)})});
  EXPECT_NEAR(cast_deg(s, 0, 0).range_m, 3.0, kTol);
  // A ray passing the axis at 0.5 m: t = 4 cos a - sqrt(1 - 0.25), |cos| = sqrt(0.75).
  const double a = std::asin(0.5 / 4.0);
  const WorldHit h = s.cast(0, 0, a, 0.0);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.range_m, 4.0 * std::cos(a) - std::sqrt(0.75), kTol);
  EXPECT_NEAR(h.cos_incidence, std::sqrt(0.75), 1e-9);
  // The front rim is 1 m high at 3 m: just below it the side is hit, just above it the ray
  // rises over the top cap (the sensor is below it) and hits nothing.
  EXPECT_NEAR(s.cast(0, 0, 0.0, std::atan2(0.99, 3.0)).range_m, std::hypot(3.0, 0.99), kTol);
  EXPECT_FALSE(s.cast(0, 0, 0.0, std::atan2(1.01, 3.0)).hit);
}

TEST(SceneCast, CylinderCapsAnyAxis) {
  // Axis along x from 3 to 5: the ray along x meets the cap at x = 3.
  const Scene along_x =
      make_scene({object(7, {Primitive::cylinder_between({3, 0, 0}, {5, 0, 0}, 0.5, 0.5f)})});
  const WorldHit cap = cast_deg(along_x, 0, 0);
  ASSERT_TRUE(cap.hit);
  EXPECT_NEAR(cap.range_m, 3.0, kTol);
  EXPECT_NEAR(cap.cos_incidence, 1.0, kTol);
  // Axis along y through x = 4: the ray along x meets its side at x = 3.
  const Scene along_y =
      make_scene({object(8, {Primitive::cylinder_between({4, -1, 0}, {4, 1, 0}, 1.0, 0.5f)})});
  EXPECT_NEAR(cast_deg(along_y, 0, 0).range_m, 3.0, kTol);
  // A vertical cylinder below the sensor, top cap at z = -2: looking down 80 deg the ray meets
  // the cap at x = 2 cot 80 = 0.353 < 0.5.
  const Scene below =
      make_scene({object(9, {Primitive::cylinder_between({0, 0, -3}, {0, 0, -2}, 0.5, 0.5f)})});
  const WorldHit down = cast_deg(below, 0, -80);
  ASSERT_TRUE(down.hit);
  EXPECT_NEAR(down.range_m, 2.0 / std::sin(deg_to_rad(80)), kTol);
  EXPECT_NEAR(down.cos_incidence, std::sin(deg_to_rad(80)), kTol);
  EXPECT_NEAR(cast_deg(below, 0, -90).range_m, 2.0, kTol);
}

TEST(SceneCast, SphereOutsideAndInside) {
  const Scene s = make_scene({object(10, {Primitive::sphere({5, 0, 0}, 1.0, 0.5f)})});
  EXPECT_NEAR(cast_deg(s, 0, 0).range_m, 4.0, kTol);
  // Grazing at 0.6 m off the centre: t = 5 cos a - sqrt(1 - 0.36), |cos| = 0.8.
  const double a = std::asin(0.6 / 5.0);
  const WorldHit h = s.cast(0, 0, 0.0, a);
  EXPECT_NEAR(h.range_m, 5.0 * std::cos(a) - 0.8, kTol);
  EXPECT_NEAR(h.cos_incidence, 0.8, 1e-9);
  EXPECT_FALSE(s.cast(0, 0, std::asin(1.01 / 5.0), 0.0).hit);
  const Scene inside = make_scene({object(11, {Primitive::sphere({0, 0, 0}, 2.0, 0.5f)})});
  for (const double az : {0.0, 77.0, -150.0}) {
    const WorldHit in = cast_deg(inside, az, 20);
    EXPECT_NEAR(in.range_m, 2.0, kTol);
    EXPECT_NEAR(in.cos_incidence, 1.0, kTol);
  }
}

TEST(SceneCast, NearestHitWinsWhateverTheOrder) {
  const Primitive near_box = Primitive::aligned_box({3, -1, -1}, {3.5, 1, 1}, 0.2f);
  const Primitive far_box = Primitive::aligned_box({6, -2, -3}, {7, 2, 3}, 0.9f);
  const Primitive sphere = Primitive::sphere({4, 0, 0}, 0.75, 0.6f);  // behind near_box
  for (const bool reversed : {false, true}) {
    std::vector<SceneObject> objects = {object(1, {far_box}), object(2, {sphere}),
                                        object(3, {near_box})};
    if (reversed) std::reverse(objects.begin(), objects.end());
    const Scene s = make_scene(std::move(objects));
    const WorldHit h = cast_deg(s, 0, 0);
    EXPECT_EQ(h.object, 3);
    EXPECT_NEAR(h.range_m, 3.0, kTol);
    EXPECT_FLOAT_EQ(h.reflectivity, 0.2f);
    // The sphere hides behind the near box; a ray over the box passes over it to the far box.
    const double el = std::atan2(1.05, 3.0);
    const WorldHit over = s.cast(0, 0, 0.0, el);
    EXPECT_EQ(over.object, 1);
    EXPECT_NEAR(over.range_m, 6.0 / std::cos(el), kTol);
    const WorldHit mid = s.cast(0, 0, 0.0, std::atan2(0.9, 3.0));
    EXPECT_EQ(mid.object, 3);
  }
  // Many primitives in one object (hierarchy leaves): the nearest still wins.
  std::vector<Primitive> row;
  for (int k = 9; k >= 2; --k) {
    row.push_back(Primitive::aligned_box({double(k), -0.2, -0.2}, {k + 0.4, 0.2, 0.2}, 0.1f * k));
  }
  const Scene many = make_scene({object(4, row)});
  EXPECT_NEAR(cast_deg(many, 0, 0).range_m, 2.0, kTol);
  EXPECT_FLOAT_EQ(cast_deg(many, 0, 0).reflectivity, 0.2f);
}

/// A deterministic clutter of every bounded shape, turned every which way, around the origin.
std::vector<SceneObject> clutter(int count, std::uint32_t seed) {
  std::uint32_t state = seed;
  const auto uniform = [&state](double lo, double hi) {
    state = state * 1664525u + 1013904223u;  // LCG: reproducible on every platform
    return lo + (hi - lo) * (state >> 8) / double(1u << 24);
  };
  std::vector<SceneObject> objects;
  for (int k = 0; k < count; ++k) {
    const Pose pose = make_pose({uniform(-8, 8), uniform(-8, 8), uniform(-3, 3)},
                                uniform(-180, 180), uniform(-90, 90));
    const float refl = static_cast<float>(uniform(0.05, 1.0));
    Primitive p;
    switch (k % 4) {
      case 0:
        p = Primitive::box(pose, Vector3d(uniform(0.1, 1), uniform(0.1, 1), uniform(0.1, 1)), refl);
        break;
      case 1:
        p = Primitive::cylinder(pose, uniform(0.1, 0.8), uniform(0.1, 1.5), refl);
        break;
      case 2:
        p = Primitive::sphere(pose.translation(), uniform(0.1, 1), refl);
        break;
      default:
        p = Primitive::rectangle(pose, Vector2d(uniform(0.2, 2), uniform(0.2, 2)), refl);
        break;
    }
    objects.push_back(object(static_cast<std::int16_t>(k), {p}));
  }
  // Two room-sized walls, which the scene tests on every ray instead of in its hierarchy.
  objects.push_back(object(500, {Primitive::aligned_box({-10, -10, -4}, {10, 10, -3.9}, 0.3f)}));
  objects.push_back(object(501, {Primitive::plane({0, 0, 5}, {0, 0, -1}, 0.6f)}));
  return objects;
}

TEST(SceneCast, HierarchyMatchesBruteForce) {
  // Reference: every object alone in its own scene, the nearest hit taken by hand.
  const std::vector<SceneObject> objects = clutter(60, 7);
  const Scene all = make_scene(objects);
  std::vector<std::unique_ptr<Scene>> singles;
  for (const SceneObject& o : objects) {
    SceneDefinition d;
    d.objects = {o};
    d.sensor = PoseTrack::constant(Pose::Identity());
    singles.push_back(std::make_unique<Scene>(std::move(d)));
  }
  int hits = 0;
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 50; ++j) {
      const double az = deg_to_rad(-180.0 + 7.2 * j + 0.37 * i);
      const double el = deg_to_rad(-88.0 + 4.4 * i);
      WorldHit expected;
      for (const auto& single : singles) {
        const WorldHit h = single->cast(0.0, 0, az, el);
        if (h.hit && (!expected.hit || h.range_m < expected.range_m)) expected = h;
      }
      const WorldHit got = all.cast(0.0, 0, az, el);
      ASSERT_EQ(got.hit, expected.hit) << i << "," << j;
      if (!got.hit) continue;
      ++hits;
      EXPECT_EQ(got.object, expected.object) << i << "," << j;
      EXPECT_NEAR(got.range_m, expected.range_m, 1e-9);
      EXPECT_NEAR(got.cos_incidence, expected.cos_incidence, 1e-9);
      EXPECT_FLOAT_EQ(got.reflectivity, expected.reflectivity);
    }
  }
  EXPECT_GT(hits, 1000);  // the sample meets plenty of the clutter, not only the walls
}

TEST(SceneCast, TruthFlagsPerObject) {
  const Scene s = make_scene({object(1, {Primitive::aligned_box({3, -1, -1}, {4, 1, 1}, 0.5f)}),
                              object(7, {Primitive::sphere({5, 4, 0}, 1.0, 0.5f)}, true)});
  const WorldHit wall = cast_deg(s, 0, 0);
  EXPECT_TRUE(wall.has_truth);
  EXPECT_FALSE(wall.moving);
  EXPECT_EQ(wall.object, 1);
  const WorldHit ball = s.cast(0, 0, std::atan2(4.0, 5.0), 0.0);
  EXPECT_TRUE(ball.moving);
  EXPECT_EQ(ball.object, 7);
  const WorldHit none = cast_deg(s, -90, 0);
  EXPECT_FALSE(none.hit);
  EXPECT_EQ(none.object, -1);
  EXPECT_FALSE(none.moving);
  EXPECT_TRUE(s.info().has_truth);
  EXPECT_FALSE(s.info().camera_moving);
}

TEST(SceneCast, MaxRangeCutsOff) {
  SceneDefinition d;
  d.max_range_m = 10.0;
  d.objects = {object(1, {Primitive::aligned_box({12, -1, -1}, {13, 1, 1}, 0.5f)})};
  const Scene s(std::move(d));
  EXPECT_FALSE(cast_deg(s, 0, 0).hit);
}

TEST(SceneCast, SensorPoseRotatesAndMovesRays) {
  const auto walls = [] {
    return std::vector<SceneObject>{
        object(1, {Primitive::plane({0, 2, 0}, {0, -1, 0}, 0.5f)}),   // y = 2, world left
        object(2, {Primitive::plane({0, -3, 0}, {0, 1, 0}, 0.5f)}),   // y = -3, world right
        object(3, {Primitive::plane({4, 0, 0}, {-1, 0, 0}, 0.5f)})};  // x = 4, ahead
  };
  // Yawed +90 deg (to the left): azimuth 0 looks along world +y, the sensor's right (-90) along
  // world +x, its left (+90) along world -x where nothing is.
  const Scene left = make_scene(walls(), make_pose({0, 0, 0}, 90.0));
  EXPECT_EQ(cast_deg(left, 0, 0).object, 1);
  EXPECT_NEAR(cast_deg(left, 0, 0).range_m, 2.0, kTol);
  EXPECT_EQ(cast_deg(left, -90, 0).object, 3);
  EXPECT_NEAR(cast_deg(left, -90, 0).range_m, 4.0, kTol);
  EXPECT_FALSE(cast_deg(left, 90, 0).hit);
  // Yawed -90 deg (to the right): azimuth 0 sees the wall that was on its right.
  const Scene right = make_scene(walls(), make_pose({0, 0, 0}, -90.0));
  EXPECT_EQ(cast_deg(right, 0, 0).object, 2);
  EXPECT_NEAR(cast_deg(right, 0, 0).range_m, 3.0, kTol);
  // Translated and pitched 30 deg down (positive pitch about y): the level ray meets the floor.
  const Scene pitched = make_scene({object(1, {Primitive::plane({0, 0, 0}, {0, 0, 1}, 0.5f)})},
                                   make_pose({0, 0, 1}, 0.0, 30.0));
  EXPECT_NEAR(cast_deg(pitched, 0, 0).range_m, 2.0, kTol);
  EXPECT_FALSE(cast_deg(pitched, 0, 30).hit);  // horizontal in the world: never meets it
  ASSERT_TRUE(pitched.true_pose(0.0, 0).has_value());
  EXPECT_TRUE(pitched.true_pose(3.0, 0)->isApprox(make_pose({0, 0, 1}, 0.0, 30.0)));
}

TEST(SceneTracks, PoseTrackInterpolatesAndHolds) {
  const PoseTrack track({{1.0, make_pose({0, 0, 0}, 0.0)}, {3.0, make_pose({2, 4, 0}, 90.0)}});
  const Pose mid = track.at(2.0);
  EXPECT_TRUE(mid.translation().isApprox(Vector3d(1, 2, 0), 1e-12));
  EXPECT_NEAR(Eigen::AngleAxisd(mid.linear()).angle(), deg_to_rad(45.0), 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(mid.linear()).axis().z(), 1.0, 1e-12);
  const Pose quarter = track.at(1.5);
  EXPECT_TRUE(quarter.translation().isApprox(Vector3d(0.5, 1, 0), 1e-12));
  EXPECT_NEAR(Eigen::AngleAxisd(quarter.linear()).angle(), deg_to_rad(22.5), 1e-12);
  EXPECT_TRUE(track.at(-5.0).isApprox(make_pose({0, 0, 0}, 0.0)));   // held before
  EXPECT_TRUE(track.at(10.0).isApprox(make_pose({2, 4, 0}, 90.0)));  // held after
  EXPECT_FALSE(track.is_constant());
  EXPECT_TRUE(PoseTrack().at(3.0).isApprox(Pose::Identity()));
  EXPECT_TRUE(PoseTrack::constant(make_pose({1, 2, 3})).is_constant());
}

TEST(SceneTracks, ScalarTrackInterpolatesAndHolds) {
  const ScalarTrack track({{0.0, 1.0}, {2.0, 5.0}, {3.0, -1.0}});
  EXPECT_DOUBLE_EQ(track.at(1.0), 3.0);
  EXPECT_DOUBLE_EQ(track.at(2.5), 2.0);
  EXPECT_DOUBLE_EQ(track.at(-1.0), 1.0);
  EXPECT_DOUBLE_EQ(track.at(4.0), -1.0);
  EXPECT_DOUBLE_EQ(ScalarTrack().at(1.0), 0.0);
}

TEST(SceneTracks, BadKeysAreRejected) {
  try {
    PoseTrack({{1.0, Pose::Identity()}, {1.0, Pose::Identity()}}, "robot.motion");
    FAIL() << "equal key times must throw";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "robot.motion.keys[1].time_s");
  }
  Pose skewed = Pose::Identity();
  skewed.linear()(0, 1) = 0.3;
  EXPECT_THROW(PoseTrack({{0.0, skewed}}), ConfigError);
  EXPECT_THROW(ScalarTrack({{0.0, std::nan("")}}), ConfigError);
}

TEST(SceneObjects, KeyframedObjectMoves) {
  SceneObject ball = object(5, {Primitive::sphere({0, 0, 0}, 0.5, 0.5f)}, true);
  ball.motion = PoseTrack({{0.0, make_pose({4, 2, 0})}, {2.0, make_pose({4, -2, 0})}});
  const Scene s = make_scene({ball});
  EXPECT_TRUE(s.object_pose(0, 1.0).translation().isApprox(Vector3d(4, 0, 0)));
  const WorldHit at_middle = cast_deg(s, 0, 0, 1.0);
  ASSERT_TRUE(at_middle.hit);
  EXPECT_NEAR(at_middle.range_m, 3.5, kTol);
  EXPECT_TRUE(at_middle.moving);
  EXPECT_FALSE(cast_deg(s, 0, 0, 0.0).hit);  // at t = 0 it is off to the left
  EXPECT_TRUE(s.cast(0.0, 0, std::atan2(2.0, 4.0), 0.0).hit);
  EXPECT_TRUE(s.cast(5.0, 0, std::atan2(-2.0, 4.0), 0.0).hit);  // held at the last key
}

TEST(SceneObjects, ArticulatedChainComposesJoints) {
  // base at (1, 0, 0); link1 1 m above it turning about z from 0 to 90 deg over 2 s; link2 1 m
  // along link1's x, carrying a small sphere at its origin.
  SceneObject base = object(1, {Primitive::aligned_box({-0.1, -0.1, 0}, {0.1, 0.1, 0.1}, 0.5f)});
  base.motion = PoseTrack::constant(make_pose({1, 0, 0}));
  SceneObject link1 = object(2, {Primitive::sphere({0, 0, 0}, 0.05, 0.5f)}, true);
  link1.parent = 0;
  link1.motion = PoseTrack::constant(make_pose({0, 0, 1}));
  link1.joint_axis = Vector3d::UnitZ();
  link1.joint_angle_rad = ScalarTrack({{0.0, 0.0}, {2.0, deg_to_rad(90)}});
  SceneObject link2 = object(2, {Primitive::sphere({0, 0, 0}, 0.1, 0.5f)}, true);
  link2.parent = 1;
  link2.motion = PoseTrack::constant(make_pose({1, 0, 0}));
  const Scene s = make_scene({base, link1, link2});

  EXPECT_TRUE(s.object_pose(1, 2.0).translation().isApprox(Vector3d(1, 0, 1)));
  EXPECT_TRUE(s.object_pose(2, 2.0).translation().isApprox(Vector3d(1, 1, 1), 1e-12));
  const double c = std::sqrt(0.5);
  EXPECT_TRUE(s.object_pose(2, 1.0).translation().isApprox(Vector3d(1 + c, c, 1), 1e-12));
  EXPECT_TRUE(s.object_pose(2, 0.0).translation().isApprox(Vector3d(2, 0, 1), 1e-12));
  // The chain's geometry is where its pose says: cast at link2's sphere centre (1, 1, 1).
  const WorldHit h = s.cast(2.0, 0, deg_to_rad(45.0), std::atan2(1.0, std::sqrt(2.0)));
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.range_m, std::sqrt(3.0) - 0.1, 1e-9);
  EXPECT_EQ(h.object, 2);
  EXPECT_TRUE(h.moving);
  EXPECT_THROW(s.object_pose(3, 0.0), std::out_of_range);
}

TEST(SceneDefinitionValidation, NamesTheBadField) {
  const auto expect_field = [](SceneDefinition d, const std::string& field) {
    try {
      const Scene s(std::move(d));
      ADD_FAILURE() << "expected ConfigError for " << field;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field);
    }
  };
  SceneDefinition base;
  base.objects = {object(1, {Primitive::sphere({5, 0, 0}, 1.0, 0.5f)})};
  {
    SceneDefinition d = base;
    d.objects[0].primitives[0].reflectivity = 1.5f;
    expect_field(d, "scene.objects[0].primitives[0].reflectivity");
  }
  {
    SceneDefinition d = base;
    d.objects[0].primitives[0].radius_m = 0.0;
    expect_field(d, "scene.objects[0].primitives[0].radius_m");
  }
  {
    SceneDefinition d = base;
    d.objects.push_back(object(2, {}));
    expect_field(d, "scene.objects[1].primitives");
  }
  {
    SceneDefinition d = base;
    d.objects[0].parent = 0;  // itself
    expect_field(d, "scene.objects[0].parent");
  }
  {
    SceneDefinition d = base;
    d.objects[0].joint_angle_rad = ScalarTrack({{0.0, 1.0}});
    d.objects[0].joint_axis = {0, 0, 2};
    expect_field(d, "scene.objects[0].joint_axis");
  }
  {
    SceneDefinition d = base;
    d.objects[0].id = -3;
    expect_field(d, "scene.objects[0].id");
  }
  {
    SceneDefinition d = base;
    d.fov_v_deg = 180.0;
    expect_field(d, "scene.fov_v_deg");
  }
  {
    SceneDefinition d = base;
    d.frames = 0;
    expect_field(d, "scene.frames");
  }
  {
    SceneDefinition d = base;
    d.objects.clear();
    expect_field(d, "scene.objects");
  }
  EXPECT_THROW(Primitive::plane({0, 0, 0}, {0, 0, 0}, 0.5f), ConfigError);
  EXPECT_THROW(Primitive::cylinder_between({1, 1, 1}, {1, 1, 1}, 0.5, 0.5f), ConfigError);
}

TEST(SceneInfo, ReportsTheDefinition) {
  SceneDefinition d;
  d.name = "room";
  d.description = "a test room";
  d.frames = 60;
  d.max_range_m = 12.0;
  d.objects = {object(1, {Primitive::sphere({5, 0, 0}, 1.0, 0.5f)})};
  d.sensor = PoseTrack({{0.0, make_pose({0, 0, 0})}, {1.0, make_pose({1, 0, 0})}});
  const Scene s(std::move(d));
  EXPECT_EQ(s.info().name, "room");
  EXPECT_EQ(s.info().frames, 60u);
  EXPECT_DOUBLE_EQ(s.info().max_range_m, 12.0);
  EXPECT_TRUE(s.info().camera_moving);
  EXPECT_TRUE(s.info().has_truth);
  EXPECT_DOUBLE_EQ(s.duration_s(), 60 / 25.0);
  // The moving sensor: at t = 0.5 it is at x = 0.5, so the sphere's front is 3.5 m away.
  EXPECT_NEAR(cast_deg(s, 0, 0, 0.5).range_m, 3.5, kTol);
}

}  // namespace
}  // namespace fovea::sensor
