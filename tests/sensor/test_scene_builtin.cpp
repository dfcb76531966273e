// The built-in scenes: they build, follow the paper's Table 1, and show their moving object.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "fovea/core/errors.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/core/units.hpp"
#include "fovea/sensor/scanner.hpp"
#include "fovea/sensor/scene.hpp"
#include "fovea/sensor/scenes.hpp"

namespace fovea::sensor {
namespace {

const Scene& scene_of(const SceneSpec& spec) {
  const auto* scene = dynamic_cast<const Scene*>(spec.world.get());
  EXPECT_NE(scene, nullptr);
  return *scene;
}

/// Index of the first moving object of a scene (the robot, the arm's turret).
std::size_t first_moving(const Scene& s) {
  const auto& objects = s.definition().objects;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (objects[i].moving) return i;
  }
  ADD_FAILURE() << s.info().name << " has no moving object";
  return 0;
}

/// The object's origin in sensor axes at frame f.
Eigen::Vector3d in_sensor(const Scene& s, std::size_t object, std::uint32_t f) {
  const double t = f / s.info().frame_rate_hz;
  return s.true_pose(t, f)->inverse() * s.object_pose(object, t).translation();
}

TEST(BuiltinScenes, ListFollowsThePaperTable) {
  const auto list = builtin_scenes();
  ASSERT_GE(list.size(), 5u);
  const char* names[] = {"robot-crossing", "robot-approach", "robot-crossing-moving",
                         "robot-approach-moving", "manipulator"};
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(list[static_cast<std::size_t>(i)].name, names[i]);
    EXPECT_EQ(list[static_cast<std::size_t>(i)].paper_sequence, i);
    EXPECT_FALSE(list[static_cast<std::size_t>(i)].summary.empty());
  }
  for (std::size_t i = 5; i < list.size(); ++i) EXPECT_EQ(list[i].paper_sequence, -1);
}

TEST(BuiltinScenes, EveryOneBuildsWithItsSituation) {
  for (const BuiltinSceneInfo& entry : builtin_scenes()) {
    SCOPED_TRACE(entry.name);
    const SceneSpec spec = make_builtin_scene(entry.name);
    ASSERT_NE(spec.world, nullptr);
    const WorldInfo& info = spec.world->info();
    EXPECT_EQ(info.name, entry.name);
    EXPECT_FALSE(info.description.empty());
    EXPECT_GE(info.frames, 60u);
    EXPECT_LE(info.frames, 90u);
    // The scanner the situation needs, and a world made for it (the paper's TACO defaults
    // everywhere but the street's 10 Hz car lidar).
    EXPECT_NO_THROW(spec.scanner.validate());
    EXPECT_DOUBLE_EQ(info.frame_rate_hz, spec.scanner.frame_rate_hz);
    EXPECT_DOUBLE_EQ(info.fov_h_deg, spec.scanner.fov_h_deg);
    EXPECT_DOUBLE_EQ(info.fov_v_deg, spec.scanner.fov_v_deg);
    const bool street = entry.name == "street-traffic";
    EXPECT_DOUBLE_EQ(info.frame_rate_hz, street ? 10.0 : 25.0);
    if (!street) {
      EXPECT_DOUBLE_EQ(spec.scanner.fov_v_deg, 62.5);
      EXPECT_DOUBLE_EQ(spec.scanner.el_center_deg, 0.0);
    }
    EXPECT_TRUE(info.has_truth);
    const bool moving_sensor = entry.paper_sequence == 2 || entry.paper_sequence == 3 ||
                               entry.name == "shaky-moving-base" || entry.name == "fast-pan" ||
                               entry.name == "odometry-withheld" || street;
    EXPECT_EQ(info.camera_moving, moving_sensor);
    EXPECT_NO_THROW(spec.noise.validate());
    EXPECT_NO_THROW(spec.odometry.validate());
    EXPECT_TRUE(spec.noise.mixed_pixels);
    EXPECT_GT(spec.noise.range_sigma_m, 0.0);
    EXPECT_GT(spec.noise.dropout_probability, 0.0);
    EXPECT_EQ(spec.odometry.enabled, entry.name != "odometry-withheld");
    // Clutter: a furnished room, not a bare box.
    std::size_t primitives = 0;
    for (const SceneObject& o : scene_of(spec).definition().objects) {
      if (!o.moving) primitives += o.primitives.size();
    }
    EXPECT_GE(primitives, 6u + 15u);
  }
}

TEST(BuiltinScenes, ManipulatorMountVibrates) {
  const SceneSpec spec = make_builtin_scene("manipulator");
  EXPECT_GE(spec.noise.vibration_sigma_deg, 0.05);
  EXPECT_LE(spec.noise.vibration_sigma_deg, 0.1);
  EXPECT_GE(spec.noise.vibration_hz, 10.0);
  EXPECT_LE(spec.noise.vibration_hz, 20.0);
  EXPECT_DOUBLE_EQ(make_builtin_scene("robot-crossing").noise.vibration_sigma_deg, 0.0);
}

TEST(BuiltinScenes, MovingObjectIsVisibleInMostFrames) {
  for (const BuiltinSceneInfo& entry : builtin_scenes()) {
    SCOPED_TRACE(entry.name);
    const SceneSpec spec = make_builtin_scene(entry.name);
    const WorldInfo& info = spec.world->info();
    int checked = 0, visible = 0;
    for (std::uint32_t f = 0; f < info.frames; f += 4) {
      const auto e =
          spec.world->moving_extent(f / info.frame_rate_hz, f, ScanGeometry(spec.scanner).field());
      ASSERT_TRUE(e.has_value());
      ++checked;
      if (!e->empty()) ++visible;
    }
    EXPECT_GE(visible, 0.8 * checked);
  }
}

TEST(BuiltinScenes, RobotIsSizedLikeTheRealOne) {
  // Frame 0 of robot-crossing: a 0.69 m robot about 5 m away, the sensor at 0.6 m. Its near
  // face (4.75 m) spans atan(-0.6 / 4.75) = -7.2 deg (wheels on the floor) to about
  // atan(0.09 / 5) = 1.0 deg (the head): about 8 deg.
  const SceneSpec spec = make_builtin_scene("robot-crossing");
  const auto e = spec.world->moving_extent(0.0, 0, Field{deg_to_rad(90.0), deg_to_rad(62.5)});
  ASSERT_TRUE(e.has_value());
  const double extent_deg = rad_to_deg(total_extent_rad(*e));
  EXPECT_GT(extent_deg, 7.0);
  EXPECT_LT(extent_deg, 9.0);
}

TEST(BuiltinScenes, CrossingGoesLeftToRight) {
  for (const char* name : {"robot-crossing", "robot-crossing-moving"}) {
    SCOPED_TRACE(name);
    const SceneSpec spec = make_builtin_scene(name);
    const Scene& s = scene_of(spec);
    const std::size_t robot = first_moving(s);
    const Eigen::Vector3d first = in_sensor(s, robot, 0);
    const Eigen::Vector3d last = in_sensor(s, robot, s.info().frames - 1);
    EXPECT_GT(first.y(), 0.5);  // starts on the sensor's left
    EXPECT_LT(last.y(), first.y() - 1.5);
    EXPECT_GT(first.x(), 4.0);
    EXPECT_LT(first.x(), 6.0);
  }
}

TEST(BuiltinScenes, ApproachComesFromFarToNear) {
  for (const char* name : {"robot-approach", "robot-approach-moving"}) {
    SCOPED_TRACE(name);
    const SceneSpec spec = make_builtin_scene(name);
    const Scene& s = scene_of(spec);
    const std::size_t robot = first_moving(s);
    double nearest = 1e9;
    for (std::uint32_t f = 0; f < s.info().frames; ++f) {
      nearest = std::min(nearest, in_sensor(s, robot, f).head<2>().norm());
    }
    EXPECT_GT(in_sensor(s, robot, 0).head<2>().norm(), 6.5);
    EXPECT_LT(nearest, 2.8);
    EXPECT_GT(nearest, 1.5);
    // It leaves: in the last frame it is out of the field or nearly so.
    const Eigen::Vector3d last = in_sensor(s, robot, s.info().frames - 1);
    EXPECT_GT(std::abs(std::atan2(last.y(), last.x())), deg_to_rad(35.0));
  }
}

TEST(BuiltinScenes, MovingSensorsChangeTheirViewpoint) {
  for (const char* name : {"robot-crossing-moving", "robot-approach-moving"}) {
    SCOPED_TRACE(name);
    const SceneSpec spec = make_builtin_scene(name);
    const WorldInfo& info = spec.world->info();
    const Pose a = *spec.world->true_pose(0.0, 0);
    const Pose b = *spec.world->true_pose((info.frames - 1) / info.frame_rate_hz, info.frames - 1);
    const double moved_m = (b.translation() - a.translation()).norm();
    EXPECT_GT(moved_m, 0.6);  // about 0.3 m/s over 3 s
    EXPECT_LT(moved_m, 1.5);
    const double turned_deg =
        rad_to_deg(Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle());
    EXPECT_GT(turned_deg, 5.0);
    EXPECT_LT(turned_deg, 20.0);
  }
  const SceneSpec fixed = make_builtin_scene("robot-crossing");
  EXPECT_TRUE(fixed.world->true_pose(0.0, 0)->isApprox(*fixed.world->true_pose(2.0, 50)));
}

TEST(BuiltinScenes, ByPaperSequenceNumber) {
  EXPECT_EQ(make_builtin_scene("0").world->info().name, "robot-crossing");
  EXPECT_EQ(make_builtin_scene("3").world->info().name, "robot-approach-moving");
  EXPECT_EQ(make_builtin_scene("4").world->info().name, "manipulator");
}

TEST(BuiltinScenes, UnknownNameListsTheValidOnes) {
  for (const char* bad : {"robot", "5", "", "Robot-Crossing"}) {
    try {
      make_builtin_scene(bad);
      ADD_FAILURE() << "'" << bad << "' should be unknown";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), "scene");
      const std::string what = e.what();
      EXPECT_NE(what.find("robot-crossing"), std::string::npos);
      EXPECT_NE(what.find("manipulator"), std::string::npos);
    }
  }
}

// Root mean square over the scene of the true pose against the reported one: per rotation
// axis (deg, yaw pitch roll of the difference) and per translation axis (mm).
struct ShakeRms {
  Eigen::Vector3d angle_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d offset_mm = Eigen::Vector3d::Zero();
};
ShakeRms shake_rms(const World& world) {
  const WorldInfo& info = world.info();
  ShakeRms rms;
  int n = 0;
  for (double t = 0.0; t < info.frames / info.frame_rate_hz; t += 0.0013, ++n) {
    const Pose d = world.reported_pose(t, 0)->inverse() * *world.true_pose(t, 0);
    const Eigen::Vector3d ypr = d.linear().eulerAngles(2, 1, 0);  // small: near 0 or pi
    for (int k = 0; k < 3; ++k) {
      const double a = std::remainder(ypr[k], kPi);  // eulerAngles may flip by pi
      rms.angle_deg[k] += rad_to_deg(a) * rad_to_deg(a);
      rms.offset_mm[k] += 1e6 * d.translation()[k] * d.translation()[k];
    }
  }
  rms.angle_deg = (rms.angle_deg / n).cwiseSqrt();
  rms.offset_mm = (rms.offset_mm / n).cwiseSqrt();
  return rms;
}

TEST(BuiltinScenes, ShakyMountsShakeUnreported) {
  for (const char* name : {"shaky-mount", "shaky-moving-base"}) {
    SCOPED_TRACE(name);
    const SceneSpec spec = make_builtin_scene(name);
    const ShakeRms rms = shake_rms(*spec.world);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GT(rms.angle_deg[k], 0.14) << "axis " << k;  // 0.2 deg, a 3.2 s sample of it
      EXPECT_LT(rms.angle_deg[k], 0.26) << "axis " << k;
      EXPECT_GT(rms.offset_mm[k], 1.0) << "axis " << k;
      EXPECT_LT(rms.offset_mm[k], 2.0) << "axis " << k;
    }
    EXPECT_DOUBLE_EQ(spec.noise.vibration_sigma_deg, 0.0);  // the scene's, not the scanner's
  }
  // The static mount reports its pose exactly: odometry sees no motion at all.
  const SceneSpec fixed = make_builtin_scene("shaky-mount");
  EXPECT_FALSE(fixed.world->info().camera_moving);
  EXPECT_TRUE(fixed.world->reported_pose(0.0, 0)->isApprox(*fixed.world->reported_pose(3.0, 75)));
  EXPECT_FALSE(fixed.world->true_pose(0.0, 0)->isApprox(*fixed.world->true_pose(3.0, 75)));
  // The paper's scenes have no unreported motion.
  const SceneSpec moving = make_builtin_scene("robot-crossing-moving");
  EXPECT_TRUE(moving.world->reported_pose(1.3, 0)->isApprox(*moving.world->true_pose(1.3, 0)));
}

TEST(BuiltinScenes, FastPanTurnsAt15DegPerSecondWithObjectsAt7To13m) {
  const SceneSpec spec = make_builtin_scene("fast-pan");
  const auto& scene = scene_of(spec);
  const WorldInfo& info = scene.info();
  const Pose a = *scene.true_pose(1.0, 25), b = *scene.true_pose(2.0, 50);
  EXPECT_NEAR(rad_to_deg(Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle()), 15.0,
              1e-6);
  EXPECT_NEAR((b.translation() - a.translation()).norm(), 0.0, 1e-9);
  EXPECT_DOUBLE_EQ(spec.odometry.translation_sigma_m, 0.0);
  EXPECT_DOUBLE_EQ(spec.odometry.rotation_sigma_deg, 0.0);
  for (std::size_t i = 0; i < scene.definition().objects.size(); ++i) {
    if (!scene.definition().objects[i].moving) continue;
    for (std::uint32_t f = 0; f < info.frames; f += 8) {
      const double range = in_sensor(scene, i, f).norm();
      EXPECT_GT(range, 7.0) << scene.definition().objects[i].name << " frame " << f;
      EXPECT_LT(range, 13.0) << scene.definition().objects[i].name << " frame " << f;
    }
  }
}

TEST(BuiltinScenes, StreetTrafficRecedesAndApproaches) {
  const SceneSpec spec = make_builtin_scene("street-traffic");
  const auto& scene = scene_of(spec);
  const WorldInfo& info = scene.info();
  const Pose a = *scene.true_pose(0.0, 0), b = *scene.true_pose(5.0, 50);
  EXPECT_NEAR((b.translation() - a.translation()).x() / 5.0, 8.0, 1e-6);  // 8 m/s
  EXPECT_GE(spec.noise.max_range_m, 50.0);
  const auto& objects = scene.definition().objects;
  int receding = 0, approaching = 0, pedestrians = 0, parked = 0;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (!objects[i].moving) {
      parked += objects[i].name == "parked car";
      continue;
    }
    const double r0 = in_sensor(scene, i, 0).norm();
    const double r1 = in_sensor(scene, i, 20).norm();
    const double closing_mps = (r0 - r1) / (20 / info.frame_rate_hz);
    if (objects[i].name.rfind("pedestrian", 0) == 0) ++pedestrians;
    else if (closing_mps < -1.0) ++receding;
    else if (closing_mps > 1.0) ++approaching;
  }
  EXPECT_EQ(receding, 1);      // the car ahead pulls away along the line of sight
  EXPECT_EQ(approaching, 3);   // the cyclist overtaken, two oncoming vehicles
  EXPECT_EQ(pedestrians, 3);
  EXPECT_GE(parked, 30);
}

TEST(BuiltinScenes, WithheldOdometryIsNotInTheFrames) {
  const SceneSpec withheld = make_builtin_scene("odometry-withheld");
  SimulatedScanner scanner(withheld.world, withheld.scanner, withheld.noise, withheld.odometry);
  EXPECT_FALSE(scanner.scan(0, nullptr).info.odometry.has_value());
  EXPECT_FALSE(scanner.scan(1, nullptr).info.odometry.has_value());
  // The shaking static mount reports its mount's pose exactly, never the shake.
  const SceneSpec shaky = make_builtin_scene("shaky-mount");
  SimulatedScanner reported(shaky.world, shaky.scanner, shaky.noise, shaky.odometry);
  const auto odometry = reported.scan(10, nullptr).info.odometry;
  ASSERT_TRUE(odometry.has_value());
  EXPECT_TRUE(odometry->world_from_sensor.isApprox(*shaky.world->reported_pose(0.0, 0)));
}

}  // namespace
}  // namespace fovea::sensor
