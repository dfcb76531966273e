#include "voxel_map.hpp"

#include <cmath>
#include <unordered_set>

#include <Eigen/Eigenvalues>

namespace fovea::odometry::detail {
namespace {

// Smallest over middle eigenvalue of a voxel's scatter above which it is not taken as a plane.
constexpr double kMaxPlaneThickness = 0.1;
// Fewest points a voxel's plane is fitted to.
constexpr std::size_t kMinPlanePoints = 5;

}  // namespace

std::vector<Eigen::Vector3d> voxel_downsample(std::span<const Eigen::Vector3d> points,
                                              double voxel_size) {
  const double inv = 1.0 / voxel_size;
  std::unordered_set<Voxel, VoxelHash> seen;
  seen.reserve(points.size());
  std::vector<Eigen::Vector3d> out;
  out.reserve(points.size());
  for (const Eigen::Vector3d& p : points) {
    if (seen.insert(voxel_of(p, inv)).second) out.push_back(p);
  }
  return out;
}

const Eigen::Vector3d& Bucket::plane_normal(double min_extent_m) const {
  if (normal_ready) return normal;
  normal_ready = true;
  normal.setZero();
  if (points.size() < kMinPlanePoints) return normal;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& q : points) mean += q;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& q : points) cov.noalias() += (q - mean) * (q - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(cov);
  // Points on a line, or a sliver, leave the plane's tilt to the noise, and a voxel across an
  // edge or corner has no one plane.
  const Eigen::Vector3d values = eig.eigenvalues() / static_cast<double>(points.size());
  if (values(1) < min_extent_m * min_extent_m || values(0) > kMaxPlaneThickness * values(1)) {
    return normal;
  }
  normal = eig.eigenvectors().col(0).normalized();
  centroid = mean;
  return normal;
}

std::size_t VoxelMap::size() const noexcept {
  std::size_t n = 0;
  for (const auto& [voxel, bucket] : voxels_) n += bucket.points.size();
  return n;
}

void VoxelMap::add(std::span<const Eigen::Vector3d> points) {
  for (const Eigen::Vector3d& p : points) {
    Bucket& bucket = voxels_[voxel_of(p, inv_size_)];
    if (bucket.points.size() < max_points_) {
      if (bucket.points.empty()) bucket.points.reserve(max_points_);
      bucket.points.push_back(p);
      bucket.normal_ready = false;
    }
  }
}

void VoxelMap::remove_far(const Eigen::Vector3d& origin, double radius) {
  const double r2 = radius * radius;
  std::erase_if(voxels_, [&](const auto& item) {
    return item.second.points.empty() || (item.second.points.front() - origin).squaredNorm() > r2;
  });
}

Neighbour VoxelMap::nearest(const Eigen::Vector3d& query, double max_squared_distance) const {
  Neighbour best;
  best.squared_distance = max_squared_distance;
  // Only the voxels the search ball reaches, at most one voxel away (one to three per axis).
  const double reach = std::min(std::sqrt(max_squared_distance), 1.0 / inv_size_);
  const Voxel lo = voxel_of(query - Eigen::Vector3d::Constant(reach), inv_size_);
  const Voxel hi = voxel_of(query + Eigen::Vector3d::Constant(reach), inv_size_);
  for (int x = lo.x(); x <= hi.x(); ++x) {
    for (int y = lo.y(); y <= hi.y(); ++y) {
      for (int z = lo.z(); z <= hi.z(); ++z) {
        const auto it = voxels_.find(Voxel(x, y, z));
        if (it == voxels_.end()) continue;
        for (const Eigen::Vector3d& p : it->second.points) {
          const double d2 = (p - query).squaredNorm();
          if (d2 < best.squared_distance) {
            best.squared_distance = d2;
            best.point = p;
            best.voxel = &it->second;
          }
        }
      }
    }
  }
  return best;
}

}  // namespace fovea::odometry::detail
