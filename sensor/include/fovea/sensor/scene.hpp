#pragma once
// Analytic scenes: rigid objects built from primitives (infinite planes, rectangles, oriented
// boxes, capped cylinders, spheres), animated by keyframes or joint chains, seen by a sensor on
// a keyframed trajectory. A Scene is a World: it answers every ray exactly (nearest hit,
// reflectivity, incidence, object id) and knows the ground truth of each hit.
//
// Frames and units: metres, radians, seconds. The world frame is z up. Each object has its own
// frame (world_from_object, changing with time); each primitive is placed in its object's frame
// by `object_from_primitive`. The sensor follows ROS REP 103 (x forward, y left, z up: azimuth
// grows to the left, elevation upwards) and its pose is world_from_sensor.
//
// Thread safety: a constructed Scene is immutable; every const member (cast, moving_extent,
// true_pose, object_pose) may be called from any number of threads at once.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "fovea/core/geometry.hpp"
#include "fovea/sensor/world.hpp"

namespace fovea::sensor {

/// One keyframe of a rigid motion.
struct PoseKey {
  double time_s = 0.0;
  Pose pose = Pose::Identity();
};

/// Keyframed rigid motion: translation interpolated linearly, rotation by slerp (shortest arc)
/// between neighbouring keys; held at the first key before it and at the last key after it.
/// An empty track is the identity; a single key is a constant pose.
class PoseTrack {
 public:
  PoseTrack() = default;
  /// Throws ConfigError(`field`...) when a time is not finite, times are not strictly
  /// increasing, or a pose is not a rigid transform (is_valid_pose).
  explicit PoseTrack(std::vector<PoseKey> keys, const std::string& field = "track");
  static PoseTrack constant(const Pose& pose) { return PoseTrack({{0.0, pose}}); }

  /// Pose at `time_s`. Cheap (binary search, one slerp); never throws.
  Pose at(double time_s) const noexcept;
  /// True when the pose never changes (no key, one key, or all keys equal).
  bool is_constant() const noexcept { return constant_; }
  const std::vector<PoseKey>& keys() const noexcept { return keys_; }

 private:
  struct Key {
    double time_s;
    Eigen::Quaterniond rotation;
    Eigen::Vector3d translation;
    Eigen::Vector3d axis;  ///< slerp to the next key as rotation * AngleAxis(s angle, axis)
    double angle = 0.0;    ///< shortest-arc angle to the next key, [0, pi]
  };
  std::vector<PoseKey> keys_;
  std::vector<Key> compiled_;
  bool constant_ = true;
};

/// One keyframe of a scalar (a joint angle, say).
struct ScalarKey {
  double time_s = 0.0;
  double value = 0.0;
};

/// Keyframed scalar, linear between keys, held outside them. Empty: always 0.
class ScalarTrack {
 public:
  ScalarTrack() = default;
  /// Throws ConfigError(`field`...) when a time or value is not finite or times are not strictly
  /// increasing.
  explicit ScalarTrack(std::vector<ScalarKey> keys, const std::string& field = "track");
  double at(double time_s) const noexcept;
  bool is_constant() const noexcept { return constant_; }
  bool empty() const noexcept { return keys_.empty(); }
  const std::vector<ScalarKey>& keys() const noexcept { return keys_; }

 private:
  std::vector<ScalarKey> keys_;
  bool constant_ = true;
};

enum class Shape : std::uint8_t { plane, rectangle, box, cylinder, sphere };
const char* to_string(Shape shape) noexcept;

/// An analytic surface in its object's frame. Local axes of each shape (in the primitive's own
/// frame, placed by object_from_primitive):
///   plane      the infinite plane z = 0 (normal +z)
///   rectangle  the part |x| <= half_extents_m.x, |y| <= half_extents_m.y of z = 0
///   box        |x|, |y|, |z| <= half_extents_m (centred, oriented by the pose)
///   cylinder   x^2 + y^2 <= radius_m^2, |z| <= half_length_m: axis along local z, both ends
///              capped
///   sphere     |p| <= radius_m (centred)
/// Surfaces are two-sided: a ray from inside a box, cylinder or sphere hits its inner wall.
struct Primitive {
  Shape shape = Shape::box;
  Pose object_from_primitive = Pose::Identity();
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Constant(0.5);  ///< rectangle (x, y), box
  double radius_m = 0.5;                                            ///< cylinder, sphere
  double half_length_m = 0.5;                                       ///< cylinder
  float reflectivity = 0.5f;                                        ///< [0, 1]

  /// Infinite plane through `point_m` with normal `normal` (any non-zero length; throws
  /// ConfigError("primitive.normal") when zero or not finite).
  static Primitive plane(const Eigen::Vector3d& point_m, const Eigen::Vector3d& normal,
                         float reflectivity);
  static Primitive rectangle(const Pose& object_from_rectangle,
                             const Eigen::Vector2d& half_extents_m, float reflectivity);
  static Primitive box(const Pose& object_from_box, const Eigen::Vector3d& half_extents_m,
                       float reflectivity);
  /// Axis-aligned box between two opposite corners (object frame).
  static Primitive aligned_box(const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m,
                               float reflectivity);
  static Primitive cylinder(const Pose& object_from_cylinder, double radius_m, double half_length_m,
                            float reflectivity);
  /// Cylinder whose axis runs from `from_m` to `to_m` (object frame, distinct points; throws
  /// ConfigError("primitive.axis") when they coincide).
  static Primitive cylinder_between(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m,
                                    double radius_m, float reflectivity);
  static Primitive sphere(const Eigen::Vector3d& centre_m, double radius_m, float reflectivity);
};

/// A rigid body: primitives sharing one pose, one ground-truth id and one `moving` flag (a
/// robot = base box + wheels + body cylinder + mast). Its pose at time t is
///   world_from_object(t) = world_from_parent(t) * motion.at(t) * R(joint_axis, joint_angle(t))
/// where world_from_parent is the identity for a root object (parent = -1) and R is the
/// rotation by joint_angle_rad.at(t) about joint_axis (identity when the track is empty). A
/// manipulator is a chain: each link's `motion` is the constant offset from its parent's frame
/// to its joint, and its joint angle is keyframed.
struct SceneObject {
  std::string name;
  std::int16_t id = 0;  ///< ground-truth id, [0, 32767]; links of one machine may share it
  bool moving = false;  ///< ground truth: rays hitting it hit a moving object (not derived
                        ///< from the tracks: a mounted arm's fixed base may stay false)
  std::vector<Primitive> primitives;  ///< at least one
  int parent = -1;   ///< index of the parent in SceneDefinition::objects (lower), or -1
  PoseTrack motion;  ///< parent_from_joint (root: world_from_object) keyframes
  Eigen::Vector3d joint_axis = Eigen::Vector3d::UnitZ();  ///< unit, in the joint frame
  ScalarTrack joint_angle_rad;                            ///< empty: no joint rotation
};

/// Everything a Scene is made of. validate() throws ConfigError naming the field, e.g.
/// "scene.objects[3].primitives[1].radius_m".
struct SceneDefinition {
  std::string name = "scene";
  std::string description;
  std::uint32_t frames = 75;    ///< [1, 10,000,000]
  double frame_rate_hz = 25.0;  ///< (0, 1000]
  double fov_h_deg = 90.0;      ///< (0, 180]
  double fov_v_deg = 62.5;      ///< (0, 180)
  double max_range_m = 20.0;    ///< no hit beyond, (0, 1000]
  std::vector<SceneObject> objects;
  PoseTrack sensor;  ///< world_from_sensor keyframes (sensor axes REP 103), as odometry knows it
  /// Unreported mount vibration: mount_from_sensor keyframes (empty: none). The true pose is
  /// sensor.at(t) * mount_vibration.at(t); odometry (reported_pose) sees sensor.at(t) only.
  PoseTrack mount_vibration;
  void validate() const;
};

/// An analytic, animated scene. Construction validates and precomputes: static primitives are
/// baked into the world frame and put in a bounding-volume hierarchy (room-sized ones and
/// infinite planes are tested on every ray), animated objects get a sphere they never leave
/// and bounding spheres per object and primitive. cast() thus needs no per-time cache: about
/// 100-160 ns per ray on the built-in scenes (under 6 ms for 36,000 rays).
class Scene final : public World {
 public:
  /// At most kMaxAnimatedObjects objects may have a time-varying pose. Throws ConfigError.
  static constexpr int kMaxAnimatedObjects = 64;
  explicit Scene(SceneDefinition definition);
  ~Scene() override;
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  /// has_truth is always true; camera_moving is true when the sensor track is not constant.
  const WorldInfo& info() const override { return info_; }
  /// Nearest hit over all primitives at their poses at `time_s`, the ray leaving the sensor's
  /// true pose at `time_s` along ray_direction(az, el). `frame` is not used. hit = false when
  /// nothing lies within info().max_range_m.
  WorldHit cast(double time_s, std::uint32_t frame, double azimuth_rad,
                double elevation_rad) const override;
  std::optional<Pose> true_pose(double time_s, std::uint32_t frame) const override;
  /// definition().sensor at `time_s` (the mount's pose, without mount_vibration).
  std::optional<Pose> reported_pose(double time_s, std::uint32_t frame) const override;
  /// Union of the elevation intervals in which a ray, cast at the single instant `time_s`,
  /// hits a moving object (occlusion included), within the field (|az - az_center| <= fov_h/2,
  /// |el - el_center| <= fov_v/2). Each
  /// moving object's angular window is bounded exactly from its primitives' bounding boxes
  /// clipped to the field; inside it rays are cast on a 0.1 x 0.1 deg grid, and every change
  /// between hit and miss rows is refined at 0.02 deg, the boundary put half-way between the
  /// last hit and the first miss row (error <= 0.01 deg). Visible parts of a moving object
  /// thinner than 0.1 deg (either way) that no grid ray meets can be missed. Costs well under
  /// a millisecond for a robot-sized object. Never nullopt: a Scene always has ground truth.
  /// Throws ConfigError unless 0 < fov_h_rad <= pi, 0 < fov_v_rad <= pi and both centres
  /// are within +-pi / 2.
  std::optional<std::vector<ElevationInterval>> moving_extent(double time_s, std::uint32_t frame,
                                                              const Field& field) const override;

  /// As moving_extent, per ground-truth id (each id's rays only: an object hidden behind
  /// another moving object is not in view where it is hidden). Never nullopt. Same cost per
  /// object as moving_extent. Throws ConfigError as moving_extent.
  std::optional<std::vector<ObjectExtent>> moving_extents_by_object(
      double time_s, std::uint32_t frame, const Field& field) const override;

  /// Per moving ground-truth id: its parts' bounding-sphere centres at `time_s`, averaged,
  /// against the sensor's true position; the rates by a central difference over +-1 ms.
  /// Never nullopt.
  std::optional<std::vector<ObjectMotion>> moving_object_motion(double time_s,
                                                                std::uint32_t frame) const override;

  /// Casts from an explicit sensor pose (world_from_sensor) with objects at `time_s`.
  WorldHit cast_from(const Pose& world_from_sensor, double time_s, double azimuth_rad,
                     double elevation_rad) const noexcept;
  /// world_from_object of definition().objects[index] at `time_s`. Throws std::out_of_range.
  Pose object_pose(std::size_t index, double time_s) const;
  const SceneDefinition& definition() const noexcept { return definition_; }
  /// Duration covered by the frames: frames / frame_rate_hz, seconds.
  double duration_s() const noexcept { return info_.frames / info_.frame_rate_hz; }

  struct Compiled;  ///< private precomputed representation (sensor/src/scene_internal.hpp)

 private:
  /// The true world_from_sensor at `time_s`: sensor * mount_vibration.
  Pose sensor_pose(double time_s) const noexcept;
  SceneDefinition definition_;
  WorldInfo info_;
  std::unique_ptr<const Compiled> compiled_;
};

}  // namespace fovea::sensor
