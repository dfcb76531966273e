// Scene: keyframe tracks, primitives, validation, precomputation and ray casting.

#include "fovea/sensor/scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Geometry>

#include "fovea/core/errors.hpp"
#include "scene_internal.hpp"

namespace fovea::sensor {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

void require_increasing_times(const std::string& field, std::size_t i, double time_s,
                              double previous_s) {
  const std::string key = field + ".keys[" + std::to_string(i) + "].time_s";
  if (!std::isfinite(time_s)) throw ConfigError(key, "must be finite");
  if (i > 0 && !(time_s > previous_s)) {
    throw ConfigError(key, std::to_string(time_s) + " must be greater than the previous key's " +
                               std::to_string(previous_s) + " (keys strictly increasing)");
  }
}

/// Position of `time_s` among sorted key times: index of the first key after it.
template <class Keys>
std::size_t key_after(const Keys& keys, double time_s) {
  return static_cast<std::size_t>(
      std::upper_bound(keys.begin(), keys.end(), time_s,
                       [](double t, const auto& k) { return t < k.time_s; }) -
      keys.begin());
}

std::string object_field(std::size_t i) { return "scene.objects[" + std::to_string(i) + "]"; }

void validate_primitive(const std::string& field, const Primitive& p) {
  require_in_range(field + ".reflectivity", p.reflectivity, 0.0, 1.0);
  if (!is_valid_pose(p.object_from_primitive)) {
    throw ConfigError(field + ".object_from_primitive", "must be a finite rigid transform");
  }
  constexpr double kMaxSize = 1000.0;
  switch (p.shape) {
    case Shape::plane:
      break;
    case Shape::rectangle:
      require_in_half_open(field + ".half_extents_m.x", p.half_extents_m.x(), 0.0, kMaxSize);
      require_in_half_open(field + ".half_extents_m.y", p.half_extents_m.y(), 0.0, kMaxSize);
      break;
    case Shape::box:
      require_in_half_open(field + ".half_extents_m.x", p.half_extents_m.x(), 0.0, kMaxSize);
      require_in_half_open(field + ".half_extents_m.y", p.half_extents_m.y(), 0.0, kMaxSize);
      require_in_half_open(field + ".half_extents_m.z", p.half_extents_m.z(), 0.0, kMaxSize);
      break;
    case Shape::cylinder:
      require_in_half_open(field + ".radius_m", p.radius_m, 0.0, kMaxSize);
      require_in_half_open(field + ".half_length_m", p.half_length_m, 0.0, kMaxSize);
      break;
    case Shape::sphere:
      require_in_half_open(field + ".radius_m", p.radius_m, 0.0, kMaxSize);
      break;
    default:
      throw ConfigError(field + ".shape", "unknown shape");
  }
}

bool has_time_varying_pose(const SceneObject& o) {
  return !o.motion.is_constant() || !o.joint_angle_rad.is_constant();
}

Rigid joint_rotation(const SceneObject& o, double time_s) {
  Rigid r = Rigid::identity();
  if (!o.joint_angle_rad.empty()) {
    r.r = Eigen::AngleAxisd(o.joint_angle_rad.at(time_s), o.joint_axis).toRotationMatrix();
  }
  return r;
}

/// Local extent vector used by the tracer: see CompiledPrimitive::half.
Eigen::Vector3d compiled_half(const Primitive& p) {
  switch (p.shape) {
    case Shape::rectangle:
      return {p.half_extents_m.x(), p.half_extents_m.y(), 0.0};
    case Shape::box:
      return p.half_extents_m;
    case Shape::cylinder:
      return {p.radius_m, p.radius_m, p.half_length_m};
    case Shape::sphere:
      return Eigen::Vector3d::Constant(p.radius_m);
    case Shape::plane:
      break;
  }
  return Eigen::Vector3d::Zero();
}

double bounding_radius(const Primitive& p) {
  switch (p.shape) {
    case Shape::plane:
      return kInfinity;
    case Shape::rectangle:
      return p.half_extents_m.head<2>().norm();
    case Shape::box:
      return p.half_extents_m.norm();
    case Shape::cylinder:
      return std::hypot(p.radius_m, p.half_length_m);
    case Shape::sphere:
      return p.radius_m;
  }
  return kInfinity;
}

struct Ball {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

/// Smallest-box-centred ball holding every ball of the list (not minimal, but tight enough).
Ball enclosing(const std::vector<Ball>& balls) {
  Eigen::AlignedBox3d box;
  for (const Ball& b : balls) {
    if (!std::isfinite(b.radius)) return {Eigen::Vector3d::Zero(), kInfinity};
    box.extend(b.centre - Eigen::Vector3d::Constant(b.radius));
    box.extend(b.centre + Eigen::Vector3d::Constant(b.radius));
  }
  Ball out;
  out.centre = box.center();
  for (const Ball& b : balls)
    out.radius = std::max(out.radius, (b.centre - out.centre).norm() + b.radius);
  return out;
}

/// Ball holding the translations of every key of a track (held and interpolated translations
/// stay in their convex hull).
Ball key_translation_ball(const PoseTrack& track) {
  std::vector<Ball> points;
  for (const PoseKey& k : track.keys()) points.push_back({k.pose.translation(), 0.0});
  if (points.empty()) return {};
  return enclosing(points);
}

double max_key_translation(const PoseTrack& track) {
  double m = 0.0;
  for (const PoseKey& k : track.keys()) m = std::max(m, k.pose.translation().norm());
  return m;
}

struct BvhItem {
  Eigen::AlignedBox3d box;
  std::uint32_t primitive = 0;
};

/// World-frame axis-aligned bounds of a static, bounded primitive.
Eigen::AlignedBox3d world_bounds(const CompiledPrimitive& p) {
  const Rigid world_from_local = p.local_from_object.inverse();
  const Eigen::Vector3d half = world_from_local.r.cwiseAbs() * p.half;
  return {world_from_local.t - half, world_from_local.t + half};
}

/// Builds the subtree over items[begin, end) (median split on the longest axis of the
/// centroids); returns its node index.
std::uint32_t build_bvh(std::vector<BvhItem>& items, std::size_t begin, std::size_t end,
                        Scene::Compiled& c) {
  const auto node = static_cast<std::uint32_t>(c.bvh.size());
  c.bvh.emplace_back();
  Eigen::AlignedBox3d bounds, centroids;
  for (std::size_t i = begin; i < end; ++i) {
    bounds.extend(items[i].box);
    centroids.extend(items[i].box.center());
  }
  c.bvh[node].lo = bounds.min();
  c.bvh[node].hi = bounds.max();
  constexpr std::size_t kLeafSize = 2;
  if (end - begin <= kLeafSize) {
    c.bvh[node].index = static_cast<std::uint32_t>(c.bvh_primitives.size());
    c.bvh[node].count = static_cast<std::uint32_t>(end - begin);
    for (std::size_t i = begin; i < end; ++i) c.bvh_primitives.push_back(items[i].primitive);
    return node;
  }
  Eigen::Index axis = 0;
  centroids.sizes().maxCoeff(&axis);
  const std::size_t mid = (begin + end) / 2;
  std::nth_element(items.begin() + static_cast<std::ptrdiff_t>(begin),
                   items.begin() + static_cast<std::ptrdiff_t>(mid),
                   items.begin() + static_cast<std::ptrdiff_t>(end),
                   [axis](const BvhItem& a, const BvhItem& b) {
                     return a.box.center()[axis] < b.box.center()[axis];
                   });
  build_bvh(items, begin, mid, c);  // the left child is node + 1
  const std::uint32_t right = build_bvh(items, mid, end, c);
  c.bvh[node].index = right;
  c.bvh[node].count = 0;
  return node;
}

}  // namespace

// ---------------------------------------------------------------------------------- tracks

PoseTrack::PoseTrack(std::vector<PoseKey> keys, const std::string& field) : keys_(std::move(keys)) {
  for (std::size_t i = 0; i < keys_.size(); ++i) {
    require_increasing_times(field, i, keys_[i].time_s, i > 0 ? keys_[i - 1].time_s : 0.0);
    if (!is_valid_pose(keys_[i].pose)) {
      throw ConfigError(field + ".keys[" + std::to_string(i) + "].pose",
                        "must be a finite rigid transform (orthonormal rotation)");
    }
    Eigen::Quaterniond q(keys_[i].pose.linear());
    q.normalize();
    compiled_.push_back(
        {keys_[i].time_s, q, keys_[i].pose.translation(), Eigen::Vector3d::UnitZ(), 0.0});
  }
  // Slerp(a, b, s) = a * (a^-1 b)^s: precompute the relative rotation's axis and angle per
  // segment (shortest arc), leaving one sincos per evaluation.
  for (std::size_t i = 0; i + 1 < compiled_.size(); ++i) {
    Eigen::Quaterniond relative = compiled_[i].rotation.conjugate() * compiled_[i + 1].rotation;
    if (relative.w() < 0.0) relative.coeffs() = -relative.coeffs();
    const Eigen::AngleAxisd aa(relative.normalized());
    compiled_[i].axis = aa.axis();
    compiled_[i].angle = aa.angle();
  }
  for (std::size_t i = 1; i < keys_.size(); ++i) {
    if (keys_[i].pose.matrix() != keys_[0].pose.matrix()) constant_ = false;
  }
}

Pose PoseTrack::at(double time_s) const noexcept {
  Pose out = Pose::Identity();
  if (compiled_.empty()) return out;
  const std::size_t after = key_after(compiled_, time_s);
  if (after == 0) return keys_.front().pose;
  if (after == compiled_.size()) return keys_.back().pose;
  const Key& a = compiled_[after - 1];
  const Key& b = compiled_[after];
  const double s = (time_s - a.time_s) / (b.time_s - a.time_s);
  const Eigen::Quaterniond q =
      a.angle > 0.0 ? a.rotation * Eigen::Quaterniond(Eigen::AngleAxisd(s * a.angle, a.axis))
                    : a.rotation;
  out.linear() = q.toRotationMatrix();
  out.translation() = (1.0 - s) * a.translation + s * b.translation;
  return out;
}

ScalarTrack::ScalarTrack(std::vector<ScalarKey> keys, const std::string& field)
    : keys_(std::move(keys)) {
  for (std::size_t i = 0; i < keys_.size(); ++i) {
    require_increasing_times(field, i, keys_[i].time_s, i > 0 ? keys_[i - 1].time_s : 0.0);
    if (!std::isfinite(keys_[i].value)) {
      throw ConfigError(field + ".keys[" + std::to_string(i) + "].value", "must be finite");
    }
    if (keys_[i].value != keys_[0].value) constant_ = false;
  }
}

double ScalarTrack::at(double time_s) const noexcept {
  if (keys_.empty()) return 0.0;
  const std::size_t after = key_after(keys_, time_s);
  if (after == 0) return keys_.front().value;
  if (after == keys_.size()) return keys_.back().value;
  const ScalarKey& a = keys_[after - 1];
  const ScalarKey& b = keys_[after];
  const double s = (time_s - a.time_s) / (b.time_s - a.time_s);
  return (1.0 - s) * a.value + s * b.value;
}

// ------------------------------------------------------------------------------ primitives

const char* to_string(Shape shape) noexcept {
  switch (shape) {
    case Shape::plane:
      return "plane";
    case Shape::rectangle:
      return "rectangle";
    case Shape::box:
      return "box";
    case Shape::cylinder:
      return "cylinder";
    case Shape::sphere:
      return "sphere";
  }
  return "unknown";
}

Primitive Primitive::plane(const Eigen::Vector3d& point_m, const Eigen::Vector3d& normal,
                           float reflectivity) {
  if (!normal.allFinite() || normal.norm() == 0.0) {
    throw ConfigError("primitive.normal", "must be finite and non-zero");
  }
  Primitive p;
  p.shape = Shape::plane;
  p.object_from_primitive = Pose::Identity();
  p.object_from_primitive.linear() =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), normal).toRotationMatrix();
  p.object_from_primitive.translation() = point_m;
  p.reflectivity = reflectivity;
  return p;
}

Primitive Primitive::rectangle(const Pose& object_from_rectangle,
                               const Eigen::Vector2d& half_extents_m, float reflectivity) {
  Primitive p;
  p.shape = Shape::rectangle;
  p.object_from_primitive = object_from_rectangle;
  p.half_extents_m = {half_extents_m.x(), half_extents_m.y(), 0.0};
  p.reflectivity = reflectivity;
  return p;
}

Primitive Primitive::box(const Pose& object_from_box, const Eigen::Vector3d& half_extents_m,
                         float reflectivity) {
  Primitive p;
  p.shape = Shape::box;
  p.object_from_primitive = object_from_box;
  p.half_extents_m = half_extents_m;
  p.reflectivity = reflectivity;
  return p;
}

Primitive Primitive::aligned_box(const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m,
                                 float reflectivity) {
  Pose pose = Pose::Identity();
  pose.translation() = 0.5 * (min_m + max_m);
  return box(pose, 0.5 * (max_m - min_m), reflectivity);
}

Primitive Primitive::cylinder(const Pose& object_from_cylinder, double radius_m,
                              double half_length_m, float reflectivity) {
  Primitive p;
  p.shape = Shape::cylinder;
  p.object_from_primitive = object_from_cylinder;
  p.radius_m = radius_m;
  p.half_length_m = half_length_m;
  p.reflectivity = reflectivity;
  return p;
}

Primitive Primitive::cylinder_between(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m,
                                      double radius_m, float reflectivity) {
  const Eigen::Vector3d axis = to_m - from_m;
  if (!axis.allFinite() || axis.norm() == 0.0) {
    throw ConfigError("primitive.axis", "the cylinder's end points must be finite and distinct");
  }
  Pose pose = Pose::Identity();
  pose.linear() =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis).toRotationMatrix();
  pose.translation() = 0.5 * (from_m + to_m);
  return cylinder(pose, radius_m, 0.5 * axis.norm(), reflectivity);
}

Primitive Primitive::sphere(const Eigen::Vector3d& centre_m, double radius_m, float reflectivity) {
  Primitive p;
  p.shape = Shape::sphere;
  p.object_from_primitive = Pose::Identity();
  p.object_from_primitive.translation() = centre_m;
  p.radius_m = radius_m;
  p.reflectivity = reflectivity;
  return p;
}

// ------------------------------------------------------------------------------ definition

void SceneDefinition::validate() const {
  require_in_range("scene.frames", frames, 1.0, 1e7);
  require_in_half_open("scene.frame_rate_hz", frame_rate_hz, 0.0, 1000.0);
  require_in_half_open("scene.fov_h_deg", fov_h_deg, 0.0, 180.0);
  if (!std::isfinite(fov_v_deg) || fov_v_deg <= 0.0 || fov_v_deg >= 180.0) {
    throw ConfigError("scene.fov_v_deg",
                      std::to_string(fov_v_deg) + " is outside the allowed range (0, 180)");
  }
  require_in_half_open("scene.max_range_m", max_range_m, 0.0, 1000.0);
  if (objects.empty()) throw ConfigError("scene.objects", "a scene needs at least one object");
  std::vector<bool> animated(objects.size(), false);
  int animated_count = 0;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const SceneObject& o = objects[i];
    const std::string field = object_field(i);
    require_in_range(field + ".id", o.id, 0.0, 32767.0);
    if (o.primitives.empty()) throw ConfigError(field + ".primitives", "must not be empty");
    for (std::size_t k = 0; k < o.primitives.size(); ++k) {
      validate_primitive(field + ".primitives[" + std::to_string(k) + "]", o.primitives[k]);
    }
    if (o.parent < -1 || o.parent >= static_cast<int>(i)) {
      throw ConfigError(field + ".parent", std::to_string(o.parent) +
                                               " must be -1 (the world) or the index of an "
                                               "earlier object, [-1, " +
                                               std::to_string(static_cast<int>(i) - 1) + "]");
    }
    if (!o.joint_angle_rad.empty() &&
        (!o.joint_axis.allFinite() || std::abs(o.joint_axis.norm() - 1.0) > 1e-6)) {
      throw ConfigError(field + ".joint_axis", "must be a unit vector");
    }
    animated[i] = has_time_varying_pose(o) || (o.parent >= 0 && animated[o.parent]);
    if (animated[i]) ++animated_count;
  }
  if (animated_count > Scene::kMaxAnimatedObjects) {
    throw ConfigError("scene.objects", std::to_string(animated_count) +
                                           " objects have a time-varying pose; at most " +
                                           std::to_string(Scene::kMaxAnimatedObjects));
  }
}

// ---------------------------------------------------------------------------------- scene

Rigid Scene::Compiled::animated_pose(const CompiledObject& object, const Rigid& world_from_parent,
                                     double time_s) const {
  const SceneObject& src = *object.source;
  return world_from_parent * Rigid::from(src.motion.at(time_s)) * joint_rotation(src, time_s);
}

std::vector<Rigid> Scene::Compiled::all_poses(double time_s) const {
  std::vector<Rigid> poses(animated.size(), Rigid::identity());
  for (std::size_t slot = 0; slot < animated.size(); ++slot) {
    const CompiledObject& obj = objects[static_cast<std::size_t>(animated[slot])];
    Rigid parent = Rigid::identity();
    if (obj.parent >= 0) {
      const CompiledObject& p = objects[static_cast<std::size_t>(obj.parent)];
      parent = p.animated ? poses[static_cast<std::size_t>(p.slot)] : p.world_from_object;
    }
    poses[slot] = animated_pose(obj, parent, time_s);
  }
  return poses;
}

Scene::Scene(SceneDefinition definition) : definition_(std::move(definition)) {
  definition_.validate();
  info_.name = definition_.name;
  info_.description = definition_.description;
  info_.frames = definition_.frames;
  info_.frame_rate_hz = definition_.frame_rate_hz;
  info_.fov_h_deg = definition_.fov_h_deg;
  info_.fov_v_deg = definition_.fov_v_deg;
  info_.max_range_m = definition_.max_range_m;
  info_.has_truth = true;
  info_.camera_moving = !definition_.sensor.is_constant();

  auto c = std::make_unique<Compiled>();
  c->max_range_m = definition_.max_range_m;
  std::vector<Ball> origin_ball(definition_.objects.size());
  for (std::size_t i = 0; i < definition_.objects.size(); ++i) {
    const SceneObject& src = definition_.objects[i];
    CompiledObject obj;
    obj.id = src.id;
    obj.moving = src.moving;
    obj.parent = src.parent;
    obj.source = &src;
    const CompiledObject* parent = src.parent >= 0 ? &c->objects[src.parent] : nullptr;
    obj.animated = has_time_varying_pose(src) || (parent != nullptr && parent->animated);
    if (obj.animated) {
      obj.slot = static_cast<int>(c->animated.size());
      c->animated.push_back(static_cast<int>(i));
    } else {
      const Rigid world_from_parent = parent ? parent->world_from_object : Rigid::identity();
      obj.world_from_object =
          world_from_parent * Rigid::from(src.motion.at(0.0)) * joint_rotation(src, 0.0);
    }
    // Static objects are baked into the world frame: their rays need no transform.
    const Rigid frame = obj.animated ? Rigid::identity() : obj.world_from_object;
    obj.first = static_cast<std::uint32_t>(c->primitives.size());
    std::vector<Ball> balls;
    for (const Primitive& p : src.primitives) {
      const Rigid frame_from_local = frame * Rigid::from(p.object_from_primitive);
      CompiledPrimitive cp;
      cp.shape = p.shape;
      cp.local_from_object = frame_from_local.inverse();
      cp.half = compiled_half(p);
      cp.centre = frame_from_local.t;
      cp.bound_radius = bounding_radius(p);
      cp.reflectivity = p.reflectivity;
      balls.push_back({cp.centre, cp.bound_radius});
      c->primitives.push_back(cp);
      c->primitive_object.push_back(static_cast<int>(i));
    }
    obj.count = static_cast<std::uint32_t>(src.primitives.size());
    const Ball bound = enclosing(balls);
    obj.centre = bound.centre;
    obj.bound_radius = bound.radius;

    // Where the object's origin can be at any time, then the sphere its geometry sweeps.
    if (!obj.animated) {
      origin_ball[i] = {obj.world_from_object.t, 0.0};
    } else {
      if (parent == nullptr || !parent->animated) {
        const Rigid world_from_parent = parent ? parent->world_from_object : Rigid::identity();
        const Ball keys = key_translation_ball(src.motion);
        origin_ball[i] = {world_from_parent.r * keys.centre + world_from_parent.t, keys.radius};
      } else {
        const Ball& pb = origin_ball[static_cast<std::size_t>(src.parent)];
        origin_ball[i] = {pb.centre, pb.radius + max_key_translation(src.motion)};
      }
      obj.swept_centre = origin_ball[i].centre;
      obj.swept_radius = origin_ball[i].radius + obj.centre.norm() + obj.bound_radius;
    }
    c->objects.push_back(obj);
  }

  // Static primitives: planes and anything spanning over a third of the scene (walls, floor)
  // are tested linearly, the rest goes into the hierarchy.
  std::vector<BvhItem> items;
  Eigen::AlignedBox3d all;
  for (const CompiledObject& obj : c->objects) {
    if (obj.animated) continue;
    for (std::uint32_t k = obj.first; k < obj.first + obj.count; ++k) {
      if (c->primitives[k].shape == Shape::plane) {
        c->unbounded.push_back(k);
      } else {
        items.push_back({world_bounds(c->primitives[k]), k});
        all.extend(items.back().box);
      }
    }
  }
  const double large = all.isEmpty() ? 0.0 : all.diagonal().norm() / 3.0;
  std::vector<BvhItem> bounded;
  for (const BvhItem& item : items) {
    if (item.box.diagonal().norm() > large) {
      c->unbounded.push_back(item.primitive);
    } else {
      bounded.push_back(item);
    }
  }
  if (!bounded.empty()) build_bvh(bounded, 0, bounded.size(), *c);
  compiled_ = std::move(c);
}

Scene::~Scene() = default;

WorldHit Scene::cast(double time_s, std::uint32_t /*frame*/, double azimuth_rad,
                     double elevation_rad) const {
  return cast_from(sensor_pose(time_s), time_s, azimuth_rad, elevation_rad);
}

WorldHit Scene::cast_from(const Pose& world_from_sensor, double time_s, double azimuth_rad,
                          double elevation_rad) const noexcept {
  const Eigen::Vector3d origin = world_from_sensor.translation();
  const Eigen::Vector3d direction =
      world_from_sensor.linear() * ray_direction(azimuth_rad, elevation_rad);
  LazyPoses poses(*compiled_, time_s);
  const TraceHit t = trace(*compiled_, origin, direction, poses);
  WorldHit hit;
  hit.has_truth = true;
  if (t.object < 0) return hit;
  const CompiledObject& obj = compiled_->objects[static_cast<std::size_t>(t.object)];
  hit.hit = true;
  hit.range_m = t.range_m;
  hit.reflectivity = t.reflectivity;
  hit.cos_incidence = std::min(1.0, t.cos_incidence);
  hit.object = obj.id;
  hit.moving = obj.moving;
  return hit;
}

Pose Scene::sensor_pose(double time_s) const noexcept {
  if (definition_.mount_vibration.keys().empty()) return definition_.sensor.at(time_s);
  return definition_.sensor.at(time_s) * definition_.mount_vibration.at(time_s);
}

std::optional<Pose> Scene::true_pose(double time_s, std::uint32_t /*frame*/) const {
  return sensor_pose(time_s);
}

std::optional<Pose> Scene::reported_pose(double time_s, std::uint32_t /*frame*/) const {
  return definition_.sensor.at(time_s);
}

Pose Scene::object_pose(std::size_t index, double time_s) const {
  if (index >= compiled_->objects.size()) {
    throw std::out_of_range("Scene::object_pose: object " + std::to_string(index) + " of " +
                            std::to_string(compiled_->objects.size()));
  }
  const CompiledObject& obj = compiled_->objects[index];
  if (!obj.animated) return obj.world_from_object.pose();
  const Rigid parent =
      obj.parent >= 0 ? Rigid::from(object_pose(obj.parent, time_s)) : Rigid::identity();
  return compiled_->animated_pose(obj, parent, time_s).pose();
}

std::optional<std::vector<ObjectMotion>> Scene::moving_object_motion(
    double time_s, std::uint32_t /*frame*/) const {
  constexpr double kHalfStep = 1e-3;
  const Compiled& c = *compiled_;
  // The mean of the id's parts' bounding-sphere centres, world frame, at time t.
  const auto centre = [&](std::int16_t id, double t) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int parts = 0;
    for (std::size_t i = 0; i < c.objects.size(); ++i) {
      const CompiledObject& o = c.objects[i];
      if (!o.moving || o.id != id) continue;
      // A static object's centre is already in the world frame (its primitives are baked).
      sum += o.animated ? Eigen::Vector3d(object_pose(i, t) * o.centre) : o.centre;
      ++parts;
    }
    return Eigen::Vector3d(sum / parts);
  };
  const Eigen::Vector3d here = sensor_pose(time_s).translation();
  const Eigen::Vector3d before = sensor_pose(time_s - kHalfStep).translation();
  const Eigen::Vector3d after = sensor_pose(time_s + kHalfStep).translation();
  std::vector<ObjectMotion> out;
  std::vector<std::int16_t> done;
  for (const CompiledObject& first : c.objects) {
    if (!first.moving || std::find(done.begin(), done.end(), first.id) != done.end()) continue;
    done.push_back(first.id);
    const Eigen::Vector3d p0 = centre(first.id, time_s - kHalfStep);
    const Eigen::Vector3d p1 = centre(first.id, time_s + kHalfStep);
    ObjectMotion m;
    m.name = first.source ? first.source->name : std::string();
    m.id = first.id;
    m.range_m = (centre(first.id, time_s) - here).norm();
    m.range_rate_mps = ((p1 - after).norm() - (p0 - before).norm()) / (2.0 * kHalfStep);
    m.own_range_rate_mps = ((p1 - here).norm() - (p0 - here).norm()) / (2.0 * kHalfStep);
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace fovea::sensor
