#pragma once
// What the simulated scanner looks at: a world answers one ray at a time. Built-in scenes
// (analytic primitives, animated) and range-sequence replay both implement it, so the same
// scanner, receiver and loop run on either.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fovea/core/geometry.hpp"
#include "fovea/core/saliency.hpp"

namespace fovea::sensor {

/// The answer to one ray.
struct WorldHit {
  bool hit = false;            ///< false: nothing within max range
  double range_m = 0.0;        ///< Euclidean distance along the ray
  float reflectivity = 0.0f;   ///< surface reflectivity in [0, 1]
  double cos_incidence = 1.0;  ///< |cos| of the angle between ray and surface normal
  std::int16_t object = -1;    ///< id of the object hit (kNoObject = -1 when none)
  bool moving = false;         ///< the object hit moves in this world (ground truth)
  bool has_truth = true;       ///< false when the world cannot tell (replay without masks)
};

struct WorldInfo {
  std::string name;
  std::string description;
  std::uint32_t frames = 0;       ///< frames the world defines (scene length, recording length)
  double frame_rate_hz = 25.0;
  double fov_h_deg = 90.0;        ///< the field the world was made for (sensor default)
  double fov_v_deg = 62.5;
  double az_center_deg = 0.0;     ///< the field's centre (a recording's may be off-centre)
  double el_center_deg = 0.0;
  double max_range_m = 20.0;
  bool has_truth = false;         ///< per-ray truth and moving_extent are available
  bool camera_moving = false;
  /// False where each frame is one instant (a replayed recording: the range-sequence format
  /// has no sample times), so nothing moves between the rows the scanner takes of it.
  bool moves_within_frame = true;
};

/// The vertical extent of one moving object (all parts sharing a ground-truth id).
struct ObjectExtent {
  std::string name;      ///< the first object of that id, e.g. "robot"
  std::int16_t id = -1;  ///< ground-truth id
  std::vector<ElevationInterval> extent;  ///< disjoint, top first; never empty
};

/// Where one moving object (all parts sharing a ground-truth id) is going, seen from the
/// sensor: its reference point is the mean of its parts' bounding-sphere centres.
struct ObjectMotion {
  std::string name;               ///< the first object of that id
  std::int16_t id = -1;           ///< ground-truth id
  double range_m = 0.0;           ///< distance from the sensor's true position to the point
  /// d/dt of range_m: > 0 the object recedes along the line of sight, < 0 it approaches.
  double range_rate_mps = 0.0;
  /// The same rate with the sensor held where it is: the object's own motion along the line of
  /// sight. > 0 means it is farther than a model of a static world carried by the odometry
  /// predicts (it moves away from where the sensor is), whatever the sensor does.
  double own_range_rate_mps = 0.0;
};

class World {
 public:
  virtual ~World() = default;
  virtual const WorldInfo& info() const = 0;

  /// Casts the ray (azimuth, elevation) given in sensor axes, with the sensor at its true pose
  /// at `time_s`, during sensor frame `frame` (replay uses the frame to pick the recording
  /// frame; analytic scenes use the time). Thread-safe: const and free of hidden state.
  virtual WorldHit cast(double time_s, std::uint32_t frame, double azimuth_rad,
                        double elevation_rad) const = 0;

  /// The sensor's true pose (world_from_sensor) at `time_s`; nullopt when unknown.
  virtual std::optional<Pose> true_pose(double time_s, std::uint32_t frame) const = 0;
  /// The pose odometry knows: true_pose without what the robot cannot sense (a Scene's mount
  /// vibration). This default: true_pose.
  virtual std::optional<Pose> reported_pose(double time_s, std::uint32_t frame) const {
    return true_pose(time_s, frame);
  }

  /// Union of the vertical extents (elevation, sensor axes) of every moving object visible in
  /// `field` (ScanGeometry::field()) at `time_s`, clipped to it: exact for analytic scenes,
  /// from the recording's mask for replay. Empty when no moving object is in view; nullopt
  /// when the world has no ground truth for that frame.
  virtual std::optional<std::vector<ElevationInterval>> moving_extent(
      double time_s, std::uint32_t frame, const Field& field) const = 0;

  /// As moving_extent, one entry per moving object in view (grouped by ground-truth id, in the
  /// order of the world's objects); objects not in view are left out. nullopt when the world
  /// cannot tell its moving objects apart (this default; replay's masks cannot).
  virtual std::optional<std::vector<ObjectExtent>> moving_extents_by_object(
      double time_s, std::uint32_t frame, const Field& field) const {
    (void)time_s, (void)frame, (void)field;
    return std::nullopt;
  }

  /// Every moving object's range and range rate from the sensor at `time_s` (in the order of
  /// the world's objects, one per ground-truth id, in view or not). nullopt when the world
  /// cannot tell its moving objects apart (this default; replay).
  virtual std::optional<std::vector<ObjectMotion>> moving_object_motion(
      double time_s, std::uint32_t frame) const {
    (void)time_s, (void)frame;
    return std::nullopt;
  }
};

}  // namespace fovea::sensor
