#pragma once
// Private to fovea::sensor: the precomputed form of a Scene and the ray tracer shared by
// Scene::cast (objects posed lazily per ray) and Scene::moving_extent (objects posed once).

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "fovea/sensor/scene.hpp"

namespace fovea::sensor {

/// A rigid transform y = r x + t, cheaper to apply and compose than an Isometry3d. Left
/// uninitialised by default (the per-ray pose memo must not pay for zeroing); use identity().
struct Rigid {
  Eigen::Matrix3d r;
  Eigen::Vector3d t;

  static Rigid identity() { return {Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()}; }
  static Rigid from(const Pose& pose) { return {pose.linear(), pose.translation()}; }
  Pose pose() const {
    Pose p = Pose::Identity();
    p.linear() = r;
    p.translation() = t;
    return p;
  }
  Rigid inverse() const { return {r.transpose(), -(r.transpose() * t)}; }
  Rigid operator*(const Rigid& b) const { return {r * b.r, r * b.t + t}; }
};

struct CompiledPrimitive {
  Shape shape = Shape::box;
  /// From the object frame (the world frame for static objects) to the shape's own frame.
  Rigid local_from_object = Rigid::identity();
  /// rectangle (hx, hy, 0), box half extents, cylinder (r, r, half length), sphere (r, r, r)
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< bounding sphere, object frame
  double bound_radius = 0.0;                         ///< infinity for planes
  float reflectivity = 0.0f;
};

struct CompiledObject {
  std::int16_t id = 0;
  bool moving = false;
  bool animated = false;  ///< pose varies with time (own tracks or an animated ancestor)
  int parent = -1;
  int slot = -1;                       ///< index among the animated objects, -1 when static
  std::uint32_t first = 0, count = 0;  ///< range in Compiled::primitives
  /// Bounding sphere of the primitives in the object frame (the world frame when static).
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double bound_radius = 0.0;
  /// Animated objects: a world-frame sphere holding the object at every time.
  Eigen::Vector3d swept_centre = Eigen::Vector3d::Zero();
  double swept_radius = std::numeric_limits<double>::infinity();
  /// Static objects: their constant pose (their primitives are already baked into the world).
  Rigid world_from_object = Rigid::identity();
  const SceneObject* source = nullptr;
};

/// A node of the bounding-volume hierarchy over static primitives (world-frame boxes).
struct BvhNode {
  Eigen::Vector3d lo, hi;   ///< axis-aligned bounds, world frame
  std::uint32_t index = 0;  ///< leaf: first entry in Compiled::bvh_primitives; inner: right child
  std::uint32_t count = 0;  ///< leaf: number of primitives (> 0); inner: 0, left child = next
};

struct Scene::Compiled {
  std::vector<CompiledPrimitive> primitives;
  std::vector<int> primitive_object;  ///< object index of each primitive
  std::vector<CompiledObject> objects;
  std::vector<int> animated;  ///< object index per slot
  std::vector<BvhNode> bvh;   ///< static bounded primitives; empty when there are none
  std::vector<std::uint32_t> bvh_primitives;  ///< primitive indices in leaf order
  /// Static primitives tested for every ray: infinite planes and the ones so large (room walls)
  /// that boxing them would only slow the hierarchy down.
  std::vector<std::uint32_t> unbounded;
  double max_range_m = 0.0;

  /// Pose of an animated object given its parent's world pose (identity for roots).
  Rigid animated_pose(const CompiledObject& object, const Rigid& world_from_parent,
                      double time_s) const;
  /// world_from_object of every animated object at time_s, by slot.
  std::vector<Rigid> all_poses(double time_s) const;
};

struct TraceHit {
  double range_m = 0.0;
  double cos_incidence = 1.0;
  float reflectivity = 0.0f;
  int object = -1;  ///< index in Compiled::objects, -1: nothing within range
};

namespace detail {

constexpr double kMinHitDistance = 1e-9;

/// Whether a ray (unit direction) can meet the sphere (c, r) at a distance in (0, best).
inline bool may_hit_sphere(const Eigen::Vector3d& c, double r, const Eigen::Vector3d& o,
                           const Eigen::Vector3d& d, double best) noexcept {
  if (!std::isfinite(r)) return true;
  const Eigen::Vector3d oc = c - o;
  const double tca = oc.dot(d);
  if (tca + r < 0.0 || tca - r > best) return false;
  return oc.squaredNorm() - tca * tca <= r * r;
}

/// Intersects the ray (o, d) in a primitive's local frame; on a hit nearer than `best` updates
/// best and cos_incidence and returns true.
[[gnu::always_inline]] inline bool intersect(const CompiledPrimitive& p, const Eigen::Vector3d& o,
                                             const Eigen::Vector3d& d, double& best,
                                             double& cos_incidence) noexcept {
  constexpr double kParallel = 1e-12;
  switch (p.shape) {
    case Shape::plane:
    case Shape::rectangle: {
      if (std::abs(d.z()) < kParallel) return false;
      const double t = -o.z() / d.z();
      if (t <= kMinHitDistance || t >= best) return false;
      if (p.shape == Shape::rectangle) {
        if (std::abs(o.x() + t * d.x()) > p.half.x()) return false;
        if (std::abs(o.y() + t * d.y()) > p.half.y()) return false;
      }
      best = t;
      cos_incidence = std::abs(d.z());
      return true;
    }
    case Shape::box: {
      double t_enter = -std::numeric_limits<double>::infinity();
      double t_exit = std::numeric_limits<double>::infinity();
      int axis_enter = 0, axis_exit = 0;
      for (int a = 0; a < 3; ++a) {
        if (std::abs(d[a]) < kParallel) {
          if (std::abs(o[a]) > p.half[a]) return false;
          continue;
        }
        const double inv = 1.0 / d[a];
        double t0 = (-p.half[a] - o[a]) * inv;
        double t1 = (p.half[a] - o[a]) * inv;
        if (t0 > t1) std::swap(t0, t1);
        if (t0 > t_enter) {
          t_enter = t0;
          axis_enter = a;
        }
        if (t1 < t_exit) {
          t_exit = t1;
          axis_exit = a;
        }
      }
      if (t_exit < t_enter) return false;
      double t;
      int axis;
      if (t_enter > kMinHitDistance) {
        t = t_enter;
        axis = axis_enter;
      } else {
        t = t_exit;  // inside the box: its inner wall
        axis = axis_exit;
      }
      if (t <= kMinHitDistance || t >= best) return false;
      best = t;
      cos_incidence = std::abs(d[axis]);
      return true;
    }
    case Shape::cylinder: {
      const double r = p.half.x(), h = p.half.z();
      bool found = false;
      const double a = d.x() * d.x() + d.y() * d.y();
      if (a > kParallel) {
        const double b = o.x() * d.x() + o.y() * d.y();
        const double c = o.x() * o.x() + o.y() * o.y() - r * r;
        const double disc = b * b - a * c;
        if (disc >= 0.0) {
          const double s = std::sqrt(disc);
          for (const double t : {(-b - s) / a, (-b + s) / a}) {
            if (t <= kMinHitDistance || t >= best) continue;
            if (std::abs(o.z() + t * d.z()) > h) continue;
            best = t;
            cos_incidence = std::abs(d.x() * (o.x() + t * d.x()) + d.y() * (o.y() + t * d.y())) / r;
            found = true;
            break;
          }
        }
      }
      if (std::abs(d.z()) > kParallel) {
        for (const double zc : {-h, h}) {
          const double t = (zc - o.z()) / d.z();
          if (t <= kMinHitDistance || t >= best) continue;
          const double x = o.x() + t * d.x(), y = o.y() + t * d.y();
          if (x * x + y * y > r * r) continue;
          best = t;
          cos_incidence = std::abs(d.z());
          found = true;
        }
      }
      return found;
    }
    case Shape::sphere: {
      const double r = p.half.x();
      const double b = o.dot(d);
      const double c = o.squaredNorm() - r * r;
      const double disc = b * b - c;
      if (disc < 0.0) return false;
      const double s = std::sqrt(disc);
      double t = -b - s;
      if (t <= kMinHitDistance) t = -b + s;
      if (t <= kMinHitDistance || t >= best) return false;
      best = t;
      cos_incidence = std::abs(d.dot(o + t * d)) / r;
      return true;
    }
  }
  return false;
}

}  // namespace detail

namespace detail {

/// Tests primitive p (its frame given relative to the ray's frame) and updates best.
[[gnu::always_inline]] inline bool test_primitive(const CompiledPrimitive& p,
                                                  const Eigen::Vector3d& o,
                                                  const Eigen::Vector3d& d, double& best,
                                                  double& cos_incidence) noexcept {
  const Rigid& f = p.local_from_object;
  if (p.shape == Shape::rectangle || p.shape == Shape::plane) {
    // Only the local z row decides whether the plane is ahead and nearer: most are not.
    const double z = f.r.row(2).dot(o) + f.t.z();
    const double dz = f.r.row(2).dot(d);
    // t = -z / dz must lie in (0, best): decided without dividing (most planes fail).
    if (z * dz >= 0.0 || std::abs(z) >= best * std::abs(dz)) return false;
    const double t = -z / dz;
    if (t <= kMinHitDistance) return false;
    if (p.shape == Shape::rectangle) {
      const Eigen::Vector3d at = o + t * d;
      if (std::abs(f.r.row(0).dot(at) + f.t.x()) > p.half.x()) return false;
      if (std::abs(f.r.row(1).dot(at) + f.t.y()) > p.half.y()) return false;
    }
    best = t;
    cos_incidence = std::abs(dz);
    return true;
  }
  const Eigen::Vector3d lo = f.r * o + f.t;
  const Eigen::Vector3d ld = f.r * d;
  return intersect(p, lo, ld, best, cos_incidence);
}

/// Entry distance of the ray into the box, or infinity when it misses or enters beyond best.
inline double enter_box(const BvhNode& n, const Eigen::Vector3d& o, const Eigen::Vector3d& inv,
                        double best) noexcept {
  const Eigen::Array3d t0 = (n.lo - o).array() * inv.array();
  const Eigen::Array3d t1 = (n.hi - o).array() * inv.array();
  const double t_enter = std::max(t0.min(t1).maxCoeff(), 0.0);
  const double t_exit = std::min(t0.max(t1).minCoeff(), best);
  return t_enter <= t_exit ? t_enter : std::numeric_limits<double>::infinity();
}

}  // namespace detail

/// Nearest hit of the world-frame ray (o, d), d unit, within c.max_range_m. `pose_of(object
/// index)` returns the world_from_object Rigid of an animated object; it is only called for
/// objects whose swept sphere the ray meets.
template <class PoseOf>
TraceHit trace(const Scene::Compiled& c, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
               PoseOf&& pose_of) {
  TraceHit hit;
  double best = c.max_range_m;
  double cos_incidence = 1.0;
  int hit_primitive = -1;

  // Static primitives: the hierarchy, nearer child first.
  if (!c.bvh.empty()) {
    Eigen::Vector3d inv;
    for (int a = 0; a < 3; ++a) {
      // A tiny stand-in for 0 keeps the slab products finite (no 0 * inf).
      const double da = std::abs(d[a]) < 1e-30 ? std::copysign(1e-30, d[a]) : d[a];
      inv[a] = 1.0 / da;
    }
    std::array<std::uint32_t, 64> stack;
    int top = 0;
    if (detail::enter_box(c.bvh[0], o, inv, best) < std::numeric_limits<double>::infinity()) {
      stack[top++] = 0;
    }
    while (top > 0) {
      const BvhNode& n = c.bvh[stack[--top]];
      if (n.count > 0) {
        for (std::uint32_t k = n.index; k < n.index + n.count; ++k) {
          const std::uint32_t pi = c.bvh_primitives[k];
          if (detail::test_primitive(c.primitives[pi], o, d, best, cos_incidence)) {
            hit_primitive = static_cast<int>(pi);
          }
        }
        continue;
      }
      const std::uint32_t left = static_cast<std::uint32_t>(&n - c.bvh.data()) + 1, right = n.index;
      const double t_left = detail::enter_box(c.bvh[left], o, inv, best);
      const double t_right = detail::enter_box(c.bvh[right], o, inv, best);
      constexpr double kMiss = std::numeric_limits<double>::infinity();
      if (t_left <= t_right) {
        if (t_right < kMiss) stack[top++] = right;
        if (t_left < kMiss) stack[top++] = left;
      } else {
        if (t_left < kMiss) stack[top++] = left;
        if (t_right < kMiss) stack[top++] = right;
      }
    }
  }
  for (const std::uint32_t pi : c.unbounded) {
    if (detail::test_primitive(c.primitives[pi], o, d, best, cos_incidence)) {
      hit_primitive = static_cast<int>(pi);
    }
  }

  // Animated objects: swept sphere, then pose, then the object's own spheres.
  for (const int i : c.animated) {
    const CompiledObject& obj = c.objects[static_cast<std::size_t>(i)];
    if (!detail::may_hit_sphere(obj.swept_centre, obj.swept_radius, o, d, best)) continue;
    const Rigid& w = pose_of(i);
    const Eigen::Vector3d oo = w.r.transpose() * (o - w.t);
    const Eigen::Vector3d dd = w.r.transpose() * d;
    if (obj.count > 1 && !detail::may_hit_sphere(obj.centre, obj.bound_radius, oo, dd, best)) {
      continue;
    }
    for (std::uint32_t k = obj.first; k < obj.first + obj.count; ++k) {
      const CompiledPrimitive& p = c.primitives[k];
      if (!detail::may_hit_sphere(p.centre, p.bound_radius, oo, dd, best)) continue;
      if (detail::test_primitive(p, oo, dd, best, cos_incidence)) {
        hit_primitive = static_cast<int>(k);
      }
    }
  }

  if (hit_primitive >= 0) {
    hit.object = c.primitive_object[static_cast<std::size_t>(hit_primitive)];
    hit.reflectivity = c.primitives[static_cast<std::size_t>(hit_primitive)].reflectivity;
    hit.range_m = best;
    hit.cos_incidence = cos_incidence;
  }
  return hit;
}

/// Poses animated objects on first use, for one ray at one time (no allocation).
class LazyPoses {
 public:
  LazyPoses(const Scene::Compiled& c, double time_s) : c_(c), time_s_(time_s) {}
  const Rigid& operator()(int object_index) {
    const CompiledObject& obj = c_.objects[static_cast<std::size_t>(object_index)];
    const auto slot = static_cast<std::size_t>(obj.slot);
    if (!done_[slot]) {
      Rigid parent = Rigid::identity();
      if (obj.parent >= 0) {
        const CompiledObject& p = c_.objects[static_cast<std::size_t>(obj.parent)];
        parent = p.animated ? (*this)(obj.parent) : p.world_from_object;
      }
      poses_[slot] = c_.animated_pose(obj, parent, time_s_);
      done_[slot] = true;
    }
    return poses_[slot];
  }

 private:
  const Scene::Compiled& c_;
  double time_s_;
  std::array<Rigid, Scene::kMaxAnimatedObjects> poses_;
  std::array<bool, Scene::kMaxAnimatedObjects> done_{};
};

/// Poses computed beforehand (Compiled::all_poses), by slot.
class FixedPoses {
 public:
  FixedPoses(const Scene::Compiled& c, const std::vector<Rigid>& poses) : c_(c), poses_(poses) {}
  const Rigid& operator()(int object_index) const {
    return poses_[static_cast<std::size_t>(
        c_.objects[static_cast<std::size_t>(object_index)].slot)];
  }

 private:
  const Scene::Compiled& c_;
  const std::vector<Rigid>& poses_;
};

}  // namespace fovea::sensor
