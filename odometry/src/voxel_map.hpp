#pragma once
// The local map: points in world coordinates bucketed by voxel (KISS-ICP's VoxelHashMap), at
// most max_points_per_voxel per voxel, nearest neighbour among the voxels a search ball reaches.

#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

namespace fovea::odometry::detail {

using Voxel = Eigen::Vector3i;

struct VoxelHash {
  std::size_t operator()(const Voxel& v) const noexcept {
    // The primes of Teschner et al., "Optimized Spatial Hashing for Collision Detection".
    const auto x = static_cast<std::uint32_t>(v.x()), y = static_cast<std::uint32_t>(v.y()),
               z = static_cast<std::uint32_t>(v.z());
    return static_cast<std::size_t>((x * 73856093u) ^ (y * 19349663u) ^ (z * 83492791u));
  }
};

inline Voxel voxel_of(const Eigen::Vector3d& p, double inv_size) {
  return (p * inv_size).array().floor().cast<int>();
}

/// A set of voxels in one flat open-addressed table (the downsampling's, refilled per frame:
/// a node-based set spends its time allocating).
class VoxelSet {
 public:
  /// Empties the set, sized for `capacity` voxels.
  void clear(std::size_t capacity);
  /// True when `v` was not in the set.
  bool insert(const Voxel& v);

 private:
  std::vector<std::uint64_t> slots_;  ///< 0: empty
  int shift_ = 58;                    ///< 64 - log2(slots)
};

/// One point per occupied voxel of `voxel_size` (the first that falls in it), in input order,
/// into `out`; `seen` is scratch.
void voxel_downsample(std::span<const Eigen::Vector3d> points, double voxel_size, VoxelSet& seen,
                      std::vector<Eigen::Vector3d>& out);

/// A voxel's points and the normal of their best-fit plane (computed when first asked for
/// after a change; invalid with fewer than three points).
struct Bucket {
  std::vector<Eigen::Vector3d> points;
  mutable Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  mutable Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< valid with the normal
  mutable bool normal_ready = false;
  /// The unit normal, or zero when the points do not fit a plane: too few, thicker than a
  /// tenth of their width, or narrower than min_extent_m (standard deviation) in a direction.
  const Eigen::Vector3d& plane_normal(double min_extent_m) const;
};

struct Neighbour {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  double squared_distance = 0.0;
  const Bucket* voxel = nullptr;  ///< the voxel the point is in; nullptr: none in reach
};

class VoxelMap {
 public:
  VoxelMap(double voxel_size, int max_points_per_voxel)
      : inv_size_(1.0 / voxel_size), max_points_(static_cast<std::size_t>(max_points_per_voxel)) {}

  void clear() { voxels_.clear(); }
  bool empty() const noexcept { return voxels_.empty(); }
  std::size_t size() const noexcept;
  /// Adds world points; a full voxel takes no more.
  void add(std::span<const Eigen::Vector3d> points);
  /// Drops voxels whose first point is farther than `radius` from `origin`.
  void remove_far(const Eigen::Vector3d& origin, double radius);
  /// The voxel holding `point`, or nullptr when it is empty.
  const Bucket* at(const Eigen::Vector3d& point) const {
    const auto it = voxels_.find(voxel_of(point, inv_size_));
    return it == voxels_.end() ? nullptr : &it->second;
  }
  /// The nearest map point within sqrt(max_squared_distance), searched at most one voxel away,
  /// or none (voxel == nullptr).
  Neighbour nearest(const Eigen::Vector3d& query, double max_squared_distance) const;

 private:
  double inv_size_;
  std::size_t max_points_;
  std::unordered_map<Voxel, Bucket, VoxelHash> voxels_;
};

}  // namespace fovea::odometry::detail
