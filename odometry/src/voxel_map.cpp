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

// Slots for `count` entries at most half full: at least 64, a power of two.
int table_bits(std::size_t count) {
  int bits = 6;
  while ((std::size_t{1} << bits) < 2 * count + 1) ++bits;
  return bits;
}

}  // namespace

void VoxelSet::clear(std::size_t capacity) {
  // A block holds a few to a few tens of a frame's voxels (a surface crossing it).
  const int bits = table_bits(capacity / 8);
  slots_.assign(std::size_t{1} << bits, Slot{});
  shift_ = 64 - bits;
  count_ = 0;
  blocks_ = 0;
  last_ = nullptr;
}

VoxelSet::Slot& VoxelSet::slot(const Voxel& block) {
  if (2 * (blocks_ + 1) > slots_.size()) grow();
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = voxel_hash(block) >> shift_;; i = (i + 1) & mask) {
    Slot& s = slots_[i];
    if (s.mask != 0 && s.block == block) return s;
    if (s.mask == 0) {
      s.block = block;
      ++blocks_;
      return s;
    }
  }
}

void VoxelSet::grow() {
  std::vector<Slot> old = std::move(slots_);
  const int bits = table_bits(2 * old.size());
  slots_.assign(std::size_t{1} << bits, Slot{});
  shift_ = 64 - bits;
  const std::size_t mask = slots_.size() - 1;
  for (const Slot& s : old) {
    if (s.mask == 0) continue;
    std::size_t i = voxel_hash(s.block) >> shift_;
    while (slots_[i].mask != 0) i = (i + 1) & mask;
    slots_[i] = s;
  }
  last_ = nullptr;
}

const Eigen::Vector3d& Bucket::fit_plane(double min_extent_m) const {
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

VoxelMap::VoxelMap(double voxel_size, int max_points_per_voxel)
    : inv_size_(1.0 / voxel_size), max_points_(static_cast<std::size_t>(max_points_per_voxel)) {
  reindex(0);
}

void VoxelMap::clear(double voxel_size) {
  inv_size_ = 1.0 / voxel_size;
  for (Bucket& b : buckets_) spare_.push_back(std::move(b.points));
  buckets_.clear();
  points_ = 0;
  reindex(0);
}

void VoxelMap::reindex(std::size_t voxels) {
  const int bits = table_bits(voxels);
  index_.assign(std::size_t{1} << bits, IndexSlot{});
  shift_ = 64 - bits;
  const std::size_t mask = index_.size() - 1;
  for (std::size_t b = 0; b < buckets_.size(); ++b) {
    const Bucket& bucket = buckets_[b];
    std::size_t i = voxel_hash(bucket.voxel) >> shift_;
    while (index_[i].bucket >= 0) i = (i + 1) & mask;
    index_[i] = IndexSlot{bucket.voxel, static_cast<int>(b),
                          bucket.points.size() >= max_points_ ? 1 : 0};
  }
}

void VoxelMap::add(std::span<const Eigen::Vector3d> points) {
  // Points in scan order mostly fall in the voxel of the one before: that one skips the index.
  Voxel last(std::numeric_limits<int>::min(), 0, 0);
  std::size_t last_slot = 0;
  bool have_last = false;
  for (const Eigen::Vector3d& p : points) {
    const Voxel v = voxel_of(p, inv_size_);
    if (!have_last || v != last) {
      std::size_t i = voxel_hash(v) >> shift_;
      const std::size_t mask = index_.size() - 1;
      for (; index_[i].bucket >= 0; i = (i + 1) & mask) {
        if (index_[i].voxel == v) break;
      }
      if (index_[i].bucket < 0) {
        // A new voxel: a bucket (with reused storage when there is some) and its slot.
        Bucket& fresh = buckets_.emplace_back();
        fresh.voxel = v;
        if (!spare_.empty()) {
          fresh.points = std::move(spare_.back());
          spare_.pop_back();
          fresh.points.clear();
        }
        fresh.points.reserve(max_points_);
        if (2 * buckets_.size() > index_.size()) {
          reindex(buckets_.size());
          i = voxel_hash(v) >> shift_;
          // Rebuilt: the new bucket's slot is found again.
          while (index_[i].voxel != v) i = (i + 1) & (index_.size() - 1);
        } else {
          index_[i] = IndexSlot{v, static_cast<int>(buckets_.size() - 1), 0};
        }
      }
      last = v;
      last_slot = i;
      have_last = true;
    }
    IndexSlot& slot = index_[last_slot];
    if (slot.full) continue;
    Bucket& bucket = buckets_[static_cast<std::size_t>(slot.bucket)];
    bucket.points.push_back(p);
    bucket.normal_ready = false;
    ++points_;
    if (bucket.points.size() >= max_points_) slot.full = 1;
  }
}

void VoxelMap::remove_far(const Eigen::Vector3d& origin, double radius) {
  const double r2 = radius * radius;
  std::size_t kept = 0;
  for (std::size_t b = 0; b < buckets_.size(); ++b) {
    Bucket& bucket = buckets_[b];
    if (bucket.points.empty() || (bucket.points.front() - origin).squaredNorm() > r2) {
      points_ -= bucket.points.size();
      spare_.push_back(std::move(bucket.points));
      continue;
    }
    if (kept != b) buckets_[kept] = std::move(bucket);
    ++kept;
  }
  if (kept == buckets_.size()) return;
  buckets_.resize(kept);
  reindex(kept);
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
        const int b = find(Voxel(x, y, z));
        if (b < 0) continue;
        const Bucket& bucket = buckets_[static_cast<std::size_t>(b)];
        for (const Eigen::Vector3d& p : bucket.points) {
          const double d2 = (p - query).squaredNorm();
          if (d2 < best.squared_distance) {
            best.squared_distance = d2;
            best.point = p;
            best.voxel = &bucket;
          }
        }
      }
    }
  }
  return best;
}

}  // namespace fovea::odometry::detail
