#include "fovea/core/geometry.hpp"

#include <cmath>

namespace fovea {

Eigen::Vector3d ray_direction(double azimuth_rad, double elevation_rad) noexcept {
  const double ce = std::cos(elevation_rad);
  return {ce * std::cos(azimuth_rad), ce * std::sin(azimuth_rad), std::sin(elevation_rad)};
}

Angles direction_angles(const Eigen::Vector3d& d) noexcept {
  return {std::atan2(d.y(), d.x()), std::atan2(d.z(), std::hypot(d.x(), d.y()))};
}

bool is_valid_pose(const Pose& pose, double tolerance) noexcept {
  if (!pose.matrix().allFinite()) return false;
  const Eigen::Matrix3d r = pose.linear();
  return (r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= tolerance &&
         std::abs(r.determinant() - 1.0) <= tolerance;
}

Pose interpolate(const Pose& a, const Pose& b, double s) noexcept {
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  Pose out = Pose::Identity();
  out.linear() = qa.slerp(s, qb).toRotationMatrix();
  out.translation() = (1.0 - s) * a.translation() + s * b.translation();
  return out;
}

}  // namespace fovea
