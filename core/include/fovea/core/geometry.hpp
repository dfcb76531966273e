#pragma once
// Sensor axes follow ROS REP 103: x forward (azimuth 0, elevation 0), y left, z up.
// Azimuth grows to the left (towards +y), elevation grows upwards (towards +z).
// Poses are world_from_sensor rigid transforms in metres.

#include <Eigen/Geometry>
#include <optional>

namespace fovea {

using Pose = Eigen::Isometry3d;  ///< world_from_sensor, metres

/// Unit ray direction in sensor axes: (cos el cos az, cos el sin az, sin el).
Eigen::Vector3d ray_direction(double azimuth_rad, double elevation_rad) noexcept;

/// Azimuth and elevation (radians) of a direction in sensor axes (need not be unit length).
struct Angles {
  double azimuth_rad = 0.0;
  double elevation_rad = 0.0;
};
Angles direction_angles(const Eigen::Vector3d& direction) noexcept;

/// A pose stamped with a time, as odometry reports it.
struct StampedPose {
  double time_s = 0.0;
  Pose world_from_sensor = Pose::Identity();
};

/// True when every coefficient is finite and the rotation part is orthonormal to `tolerance`.
bool is_valid_pose(const Pose& pose, double tolerance = 1e-6) noexcept;

/// Interpolates between two poses (slerp on rotation, lerp on translation), s in [0, 1].
Pose interpolate(const Pose& a, const Pose& b, double s) noexcept;

}  // namespace fovea
