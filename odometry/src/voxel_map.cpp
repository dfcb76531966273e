#include "voxel_map.hpp"

#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

namespace fovea::odometry::detail {
namespace {

// Smallest over middle eigenvalue of a voxel's scatter above which it is not taken as a plane.
constexpr double kMaxPlaneThickness = 0.1;
// Fewest points a voxel's plane is fitted to.
constexpr std::size_t kMinPlanePoints = 5;

}  // namespace

bool VoxelSet::insert(const Voxel& v) {
  // 21 bits per axis (voxels within +-2^20 of the origin), tagged so that no key is empty.
  constexpr std::uint64_t kMask = (1u << 21) - 1, kBias = 1u << 20, kTag = 1ull << 63;
  const std::uint64_t key = kTag | ((static_cast<std::uint64_t>(v.x() + kBias) & kMask) << 42) |
                            ((static_cast<std::uint64_t>(v.y() + kBias) & kMask) << 21) |
                            (static_cast<std::uint64_t>(v.z() + kBias) & kMask);
  const std::size_t mask = slots_.size() - 1;
  // Fibonacci hashing: the key's high product bits index the table.
  const std::size_t start = static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> shift_);
  for (std::size_t i = start;; i = (i + 1) & mask) {
    if (slots_[i] == key) return false;
    if (slots_[i] == 0) {
      slots_[i] = key;
      return true;
    }
  }
}

void VoxelSet::clear(std::size_t capacity) {
  // More slots than voxels can be inserted, so a probe always ends.
  std::size_t n = 64;
  int bits = 6;
  while (n < capacity + capacity / 2 + 1) {
    n *= 2;
    ++bits;
  }
  slots_.assign(n, 0);
  shift_ = 64 - bits;
}

void voxel_downsample(std::span<const Eigen::Vector3d> points, double voxel_size, VoxelSet& seen,
                      std::vector<Eigen::Vector3d>& out) {
  const double inv = 1.0 / voxel_size;
  seen.clear(points.size());
  out.clear();
  out.reserve(points.size());
  // Neighbouring cells of a row mostly share a voxel: those skip the table.
  Voxel last(std::numeric_limits<int>::min(), 0, 0);
  for (const Eigen::Vector3d& p : points) {
    const Voxel v = voxel_of(p, inv);
    if (v == last) continue;
    last = v;
    if (seen.insert(v)) out.push_back(p);
  }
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
