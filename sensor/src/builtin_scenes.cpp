// The built-in scenes after the paper's Table 1: one furnished room (9 m deep, 7 m wide,
// 2.8 m high; the sensor 0.5 m in front of the near wall, looking down its length), a moving
// object sized like the real one, and the sensor either fixed or on a robot base.
//
// World frame: z up, floor at z = 0, the sensor's start position above the origin looking along
// +x; +y is to the sensor's left. The room spans x in [-0.5, 8.5], y in [-3.5, 3.5].

#include <array>
#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"
#include "fovea/sensor/scene.hpp"
#include "fovea/sensor/scenes.hpp"
#include "scanner_random.hpp"

namespace fovea::sensor {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kFrameRateHz = 25.0;

/// world_from_object: translation, then yaw about z, pitch about y, roll about x (degrees).
Pose pose_at(const Vector3d& position_m, double yaw_deg = 0.0, double pitch_deg = 0.0,
             double roll_deg = 0.0) {
  Pose p = Pose::Identity();
  p.linear() = (Eigen::AngleAxisd(deg_to_rad(yaw_deg), Vector3d::UnitZ()) *
                Eigen::AngleAxisd(deg_to_rad(pitch_deg), Vector3d::UnitY()) *
                Eigen::AngleAxisd(deg_to_rad(roll_deg), Vector3d::UnitX()))
                   .toRotationMatrix();
  p.translation() = position_m;
  return p;
}

/// A wall-like rectangle centred at `centre`, facing `normal`, spanning +-half_u along `u`
/// and +-half_v along normal x u.
Primitive wall(const Vector3d& centre, const Vector3d& normal, const Vector3d& u, double half_u,
               double half_v, float reflectivity) {
  Pose p = Pose::Identity();
  p.linear().col(0) = u;
  p.linear().col(1) = normal.cross(u);
  p.linear().col(2) = normal;
  p.translation() = centre;
  return Primitive::rectangle(p, Vector2d(half_u, half_v), reflectivity);
}

Primitive box(const Vector3d& min_m, const Vector3d& max_m, float reflectivity) {
  return Primitive::aligned_box(min_m, max_m, reflectivity);
}

/// A floor box of half size `half` standing at (x, y), turned by yaw_deg.
Primitive floor_box(double x, double y, double z_bottom, const Vector3d& half, double yaw_deg,
                    float reflectivity) {
  return Primitive::box(pose_at({x, y, z_bottom + half.z()}, yaw_deg), half, reflectivity);
}

Primitive vertical_cylinder(double x, double y, double z_bottom, double z_top, double radius,
                            float reflectivity) {
  return Primitive::cylinder_between({x, y, z_bottom}, {x, y, z_top}, radius, reflectivity);
}

SceneObject fixed(std::string name, std::int16_t id, std::vector<Primitive> primitives) {
  SceneObject o;
  o.name = std::move(name);
  o.id = id;
  o.moving = false;
  o.primitives = std::move(primitives);
  return o;
}

/// Legs at the four corners of a rectangle [x0, x1] x [y0, y1], inset by `inset`.
void add_legs(std::vector<Primitive>& out, double x0, double x1, double y0, double y1, double inset,
              double height, double radius, float reflectivity) {
  for (const double x : {x0 + inset, x1 - inset}) {
    for (const double y : {y0 + inset, y1 - inset}) {
      out.push_back(vertical_cylinder(x, y, 0.0, height, radius, reflectivity));
    }
  }
}

/// Room shell and furniture (ids 1-6 the shell, 10-29 furniture). The robot paths of the
/// scenes below keep clear of every piece.
void add_room(std::vector<SceneObject>& objects, bool workbench) {
  const Vector3d ux = Vector3d::UnitX(), uy = Vector3d::UnitY(), uz = Vector3d::UnitZ();
  objects.push_back(fixed("floor", 1, {wall({4.0, 0.0, 0.0}, uz, ux, 4.5, 3.5, 0.30f)}));
  objects.push_back(fixed("ceiling", 2, {wall({4.0, 0.0, 2.8}, -uz, ux, 4.5, 3.5, 0.75f)}));
  objects.push_back(fixed("back wall", 3, {wall({8.5, 0.0, 1.4}, -ux, uy, 3.5, 1.4, 0.55f)}));
  objects.push_back(fixed("near wall", 4, {wall({-0.5, 0.0, 1.4}, ux, uy, 3.5, 1.4, 0.55f)}));
  objects.push_back(fixed("left wall", 5, {wall({4.0, 3.5, 1.4}, -uy, ux, 4.5, 1.4, 0.60f)}));
  objects.push_back(fixed("right wall", 6, {wall({4.0, -3.5, 1.4}, uy, ux, 4.5, 1.4, 0.60f)}));

  // A door in the left wall: leaf, two posts, lintel.
  objects.push_back(fixed("door", 10,
                          {box({6.65, 3.44, 0.0}, {7.45, 3.5, 2.02}, 0.35f),
                           box({6.57, 3.42, 0.0}, {6.65, 3.5, 2.1}, 0.50f),
                           box({7.45, 3.42, 0.0}, {7.53, 3.5, 2.1}, 0.50f),
                           box({6.57, 3.42, 2.02}, {7.53, 3.5, 2.1}, 0.50f)}));

  // Table on the right with four round legs, and a chair facing it.
  std::vector<Primitive> table = {box({2.9, -2.9, 0.72}, {3.7, -1.5, 0.76}, 0.45f)};
  add_legs(table, 2.9, 3.7, -2.9, -1.5, 0.06, 0.72, 0.025, 0.25f);
  objects.push_back(fixed("table", 11, std::move(table)));
  std::vector<Primitive> chair = {box({3.08, -1.47, 0.43}, {3.52, -1.03, 0.47}, 0.35f),
                                  box({3.08, -1.05, 0.47}, {3.52, -1.01, 0.90}, 0.35f)};
  add_legs(chair, 3.08, 3.52, -1.47, -1.03, 0.03, 0.43, 0.015, 0.20f);
  objects.push_back(fixed("chair", 12, std::move(chair)));

  // Sofa along the left wall: seat block, backrest, two armrests (dark fabric).
  objects.push_back(fixed("sofa", 13,
                          {box({4.0, 2.55, 0.0}, {6.1, 3.45, 0.42}, 0.22f),
                           box({4.0, 3.2, 0.42}, {6.1, 3.45, 0.85}, 0.22f),
                           box({4.0, 2.55, 0.42}, {4.2, 3.2, 0.62}, 0.22f),
                           box({5.9, 2.55, 0.42}, {6.1, 3.2, 0.62}, 0.22f)}));

  // Bookshelf against the back wall: sides, three boards, a row of books.
  objects.push_back(fixed("bookshelf", 14,
                          {box({8.15, -2.7, 0.0}, {8.5, -2.66, 2.0}, 0.50f),
                           box({8.15, -1.34, 0.0}, {8.5, -1.3, 2.0}, 0.50f),
                           box({8.15, -2.66, 0.6}, {8.5, -1.34, 0.625}, 0.50f),
                           box({8.15, -2.66, 1.3}, {8.5, -1.34, 1.325}, 0.50f),
                           box({8.15, -2.66, 1.975}, {8.5, -1.34, 2.0}, 0.50f),
                           box({8.22, -2.6, 0.625}, {8.48, -1.7, 0.92}, 0.65f)}));
  objects.push_back(fixed("cabinet", 15, {box({7.95, 1.9, 0.0}, {8.5, 2.9, 1.9}, 0.50f)}));

  // Desk against the right wall with a monitor.
  objects.push_back(fixed("desk", 16,
                          {box({5.6, -3.5, 0.72}, {7.0, -2.8, 0.75}, 0.45f),
                           box({5.6, -3.5, 0.0}, {5.64, -2.8, 0.72}, 0.45f),
                           box({6.96, -3.5, 0.0}, {7.0, -2.8, 0.72}, 0.45f),
                           box({6.0, -3.3, 0.82}, {6.6, -3.26, 1.2}, 0.10f)}));

  // Floor lamp by the sofa: base disc, pole, shade.
  objects.push_back(fixed("lamp", 17,
                          {vertical_cylinder(3.6, 3.0, 0.0, 0.03, 0.16, 0.30f),
                           vertical_cylinder(3.6, 3.0, 0.03, 1.52, 0.015, 0.40f),
                           vertical_cylinder(3.6, 3.0, 1.52, 1.80, 0.20, 0.85f)}));

  // Cardboard boxes on the floor, one stacked on another, turned.
  objects.push_back(fixed("box a", 18, {floor_box(2.6, -0.5, 0.0, {0.2, 0.2, 0.15}, 20.0, 0.55f)}));
  objects.push_back(fixed("box b", 19,
                          {floor_box(6.3, -1.2, 0.0, {0.25, 0.2, 0.22}, -10.0, 0.55f),
                           floor_box(6.3, -1.2, 0.44, {0.17, 0.17, 0.15}, 15.0, 0.60f)}));
  objects.push_back(
      fixed("box d", 20, {floor_box(1.9, -1.3, 0.0, {0.15, 0.15, 0.12}, 0.0, 0.50f)}));

  if (workbench) {
    std::vector<Primitive> bench = {box({3.05, -0.6, 0.72}, {3.75, 0.6, 0.77}, 0.45f),
                                    box({3.15, 0.25, 0.77}, {3.27, 0.4, 0.85}, 0.60f)};
    for (const double x : {3.08, 3.72}) {
      for (const double y : {-0.57, 0.57}) {
        bench.push_back(box({x - 0.025, y - 0.025, 0.0}, {x + 0.025, y + 0.025, 0.72}, 0.30f));
      }
    }
    objects.push_back(fixed("workbench", 21, std::move(bench)));
  }
}

/// A small mobile robot, 0.5 m deep, 0.49 m wide, 0.69 m tall, in its own frame (x forward,
/// origin on the floor at its centre): base box, two wheels, body cylinder, top plate, mast,
/// sensor head.
SceneObject robot(std::string name, std::int16_t id, PoseTrack motion) {
  SceneObject o;
  o.name = std::move(name);
  o.id = id;
  o.moving = true;
  o.motion = std::move(motion);
  o.primitives = {
      box({-0.25, -0.2, 0.05}, {0.25, 0.2, 0.21}, 0.30f),
      Primitive::cylinder_between({0.0, 0.203, 0.07}, {0.0, 0.247, 0.07}, 0.07, 0.08f),
      Primitive::cylinder_between({0.0, -0.203, 0.07}, {0.0, -0.247, 0.07}, 0.07, 0.08f),
      vertical_cylinder(-0.02, 0.0, 0.21, 0.53, 0.19, 0.65f),
      vertical_cylinder(-0.02, 0.0, 0.53, 0.55, 0.21, 0.40f),
      box({0.04, -0.02, 0.55}, {0.08, 0.02, 0.64}, 0.50f),
      vertical_cylinder(0.06, 0.0, 0.64, 0.69, 0.035, 0.20f),
  };
  return o;
}

/// A small quadcopter (0.54 m across with rotors), in its own frame.
SceneObject drone(std::string name, std::int16_t id, PoseTrack motion) {
  SceneObject o;
  o.name = std::move(name);
  o.id = id;
  o.moving = true;
  o.motion = std::move(motion);
  o.primitives = {box({-0.17, -0.17, -0.04}, {0.17, 0.17, 0.04}, 0.35f),
                  Primitive::sphere({0.08, 0.0, -0.07}, 0.04, 0.15f)};
  for (const double x : {-0.17, 0.17}) {
    for (const double y : {-0.17, 0.17}) {
      o.primitives.push_back(Primitive::cylinder(pose_at({x, y, 0.055}), 0.1, 0.008, 0.50f));
    }
  }
  return o;
}

/// Robot keyframes from (time, x, y, heading) tuples.
struct PathPoint {
  double time_s, x_m, y_m, heading_deg;
};
PoseTrack path(const std::vector<PathPoint>& points, double z_m = 0.0) {
  std::vector<PoseKey> keys;
  for (const PathPoint& p : points)
    keys.push_back({p.time_s, pose_at({p.x_m, p.y_m, z_m}, p.heading_deg)});
  return PoseTrack(std::move(keys), "scene.path");
}

PoseTrack static_sensor(double height_m) {
  return PoseTrack::constant(pose_at({0.0, 0.0, height_m}));
}

/// A sensor on a robot base driving forward at about speed_mps while turning at
/// yaw_rate_deg_s (positive: to the left), with the pitch/roll bumps (about 0.3 deg) and
/// height bob (2 mm) of wheels on a real floor. Keys every 20 ms.
PoseTrack platform_sensor(double duration_s, double height_m, double speed_mps,
                          double yaw_rate_deg_s) {
  constexpr double kStep = 0.02;
  constexpr double kTwoPi = 2.0 * kPi;
  std::vector<PoseKey> keys;
  Vector3d position(0.0, 0.0, height_m);
  for (int k = 0; k * kStep <= duration_s + kStep; ++k) {
    const double t = k * kStep;
    const double yaw_deg = yaw_rate_deg_s * t;
    const double pitch_deg =
        0.3 * (0.6 * std::sin(kTwoPi * 1.7 * t + 0.3) + 0.4 * std::sin(kTwoPi * 3.3 * t + 1.1));
    const double roll_deg =
        0.3 * (0.55 * std::sin(kTwoPi * 2.3 * t + 2.0) + 0.45 * std::sin(kTwoPi * 4.1 * t + 0.7));
    position.z() = height_m + 0.002 * std::sin(kTwoPi * 2.9 * t);
    keys.push_back({t, pose_at(position, yaw_deg, pitch_deg, roll_deg)});
    const double speed = speed_mps * (1.0 + 0.1 * std::sin(kTwoPi * 0.7 * t));
    position.x() += speed * kStep * std::cos(deg_to_rad(yaw_deg));
    position.y() += speed * kStep * std::sin(deg_to_rad(yaw_deg));
  }
  return PoseTrack(std::move(keys), "scene.sensor");
}

SceneDefinition room_scene(std::string name, std::string description, std::uint32_t frames,
                           bool workbench) {
  SceneDefinition d;
  d.name = std::move(name);
  d.description = std::move(description);
  d.frames = frames;
  d.frame_rate_hz = kFrameRateHz;
  d.fov_h_deg = 90.0;
  d.fov_v_deg = 62.5;
  d.max_range_m = 20.0;
  add_room(d.objects, workbench);
  return d;
}

// Robot paths. Crossing: about 5 m in front, from the sensor's left (+y) to its right at
// 0.75 m/s. Approach: from 7.8 m towards the sensor at 2 m/s (a fast base such as a Jackal:
// the paper's 60-90-frame sequences leave no time for walking pace over 6 m), then curving
// out of view to the left at the same speed.
const std::vector<PathPoint> kCrossing = {
    {0.0, 5.0, 1.7, -90.0}, {1.6, 5.05, 0.5, -92.0}, {3.2, 5.12, -0.7, -93.0}};
const std::vector<PathPoint> kApproach = {{0.0, 7.8, -0.55, 165.0},
                                          {2.8, 2.4, 0.9, 165.0},
                                          {3.1, 2.0, 1.35, 135.0},
                                          {3.6, 1.9, 2.35, 95.0}};
// The same approach seen from a sensor that drives 1 m forward meanwhile.
const std::vector<PathPoint> kApproachMoving = {{0.0, 7.8, -0.55, 163.0},
                                                {2.8, 3.3, 0.8, 163.0},
                                                {3.1, 2.9, 1.25, 135.0},
                                                {3.6, 2.8, 2.25, 95.0}};

SceneSpec finish(SceneDefinition d, int index, double vibration_sigma_deg = 0.0) {
  SceneSpec spec;
  spec.world = std::make_shared<const Scene>(std::move(d));
  spec.noise.mixed_pixels = true;  // real scanners show them at every depth edge
  spec.noise.vibration_sigma_deg = vibration_sigma_deg;
  spec.noise.seed = 101 + static_cast<std::uint64_t>(index);
  spec.odometry.seed = 201 + static_cast<std::uint64_t>(index);
  return spec;
}

SceneSpec robot_crossing() {
  SceneDefinition d = room_scene("robot-crossing",
                                 "A 0.7 m mobile robot crosses the furnished room from left to "
                                 "right 5 m in front of a static sensor (paper sequence 0).",
                                 80, false);
  d.objects.push_back(robot("robot", 100, path(kCrossing)));
  d.sensor = static_sensor(0.6);
  return finish(std::move(d), 0);
}

SceneSpec robot_approach() {
  SceneDefinition d = room_scene("robot-approach",
                                 "A 0.7 m mobile robot drives from 7.8 m towards a static sensor "
                                 "to 2 m, then curves out of view to the left (paper sequence 1).",
                                 90, false);
  d.objects.push_back(robot("robot", 100, path(kApproach)));
  d.sensor = static_sensor(0.6);
  return finish(std::move(d), 1);
}

SceneSpec robot_crossing_moving() {
  SceneDefinition d = room_scene("robot-crossing-moving",
                                 "As robot-crossing, seen from a robot base driving forward at "
                                 "0.3 m/s while turning left at 3.5 deg/s over a bumpy floor "
                                 "(paper sequence 2).",
                                 80, false);
  d.objects.push_back(robot("robot", 100, path(kCrossing)));
  d.sensor = platform_sensor(80 / kFrameRateHz, 0.6, 0.3, 3.5);
  return finish(std::move(d), 2);
}

SceneSpec robot_approach_moving() {
  SceneDefinition d = room_scene("robot-approach-moving",
                                 "As robot-approach, seen from a robot base driving forward at "
                                 "0.3 m/s while turning right at 3 deg/s over a bumpy floor "
                                 "(paper sequence 3).",
                                 90, false);
  d.objects.push_back(robot("robot", 100, path(kApproachMoving)));
  d.sensor = platform_sensor(90 / kFrameRateHz, 0.6, 0.3, -3.0);
  return finish(std::move(d), 3);
}

SceneSpec manipulator() {
  SceneDefinition d = room_scene("manipulator",
                                 "A robot arm on a workbench 3.4 m in front of a static sensor "
                                 "sweeps from left to right while lifting and lowering its links; "
                                 "the sensor mount vibrates (paper sequence 4).",
                                 75, true);
  const auto joint = [](std::vector<ScalarKey> keys_deg) {
    for (ScalarKey& k : keys_deg) k.value = deg_to_rad(k.value);
    return ScalarTrack(std::move(keys_deg), "scene.arm.joint");
  };
  const int base = static_cast<int>(d.objects.size());
  d.objects.push_back(fixed("arm base", 40,
                            {vertical_cylinder(0.0, 0.0, 0.0, 0.04, 0.11, 0.25f),
                             vertical_cylinder(0.0, 0.0, 0.04, 0.06, 0.08, 0.40f)}));
  d.objects.back().motion = PoseTrack::constant(pose_at({3.45, 0.0, 0.77}));

  SceneObject turret;
  turret.name = "arm turret";
  turret.id = 41;
  turret.moving = true;
  turret.parent = base;
  turret.motion = PoseTrack::constant(pose_at({0.0, 0.0, 0.06}));
  turret.joint_axis = Vector3d::UnitZ();
  turret.joint_angle_rad = joint({{0.0, 70.0}, {1.0, 35.0}, {2.0, -20.0}, {3.0, -60.0}});
  turret.primitives = {vertical_cylinder(0.0, 0.0, 0.0, 0.2, 0.07, 0.60f)};
  d.objects.push_back(turret);

  // Links along their local +x; a positive pitch about y lowers them.
  SceneObject upper;
  upper.name = "arm upper link";
  upper.id = 41;
  upper.moving = true;
  upper.parent = base + 1;
  upper.motion = PoseTrack::constant(pose_at({0.0, 0.0, 0.24}));
  upper.joint_axis = Vector3d::UnitY();
  upper.joint_angle_rad =
      joint({{0.0, -20.0}, {0.8, -45.0}, {1.6, -60.0}, {2.4, -40.0}, {3.0, -15.0}});
  upper.primitives = {
      Primitive::cylinder_between({0.0, -0.07, 0.0}, {0.0, 0.07, 0.0}, 0.065, 0.55f),
      box({0.0, -0.045, -0.045}, {0.35, 0.045, 0.045}, 0.70f)};
  d.objects.push_back(upper);

  SceneObject fore;
  fore.name = "arm forearm";
  fore.id = 41;
  fore.moving = true;
  fore.parent = base + 2;
  fore.motion = PoseTrack::constant(pose_at({0.35, 0.0, 0.0}));
  fore.joint_axis = Vector3d::UnitY();
  fore.joint_angle_rad = joint({{0.0, 65.0}, {1.0, 40.0}, {2.0, 20.0}, {3.0, 60.0}});
  fore.primitives = {Primitive::cylinder_between({0.0, -0.06, 0.0}, {0.0, 0.06, 0.0}, 0.055, 0.55f),
                     box({0.0, -0.035, -0.035}, {0.30, 0.035, 0.035}, 0.70f)};
  d.objects.push_back(fore);

  SceneObject gripper;
  gripper.name = "arm gripper";
  gripper.id = 41;
  gripper.moving = true;
  gripper.parent = base + 3;
  gripper.motion = PoseTrack::constant(pose_at({0.30, 0.0, 0.0}));
  gripper.joint_axis = Vector3d::UnitY();
  gripper.joint_angle_rad = joint({{0.0, 40.0}, {1.5, 10.0}, {3.0, 50.0}});
  gripper.primitives = {Primitive::cylinder_between({0.0, 0.0, 0.0}, {0.06, 0.0, 0.0}, 0.04, 0.30f),
                        box({0.06, -0.06, -0.025}, {0.10, 0.06, 0.025}, 0.40f),
                        box({0.10, 0.03, -0.015}, {0.18, 0.05, 0.015}, 0.40f),
                        box({0.10, -0.05, -0.015}, {0.18, -0.03, 0.015}, 0.40f)};
  d.objects.push_back(gripper);

  d.sensor = static_sensor(1.1);
  SceneSpec spec = finish(std::move(d), 4, 0.08);
  spec.noise.vibration_hz = 15.0;
  return spec;
}

SceneSpec two_robots() {
  SceneDefinition d = room_scene("two-robots",
                                 "A mobile robot crosses 4 m in front from right to left while a "
                                 "small drone flies from left to right 6.5 m away at 1.7 m height; "
                                 "static sensor.",
                                 80, false);
  d.objects.push_back(
      robot("robot", 100,
            path({{0.0, 4.0, -1.4, 90.0}, {1.6, 4.05, -0.2, 88.0}, {3.2, 4.0, 1.0, 90.0}})));
  d.objects.push_back(drone("drone", 101,
                            PoseTrack({{0.0, pose_at({6.5, 1.5, 1.70}, -90.0, 0.0, 4.0)},
                                       {1.0, pose_at({6.45, 0.6, 1.78}, -90.0, 0.0, 3.0)},
                                       {2.2, pose_at({6.5, -0.5, 1.66}, -90.0, 0.0, 5.0)},
                                       {3.2, pose_at({6.55, -1.4, 1.72}, -90.0, 0.0, 4.0)}},
                                      "scene.drone")));
  d.sensor = static_sensor(0.6);
  return finish(std::move(d), 5);
}

// ---------------------------------------------------------------------------------------------
// Scenes for real mounts and real streets: unreported vibration, a fast pan, withheld
// odometry, street traffic at 10 Hz. Their objects and paths are placed for the situation
// alone (distances and speeds of the real thing), not for any method's benefit.

/// Unreported mount vibration (SceneDefinition::mount_vibration): keys every 5 ms over
/// duration_s; yaw, pitch and roll each an AR(1) process with standard deviation sigma_deg and
/// correlation time tau_s, each translation axis one with sigma_mm; started from the
/// stationary distribution and seeded, so the scene is the same on every run.
PoseTrack shaking_mount(double duration_s, double sigma_deg, double sigma_mm, double tau_s,
                        std::uint64_t seed) {
  constexpr double kStep = 0.005;
  const double a = std::exp(-kStep / tau_s);
  const double innovation = std::sqrt(1.0 - a * a);
  detail::SplitMix64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::array<double, 6> x{};  // yaw, pitch, roll (deg); x, y, z (mm)
  const std::array<double, 6> sigma = {sigma_deg, sigma_deg, sigma_deg,
                                       sigma_mm,  sigma_mm,  sigma_mm};
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = sigma[i] * gauss(rng);
  std::vector<PoseKey> keys;
  for (int k = 0; k * kStep <= duration_s + kStep; ++k) {
    keys.push_back({k * kStep, pose_at(Vector3d(x[3], x[4], x[5]) * 1e-3, x[0], x[1], x[2])});
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i] = a * x[i] + innovation * sigma[i] * gauss(rng);
    }
  }
  return PoseTrack(std::move(keys), "scene.mount_vibration");
}

/// A pedestrian 1.75 m tall in its own frame (x forward, origin on the ground): legs, torso,
/// arms, head.
SceneObject pedestrian(std::string name, std::int16_t id, PoseTrack motion) {
  SceneObject o;
  o.name = std::move(name);
  o.id = id;
  o.moving = true;
  o.motion = std::move(motion);
  o.primitives = {box({-0.08, 0.03, 0.0}, {0.08, 0.17, 0.85}, 0.25f),
                  box({-0.08, -0.17, 0.0}, {0.08, -0.03, 0.85}, 0.25f),
                  box({-0.12, -0.2, 0.85}, {0.12, 0.2, 1.45}, 0.45f),
                  box({-0.06, 0.2, 0.8}, {0.06, 0.27, 1.42}, 0.45f),
                  box({-0.06, -0.27, 0.8}, {0.06, -0.2, 1.42}, 0.45f),
                  Primitive::sphere({0.0, 0.0, 1.6}, 0.12, 0.35f)};
  return o;
}

/// A car 4.5 m long, 1.8 m wide, 1.45 m tall in its own frame (x forward, origin on the road
/// at its centre): body, cabin, four wheels.
std::vector<Primitive> car_shape(float paint) {
  std::vector<Primitive> p = {box({-2.25, -0.9, 0.3}, {2.25, 0.9, 0.95}, paint),
                              box({-1.3, -0.8, 0.95}, {0.9, 0.8, 1.45}, 0.15f)};
  for (const double x : {-1.4, 1.4}) {
    for (const double y : {-0.8, 0.8}) {
      p.push_back(Primitive::cylinder_between({x, y - 0.1, 0.32}, {x, y + 0.1, 0.32}, 0.32, 0.05f));
    }
  }
  return p;
}

SceneObject car(std::string name, std::int16_t id, bool moving, PoseTrack motion, float paint) {
  SceneObject o;
  o.name = std::move(name);
  o.id = id;
  o.moving = moving;
  o.motion = std::move(motion);
  o.primitives = car_shape(paint);
  return o;
}

/// Straight motion at constant speed from (x0, y0) with heading heading_deg, keyed at both
/// ends of [0, duration_s].
PoseTrack straight(double x0, double y0, double heading_deg, double speed_mps, double duration_s,
                   const std::string& field) {
  const double h = deg_to_rad(heading_deg);
  const Vector3d start(x0, y0, 0.0);
  const Vector3d end = start + speed_mps * duration_s * Vector3d(std::cos(h), std::sin(h), 0.0);
  return PoseTrack({{0.0, pose_at(start, heading_deg)}, {duration_s, pose_at(end, heading_deg)}},
                   field);
}

SceneSpec shaky_mount() {
  constexpr std::uint32_t kFrames = 80;
  SceneDefinition d = room_scene("shaky-mount",
                                 "A 0.7 m robot drives diagonally across the room, 6.1 m to 3.3 m "
                                 "away, in front of a static sensor whose mount shakes by 0.2 deg "
                                 "RMS per axis and 1.5 mm (AR(1), not in the poses).",
                                 kFrames, false);
  d.objects.push_back(robot("robot", 100, path({{0.0, 5.6, -2.4, 125.0}, {3.2, 3.0, 1.3, 125.0}})));
  d.sensor = static_sensor(0.6);
  d.mount_vibration = shaking_mount(kFrames / kFrameRateHz, 0.2, 1.5, 0.02, 601);
  return finish(std::move(d), 6);
}

SceneSpec shaky_moving_base() {
  constexpr std::uint32_t kFrames = 80;
  SceneDefinition d = room_scene("shaky-moving-base",
                                 "A 0.7 m robot crosses from right to left 4.5 m in front of a "
                                 "robot base driving forward at 0.4 m/s while turning right at "
                                 "2.5 deg/s; the sensor's mount shakes by 0.2 deg RMS per axis "
                                 "and 1.5 mm (AR(1), not in the odometry).",
                                 kFrames, false);
  d.objects.push_back(robot("robot", 100, path({{0.0, 4.6, -1.6, 90.0}, {3.2, 4.5, 1.5, 92.0}})));
  d.sensor = platform_sensor(kFrames / kFrameRateHz, 0.6, 0.4, -2.5);
  d.mount_vibration = shaking_mount(kFrames / kFrameRateHz, 0.2, 1.5, 0.02, 701);
  return finish(std::move(d), 7);
}

/// A yard 40 m across: ground, building fronts 17-18 m away on three sides, shipping
/// containers, lamp posts, a fence and parked pallets between 7 and 15 m (ids 1-39).
void add_yard(std::vector<SceneObject>& objects) {
  const Vector3d ux = Vector3d::UnitX(), uy = Vector3d::UnitY(), uz = Vector3d::UnitZ();
  objects.push_back(fixed("ground", 1, {wall({5.0, 0.0, 0.0}, uz, ux, 20.0, 20.0, 0.25f)}));
  objects.push_back(fixed("building ahead", 2, {wall({17.5, 0.0, 4.0}, -ux, uy, 20.0, 4.0, 0.5f)}));
  objects.push_back(fixed("building left", 3, {wall({5.0, 17.0, 4.0}, -uy, ux, 20.0, 4.0, 0.6f)}));
  objects.push_back(
      fixed("building right", 4, {wall({5.0, -17.0, 4.0}, uy, ux, 20.0, 4.0, 0.55f)}));
  objects.push_back(
      fixed("container a", 10, {floor_box(13.0, 6.0, 0.0, {3.0, 1.2, 1.3}, 20.0, 0.45f)}));
  objects.push_back(
      fixed("container b", 11, {floor_box(12.5, -7.5, 0.0, {1.2, 3.0, 1.3}, 10.0, 0.35f)}));
  objects.push_back(fixed("container c", 12,
                          {floor_box(8.0, 11.0, 0.0, {3.0, 1.2, 1.3}, -30.0, 0.5f),
                           floor_box(8.0, 11.0, 2.6, {3.0, 1.2, 1.3}, -30.0, 0.4f)}));
  objects.push_back(fixed("pallets", 13,
                          {floor_box(7.5, -3.5, 0.0, {0.6, 0.5, 0.4}, 5.0, 0.55f),
                           floor_box(7.6, -2.3, 0.0, {0.6, 0.5, 0.6}, -8.0, 0.6f)}));
  std::vector<Primitive> posts;
  for (const auto& [x, y] :
       {std::pair{9.0, 2.5}, std::pair{10.0, -10.5}, std::pair{4.0, 8.0}, std::pair{15.0, -1.0}}) {
    posts.push_back(vertical_cylinder(x, y, 0.0, 5.0, 0.08, 0.5f));
  }
  objects.push_back(fixed("lamp posts", 14, std::move(posts)));
  std::vector<Primitive> fence;
  for (int k = 0; k < 12; ++k) {
    fence.push_back(vertical_cylinder(14.0 + 0.2 * k, -12.0, 0.0, 1.2, 0.03, 0.4f));
  }
  fence.push_back(box({14.0, -12.05, 1.15}, {16.3, -11.95, 1.2}, 0.4f));
  objects.push_back(fixed("fence", 15, std::move(fence)));
}

SceneSpec fast_pan() {
  constexpr std::uint32_t kFrames = 80;
  const double duration = kFrames / kFrameRateHz;
  SceneDefinition d;
  d.name = "fast-pan";
  d.description =
      "A static sensor 1.2 m up pans left at 15 deg/s (exact odometry) over a yard while a "
      "pedestrian walks 9-11 m away and a robot drives from 13 m to 10 m.";
  d.frames = kFrames;
  d.frame_rate_hz = kFrameRateHz;
  d.max_range_m = 20.0;
  add_yard(d.objects);
  d.objects.push_back(
      pedestrian("pedestrian", 100, straight(8.5, -3.5, 60.0, 1.4, duration, "scene.pedestrian")));
  d.objects.push_back(
      robot("robot", 101, straight(12.3, 3.3, -150.0, 1.0, duration, "scene.robot")));
  d.sensor = PoseTrack({{0.0, pose_at({0.0, 0.0, 1.2}, -24.0)},
                        {duration, pose_at({0.0, 0.0, 1.2}, -24.0 + 15.0 * duration)}},
                       "scene.sensor");
  SceneSpec spec = finish(std::move(d), 8);
  spec.odometry.translation_sigma_m = 0.0;  // exact odometry: the pan is fully reported
  spec.odometry.rotation_sigma_deg = 0.0;
  return spec;
}

SceneSpec odometry_withheld() {
  constexpr std::uint32_t kFrames = 80;
  SceneDefinition d = room_scene("odometry-withheld",
                                 "A 0.7 m robot crosses from left to right 5.5 m in front of a "
                                 "robot base driving forward at 0.5 m/s while turning left at "
                                 "2 deg/s; the frames carry no odometry.",
                                 kFrames, false);
  d.objects.push_back(robot("robot", 100, path({{0.0, 5.6, 1.6, -90.0}, {3.2, 5.5, -1.5, -92.0}})));
  d.sensor = platform_sensor(kFrames / kFrameRateHz, 0.6, 0.5, 2.0);
  SceneSpec spec = finish(std::move(d), 9);
  spec.odometry.enabled = false;
  return spec;
}

/// A straight street along +x: road, kerbs, pavements, building fronts 9-10.5 m from the
/// centre line, parked cars on both sides, street lamps and trees (ids 1-99).
void add_street(std::vector<SceneObject>& objects) {
  const Vector3d ux = Vector3d::UnitX(), uz = Vector3d::UnitZ();
  objects.push_back(fixed("road", 1, {wall({60.0, 0.0, 0.0}, uz, ux, 90.0, 12.0, 0.12f)}));
  objects.push_back(fixed("pavements", 2,
                          {box({-30.0, 5.0, 0.0}, {150.0, 9.0, 0.12}, 0.35f),
                           box({-30.0, -9.0, 0.0}, {150.0, -5.0, 0.12}, 0.35f)}));
  // Buildings: blocks of varying length and set-back on both sides.
  std::vector<Primitive> left, right;
  double x = -30.0;
  for (int k = 0; x < 150.0; ++k) {
    const double length = 12.0 + 5.0 * ((k * 7) % 4);
    const double back = 9.0 + 0.5 * ((k * 3) % 4);
    const double height = 9.0 + 3.0 * ((k * 5) % 3);
    left.push_back(box({x, back, 0.0}, {x + length - 0.6, back + 8.0, height},
                       0.45f + 0.05f * static_cast<float>(k % 3)));
    right.push_back(box({x + 3.0, -back - 8.0, 0.0}, {x + 3.0 + length - 0.6, -back, height},
                        0.5f - 0.05f * static_cast<float>(k % 3)));
    x += length;
  }
  objects.push_back(fixed("buildings left", 3, std::move(left)));
  objects.push_back(fixed("buildings right", 4, std::move(right)));
  std::vector<Primitive> furniture;
  for (double lx = -20.0; lx < 150.0; lx += 25.0) {
    furniture.push_back(vertical_cylinder(lx, 5.6, 0.12, 6.0, 0.09, 0.5f));
    furniture.push_back(vertical_cylinder(lx + 12.0, -5.6, 0.12, 6.0, 0.09, 0.5f));
    furniture.push_back(vertical_cylinder(lx + 6.0, 6.5, 0.12, 2.5, 0.15, 0.3f));
    furniture.push_back(Primitive::sphere({lx + 6.0, 6.5, 3.6}, 1.4, 0.25f));
  }
  objects.push_back(fixed("lamps and trees", 5, std::move(furniture)));
  // Parked cars along both kerbs, with gaps.
  std::int16_t id = 10;
  for (double px = -10.0; px < 140.0; px += 5.6) {
    const int slot = static_cast<int>(std::lround((px + 10.0) / 5.6));
    if (slot % 4 != 3) {
      objects.push_back(car("parked car", id++, false,
                            PoseTrack::constant(pose_at({px, -4.1, 0.0}, 0.0)),
                            0.2f + 0.1f * static_cast<float>(slot % 5)));
    }
    if (slot % 3 != 1) {
      objects.push_back(car("parked car", id++, false,
                            PoseTrack::constant(pose_at({px + 2.0, 4.1, 0.0}, 180.0)),
                            0.25f + 0.1f * static_cast<float>(slot % 4)));
    }
  }
}

/// A car-mounted sensor 1.9 m up driving along the right lane (y = -1.6) at speed_mps, with
/// the pitch and roll of a car on a real road (about 0.15 deg) and 3 mm of heave, in the poses.
PoseTrack car_sensor(double duration_s, double speed_mps) {
  constexpr double kStep = 0.02;
  constexpr double kTwoPi = 2.0 * kPi;
  std::vector<PoseKey> keys;
  for (int k = 0; k * kStep <= duration_s + kStep; ++k) {
    const double t = k * kStep;
    const double pitch = 0.15 * std::sin(kTwoPi * 1.3 * t + 0.4);
    const double roll = 0.1 * std::sin(kTwoPi * 0.9 * t + 1.3);
    const double z = 1.9 + 0.003 * std::sin(kTwoPi * 1.7 * t);
    keys.push_back({t, pose_at({speed_mps * t, -1.6, z}, 0.0, pitch, roll)});
  }
  return PoseTrack(std::move(keys), "scene.sensor");
}

SceneSpec street_traffic() {
  constexpr std::uint32_t kFrames = 60;
  constexpr double kRateHz = 10.0;
  const double duration = kFrames / kRateHz;
  SceneDefinition d;
  d.name = "street-traffic";
  d.description =
      "A car-mounted sensor drives along a street at 8 m/s, 10 Hz: a car ahead in its lane "
      "pulls away, a cyclist ahead is overtaken, two vehicles come the other way, pedestrians "
      "walk on both pavements; parked cars and buildings line the street.";
  d.frames = kFrames;
  d.frame_rate_hz = kRateHz;
  d.fov_h_deg = 90.0;
  d.fov_v_deg = 40.0;
  d.max_range_m = 60.0;
  add_street(d.objects);
  d.objects.push_back(car("car ahead", 100, true,
                          straight(14.0, -1.6, 0.0, 10.5, duration, "scene.car_ahead"), 0.6f));
  d.objects.push_back(car("oncoming car", 101, true,
                          straight(70.0, 1.7, 180.0, 9.0, duration, "scene.oncoming"), 0.5f));
  SceneObject van =
      car("oncoming van", 102, true, straight(110.0, 1.8, 180.0, 7.0, duration, "scene.van"), 0.7f);
  van.primitives.push_back(box({-2.25, -0.95, 0.95}, {1.2, 0.95, 2.3}, 0.7f));
  d.objects.push_back(std::move(van));
  SceneObject cyclist =
      pedestrian("cyclist", 103, straight(25.0, -2.85, 0.0, 5.0, duration, "scene.cyclist"));
  cyclist.primitives.push_back(
      Primitive::cylinder_between({-0.55, -0.03, 0.35}, {-0.55, 0.03, 0.35}, 0.35, 0.1f));
  cyclist.primitives.push_back(
      Primitive::cylinder_between({0.55, -0.03, 0.35}, {0.55, 0.03, 0.35}, 0.35, 0.1f));
  d.objects.push_back(std::move(cyclist));
  d.objects.push_back(pedestrian("pedestrian right", 104,
                                 straight(20.0, -6.5, 0.0, 1.4, duration, "scene.pedestrian_r")));
  d.objects.push_back(pedestrian("pedestrian left", 105,
                                 straight(45.0, 6.8, 180.0, 1.3, duration, "scene.pedestrian_l")));
  d.objects.push_back(pedestrian("pedestrian crossing", 106,
                                 straight(56.4, 7.5, -90.0, 1.2, duration, "scene.pedestrian_x")));
  d.sensor = car_sensor(duration, 8.0);
  SceneSpec spec = finish(std::move(d), 10);
  spec.noise.max_range_m = 60.0;
  spec.scanner.frame_rate_hz = kRateHz;
  spec.scanner.fov_v_deg = 40.0;
  spec.scanner.el_center_deg = -5.0;  // a forward lidar on a car looks slightly down
  return spec;
}

struct Entry {
  BuiltinSceneInfo info;
  SceneSpec (*make)();
};

const std::vector<Entry>& entries() {
  static const std::vector<Entry> kEntries = {
      {{"robot-crossing", 0, "robot crosses left to right 5 m away, static sensor"},
       robot_crossing},
      {{"robot-approach", 1, "robot drives from 8 m to 2 m towards the sensor, then leaves"},
       robot_approach},
      {{"robot-crossing-moving", 2, "robot crosses left to right, sensor on a moving base"},
       robot_crossing_moving},
      {{"robot-approach-moving", 3, "robot approaches, sensor on a moving base"},
       robot_approach_moving},
      {{"manipulator", 4, "robot arm sweeps and lifts on a workbench, vibrating mount"},
       manipulator},
      {{"two-robots", -1, "a floor robot and a drone at different heights and distances"},
       two_robots},
      {{"shaky-mount", -1, "robot crosses diagonally, static sensor on a shaking mount"},
       shaky_mount},
      {{"shaky-moving-base", -1, "robot crosses, sensor on a moving base with a shaking mount"},
       shaky_moving_base},
      {{"fast-pan", -1, "sensor pans at 15 deg/s over a yard, objects at 7-13 m"}, fast_pan},
      {{"odometry-withheld", -1, "robot crosses, moving sensor whose frames carry no odometry"},
       odometry_withheld},
      {{"street-traffic", -1, "car-mounted sensor at 8 m/s, 10 Hz, traffic both ways"},
       street_traffic},
  };
  return kEntries;
}

}  // namespace

std::vector<BuiltinSceneInfo> builtin_scenes() {
  std::vector<BuiltinSceneInfo> out;
  for (const Entry& e : entries()) out.push_back(e.info);
  return out;
}

SceneSpec make_builtin_scene(std::string_view name_or_number) {
  std::string valid;
  for (const Entry& e : entries()) {
    const bool number_match =
        e.info.paper_sequence >= 0 && name_or_number == std::to_string(e.info.paper_sequence);
    if (name_or_number == e.info.name || number_match) return e.make();
    if (!valid.empty()) valid += ", ";
    valid += e.info.name;
    if (e.info.paper_sequence >= 0) valid += " (" + std::to_string(e.info.paper_sequence) + ")";
  }
  throw ConfigError("scene",
                    "unknown scene '" + std::string(name_or_number) + "'; valid names: " + valid);
}

}  // namespace fovea::sensor
