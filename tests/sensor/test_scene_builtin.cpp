// The built-in scenes: they build, follow the paper's Table 1, and show their moving object.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"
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
    EXPECT_DOUBLE_EQ(info.frame_rate_hz, 25.0);
    EXPECT_DOUBLE_EQ(info.fov_h_deg, 90.0);
    EXPECT_DOUBLE_EQ(info.fov_v_deg, 62.5);
    EXPECT_TRUE(info.has_truth);
    const bool moving_sensor = entry.paper_sequence == 2 || entry.paper_sequence == 3;
    EXPECT_EQ(info.camera_moving, moving_sensor);
    EXPECT_NO_THROW(spec.noise.validate());
    EXPECT_NO_THROW(spec.odometry.validate());
    EXPECT_TRUE(spec.noise.mixed_pixels);
    EXPECT_GT(spec.noise.range_sigma_m, 0.0);
    EXPECT_GT(spec.noise.dropout_probability, 0.0);
    EXPECT_TRUE(spec.odometry.enabled);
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
          spec.world->moving_extent(f / info.frame_rate_hz, f, deg_to_rad(90.0), deg_to_rad(62.5));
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
  const auto e = spec.world->moving_extent(0.0, 0, deg_to_rad(90.0), deg_to_rad(62.5));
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

}  // namespace
}  // namespace fovea::sensor
