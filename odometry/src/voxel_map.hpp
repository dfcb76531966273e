#pragma once
// The local map: points in world coordinates bucketed by voxel (KISS-ICP's VoxelHashMap), at
// most max_points_per_voxel per voxel, nearest neighbour among the voxels a search ball reaches.
// Flat storage (buckets in one vector, an open-addressed index): registration looks a voxel up
// for every point at every iteration, and a node-based map spends that time chasing pointers.

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace fovea::odometry::detail {

using Voxel = Eigen::Vector3i;

/// Registration gives up on a pose farther than this from the world's origin, m: voxel indices
/// (at least 0.0025 m) of points within 10 km of such poses stay within int.
constexpr double kMaxTranslationM = 1.0e6;

/// floor(x) for |x| < 2^31 (callers keep coordinates in range: points within max_range_m of
/// poses within kMaxTranslationM): truncation corrected below zero, cheaper than std::floor
/// without SSE4.1's rounding instruction.
inline int floor_to_int(double x) noexcept {
  const int i = static_cast<int>(x);
  return i - static_cast<int>(x < static_cast<double>(i));
}

inline Voxel voxel_of(const Eigen::Vector3d& p, double inv_size) {
  return Voxel(floor_to_int(p.x() * inv_size), floor_to_int(p.y() * inv_size),
               floor_to_int(p.z() * inv_size));
}

/// A voxel's coordinates packed, 21 bits each (voxels beyond +-2^20 alias), tagged so that no
/// key is 0.
inline std::uint64_t voxel_key(const Voxel& v) noexcept {
  constexpr std::uint64_t kMask = (1u << 21) - 1, kTag = 1ull << 63;
  const auto bits = [](int c) { return static_cast<std::uint64_t>(static_cast<std::uint32_t>(c)); };
  return kTag | ((bits(v.x()) & kMask) << 42) | ((bits(v.y()) & kMask) << 21) |
         (bits(v.z()) & kMask);
}

/// Fibonacci hashing's multiply (2^64 / the golden ratio): its high bits index a table.
inline std::uint64_t fibonacci_mix(std::uint64_t key) noexcept {
  return key * 0x9E3779B97F4A7C15ull;
}

/// A voxel's table hash (Fibonacci hashing of its key); tables keep the high bits.
inline std::uint64_t voxel_hash(const Voxel& v) noexcept { return fibonacci_mix(voxel_key(v)); }

/// A set of voxels (the downsampling's, refilled per frame): blocks of 4 x 4 x 4 voxels in one
/// flat open-addressed table, each with a bit per voxel. Points in scan order fall mostly in
/// the block of the point before, and a frame's blocks are few enough for the table to stay
/// in cache.
class VoxelSet {
 public:
  /// Empties the set, sized for about `capacity` voxels (it grows beyond when needed).
  void clear(std::size_t capacity);
  /// Adds `v`: 1 when it was not in the set, else 0. No branch on the answer, for loops that
  /// compact their output by it: which voxels are new does not follow a pattern the branch
  /// predictor can learn.
  std::size_t insert_bit(const Voxel& v) {
    // Arithmetic shifts: floor division by 4, negative coordinates included.
    const Voxel block(v.x() >> 2, v.y() >> 2, v.z() >> 2);
    const std::uint64_t bit = std::uint64_t{1} << (((v.x() & 3) << 4) | ((v.y() & 3) << 2) |
                                                   (v.z() & 3));
    if (last_ == nullptr || last_->block != block) last_ = &slot(block);
    const std::uint64_t mask = last_->mask;
    const std::size_t fresh = (mask & bit) == 0 ? 1 : 0;
    last_->mask = mask | bit;
    count_ += fresh;
    return fresh;
  }
  std::size_t size() const noexcept { return count_; }

 private:
  struct Slot {
    Voxel block = Voxel::Zero();
    std::uint64_t mask = 0;  ///< 0: empty slot
  };
  /// The slot of `block`, a new one when it has none.
  Slot& slot(const Voxel& block);
  void grow();
  std::vector<Slot> slots_;
  Slot* last_ = nullptr;       ///< the slot of the last insert's block
  std::size_t count_ = 0;      ///< voxels
  std::size_t blocks_ = 0;     ///< slots in use
  int shift_ = 58;             ///< 64 - log2(slots)
};

/// A voxel's points and the normal of their best-fit plane (computed when first asked for
/// after a change; invalid with fewer than five points).
struct Bucket {
  Voxel voxel = Voxel::Zero();
  std::vector<Eigen::Vector3d> points;
  mutable Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  mutable Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< valid with the normal
  mutable bool normal_ready = false;
  /// The unit normal, or zero when the points do not fit a plane: too few, thicker than a
  /// tenth of their width, or narrower than min_extent_m (standard deviation) in a direction.
  const Eigen::Vector3d& plane_normal(double min_extent_m) const {
    return normal_ready ? normal : fit_plane(min_extent_m);
  }

 private:
  const Eigen::Vector3d& fit_plane(double min_extent_m) const;
};

struct Neighbour {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  double squared_distance = 0.0;
  const Bucket* voxel = nullptr;  ///< the voxel the point is in; nullptr: none in reach
};

class VoxelMap {
 public:
  VoxelMap(double voxel_size, int max_points_per_voxel);

  /// Empties the map (keeping its memory) with a new voxel size.
  void clear(double voxel_size);
  bool empty() const noexcept { return buckets_.empty(); }
  /// Points in the map.
  std::size_t size() const noexcept { return points_; }
  /// Adds world points; a full voxel takes no more.
  void add(std::span<const Eigen::Vector3d> points);
  /// Drops voxels whose first point is farther than `radius` from `origin`.
  void remove_far(const Eigen::Vector3d& origin, double radius);
  /// The voxel holding `point`, or nullptr when it is empty.
  const Bucket* at(const Eigen::Vector3d& point) const { return at(voxel(point)); }
  /// The bucket of voxel `v`, or nullptr when it is empty.
  const Bucket* at(const Voxel& v) const {
    const int i = find(v);
    return i < 0 ? nullptr : &buckets_[static_cast<std::size_t>(i)];
  }
  /// The map voxel `point` falls in.
  Voxel voxel(const Eigen::Vector3d& point) const { return voxel_of(point, inv_size_); }
  /// Calls f(point) for every map point.
  template <class F>
  void for_each_point(F&& f) const {
    for (const Bucket& b : buckets_) {
      for (const Eigen::Vector3d& p : b.points) f(p);
    }
  }
  /// The nearest map point within sqrt(max_squared_distance), searched at most one voxel away,
  /// or none (voxel == nullptr).
  Neighbour nearest(const Eigen::Vector3d& query, double max_squared_distance) const;

 private:
  /// The bucket index of `v`, or -1.
  int find(const Voxel& v) const noexcept {
    const std::size_t mask = index_.size() - 1;
    for (std::size_t i = voxel_hash(v) >> shift_;; i = (i + 1) & mask) {
      const IndexSlot& slot = index_[i];
      if (slot.bucket < 0) return -1;
      if (slot.voxel == v) return slot.bucket;
    }
  }
  /// Rebuilds the index for the buckets, sized for at least `voxels` of them.
  void reindex(std::size_t voxels);

  double inv_size_;
  std::size_t max_points_;
  std::size_t points_ = 0;
  std::vector<Bucket> buckets_;
  std::vector<std::vector<Eigen::Vector3d>> spare_;  ///< emptied buckets' storage, reused
  /// An index slot holds its voxel and whether the bucket is full, so that a lookup and an
  /// insertion into a full voxel read the index only, not the bucket.
  struct IndexSlot {
    Voxel voxel = Voxel::Zero();
    int bucket = -1;  ///< -1: empty slot
    int full = 0;     ///< the bucket holds max_points_per_voxel points
  };
  std::vector<IndexSlot> index_;
  int shift_ = 58;                                   ///< 64 - log2(index slots)
};

}  // namespace fovea::odometry::detail
