// Scene::moving_extent: the elevation bands in which the sensor sees a moving object.
//
// Casting the whole field at 0.02 deg would take millions of rays, so each moving object's
// angular window is bounded first, from its primitives' bounding boxes clipped to the part of
// the field in front of the sensor: azimuth and elevation extremes of such a polytope lie on
// its edges (a bar passing over the sensor peaks between its corners, so edges, not corners).
// Inside the window a coarse grid finds hit rows (extended up or down while an edge row still
// hits, a safety net), and every change between hit and miss rows is refined on a fine grid.

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <functional>
#include <optional>
#include <vector>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"
#include "scene_internal.hpp"

namespace fovea::sensor {
namespace {

constexpr double kCoarseStepRad = deg_to_rad(0.1);  ///< coarse rows and all columns
constexpr double kFineStepRad = deg_to_rad(0.02);
constexpr double kPaddingRad = deg_to_rad(0.3);
constexpr double kFrontClipM = 1e-3;  ///< points nearer the sensor's y-z plane are clipped

struct Window {
  double az_lo = kPi, az_hi = -kPi, el_lo = kPi, el_hi = -kPi;
  bool empty() const { return az_lo > az_hi || el_lo > el_hi; }
  void add(const Eigen::Vector3d& p) {
    const Angles a = direction_angles(p);
    az_lo = std::min(az_lo, a.azimuth_rad);
    az_hi = std::max(az_hi, a.azimuth_rad);
    el_lo = std::min(el_lo, a.elevation_rad);
    el_hi = std::max(el_hi, a.elevation_rad);
  }
};

/// A half-space n . p >= offset in sensor axes.
struct HalfSpace {
  Eigen::Vector3d n;
  double offset;
};

/// Sutherland-Hodgman: the part of a convex polygon inside the half-space.
std::vector<Eigen::Vector3d> clip(const std::vector<Eigen::Vector3d>& polygon, const HalfSpace& h) {
  std::vector<Eigen::Vector3d> out;
  for (std::size_t k = 0; k < polygon.size(); ++k) {
    const Eigen::Vector3d& a = polygon[k];
    const Eigen::Vector3d& b = polygon[(k + 1) % polygon.size()];
    const double da = h.n.dot(a) - h.offset, db = h.n.dot(b) - h.offset;
    if (da >= 0.0) out.push_back(a);
    if ((da >= 0.0) != (db >= 0.0)) out.push_back(a + (da / (da - db)) * (b - a));
  }
  return out;
}

/// Adds a segment's extreme angles: its end points and, for elevation, the one interior
/// stationary point of atan(z / rho) along it (azimuth is monotonic along a segment).
void add_segment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, Window& w) {
  w.add(a);
  const Eigen::Vector3d e = b - a;
  // rho^2(s) = A s^2 + B s + C, z(s) = z0 + dz s; d/ds (z / rho) = 0 is linear in s.
  const double A = e.head<2>().squaredNorm(), B = 2.0 * a.head<2>().dot(e.head<2>());
  const double C = a.head<2>().squaredNorm(), z0 = a.z(), dz = e.z();
  const double denominator = dz * B / 2.0 - z0 * A;
  if (std::abs(denominator) < 1e-15) return;
  const double s = (z0 * B / 2.0 - dz * C) / denominator;
  if (s > 0.0 && s < 1.0) w.add(a + s * e);
}

/// Adds the exact angular bounds of the part of a box (corners in sensor axes, corner k has
/// bit 0 = +x, bit 1 = +y, bit 2 = +z in the box's own axes) that lies in front of the sensor
/// and inside the azimuth wedge |az| <= az_half. The extremes of azimuth and elevation over a
/// convex polytope clear of the sensor's z axis lie on its edges, so clipping every face and
/// walking its edges suffices.
void add_clipped_box(const std::array<Eigen::Vector3d, 8>& corner, double az_half, Window& w) {
  static constexpr int kFaces[6][4] = {{0, 2, 6, 4}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                       {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 5, 7, 6}};
  const double sh = std::sin(az_half), ch = std::cos(az_half);
  const HalfSpace limits[3] = {{Eigen::Vector3d::UnitX(), kFrontClipM},
                               {Eigen::Vector3d(sh, -ch, 0.0), 0.0},  // az <= +az_half
                               {Eigen::Vector3d(sh, ch, 0.0), 0.0}};  // az >= -az_half
  for (const auto& face : kFaces) {
    std::vector<Eigen::Vector3d> polygon;
    for (const int k : face) polygon.push_back(corner[static_cast<std::size_t>(k)]);
    for (const HalfSpace& h : limits) {
      polygon = clip(polygon, h);
      if (polygon.empty()) break;
    }
    for (std::size_t k = 0; k < polygon.size(); ++k) {
      add_segment(polygon[k], polygon[(k + 1) % polygon.size()], w);
    }
  }
}

struct Row {
  double el_rad;
  bool hit;
};

/// Scans one window; appends the elevation intervals of its hit rows.
// The angular window (sensor axes) that bounds one object's primitives at its pose: each
// primitive's bounding box corners, clipped to the horizontal field; a plane is unbounded.
// Azimuths are relative to the field's centre azimuth: `field_from_world` is sensor_from_world
// turned by -az_center about z.
Window object_window(const std::vector<CompiledPrimitive>& primitives, const CompiledObject& obj,
                     const std::vector<Rigid>& poses, const Rigid& field_from_world,
                     double az_half) {
  const Rigid world_from_object =
      obj.animated ? poses[static_cast<std::size_t>(obj.slot)] : Rigid::identity();
  const Rigid sensor_from_object = field_from_world * world_from_object;
  Window window;
  for (std::uint32_t k = obj.first; k < obj.first + obj.count; ++k) {
    const CompiledPrimitive& p = primitives[k];
    if (p.shape == Shape::plane) {  // unbounded: the whole field
      return {-kPi, kPi, -kPi, kPi};
    }
    const Rigid sensor_from_local = sensor_from_object * p.local_from_object.inverse();
    std::array<Eigen::Vector3d, 8> corner;
    for (int q = 0; q < 8; ++q) {
      const Eigen::Vector3d local((q & 1) ? p.half.x() : -p.half.x(),
                                  (q & 2) ? p.half.y() : -p.half.y(),
                                  (q & 4) ? p.half.z() : -p.half.z());
      corner[static_cast<std::size_t>(q)] = sensor_from_local.r * local + sensor_from_local.t;
    }
    add_clipped_box(corner, az_half, window);
  }
  return window;
}

// `window` and `hits_moving` take azimuths relative to the field's centre azimuth.
void scan_window(const Window& window, const Field& field,
                 const std::function<bool(double, double)>& hits_moving,
                 std::vector<ElevationInterval>& out) {
  const double az_half = 0.5 * field.fov_h_rad;
  const double el_top = field.top_rad(), el_bottom = field.bottom_rad();
  const double az_lo = std::max(-az_half, window.az_lo - kPaddingRad);
  const double az_hi = std::min(az_half, window.az_hi + kPaddingRad);
  const double el_lo = std::max(el_bottom, window.el_lo - kPaddingRad);
  const double el_hi = std::min(el_top, window.el_hi + kPaddingRad);
  if (az_lo > az_hi || el_lo > el_hi) return;

  const int columns =
      std::max(2, static_cast<int>(std::ceil((az_hi - az_lo) / kCoarseStepRad)) + 1);
  std::vector<double> azimuths(static_cast<std::size_t>(columns));
  for (int j = 0; j < columns; ++j) {
    azimuths[static_cast<std::size_t>(j)] = az_lo + (az_hi - az_lo) * j / (columns - 1);
  }
  auto row = [&](double el) {
    for (const double az : azimuths) {
      if (hits_moving(az, el)) return Row{el, true};
    }
    return Row{el, false};
  };

  std::deque<Row> coarse;
  const int rows = std::max(2, static_cast<int>(std::ceil((el_hi - el_lo) / kCoarseStepRad)) + 1);
  for (int i = 0; i < rows; ++i) coarse.push_back(row(el_hi - (el_hi - el_lo) * i / (rows - 1)));
  while (coarse.front().hit && coarse.front().el_rad < el_top) {
    coarse.push_front(row(std::min(el_top, coarse.front().el_rad + kCoarseStepRad)));
  }
  while (coarse.back().hit && coarse.back().el_rad > el_bottom) {
    coarse.push_back(row(std::max(el_bottom, coarse.back().el_rad - kCoarseStepRad)));
  }

  std::vector<Row> all;
  for (std::size_t i = 0; i < coarse.size(); ++i) {
    all.push_back(coarse[i]);
    if (i + 1 == coarse.size() || coarse[i].hit == coarse[i + 1].hit) continue;
    const double top = coarse[i].el_rad, bottom = coarse[i + 1].el_rad;
    const int steps = static_cast<int>(std::ceil((top - bottom) / kFineStepRad));
    for (int k = 1; k < steps; ++k) all.push_back(row(top - (top - bottom) * k / steps));
  }

  for (std::size_t a = 0; a < all.size(); ++a) {
    if (!all[a].hit) continue;
    std::size_t b = a;
    while (b + 1 < all.size() && all[b + 1].hit) ++b;
    ElevationInterval interval;
    interval.top_rad = a == 0 ? all[a].el_rad : 0.5 * (all[a - 1].el_rad + all[a].el_rad);
    interval.bottom_rad =
        b + 1 == all.size() ? all[b].el_rad : 0.5 * (all[b].el_rad + all[b + 1].el_rad);
    out.push_back(interval);
    a = b;
  }
}

/// The elevation intervals where the rays hit a moving object that `counts` (a predicate on
/// CompiledObject): each such object's window is scanned for hits on any object `counts`
/// accepts, and the intervals merged. Shared by moving_extent (every moving object) and
/// moving_extents_by_object (one ground-truth id).
/// `CompiledScene` is Scene::Compiled (private to Scene, so deduced rather than named).
template <class CompiledScene, class Counts>
std::vector<ElevationInterval> extent_of(const CompiledScene& c, const std::vector<Rigid>& poses,
                                         const FixedPoses& posed, const Rigid& world_from_sensor,
                                         const Field& field, Counts counts) {
  Rigid field_from_sensor = Rigid::identity();
  field_from_sensor.r = Eigen::AngleAxisd(-field.az_center_rad, Eigen::Vector3d::UnitZ());
  const Rigid field_from_world = field_from_sensor * world_from_sensor.inverse();
  const double az_half = 0.5 * field.fov_h_rad;
  const std::function<bool(double, double)> hits = [&](double az, double el) {
    const Eigen::Vector3d d = world_from_sensor.r * ray_direction(az + field.az_center_rad, el);
    const TraceHit h = trace(c, world_from_sensor.t, d, posed);
    return h.object >= 0 && counts(c.objects[static_cast<std::size_t>(h.object)]);
  };
  std::vector<ElevationInterval> intervals;
  for (const CompiledObject& obj : c.objects) {
    if (!counts(obj)) continue;
    const Window window = object_window(c.primitives, obj, poses, field_from_world, az_half);
    if (!window.empty()) scan_window(window, field, hits, intervals);
  }
  return merge_intervals(std::move(intervals));
}

}  // namespace

namespace {
void validate_field(const Field& field) {
  require_in_half_open("moving_extent.fov_h_rad", field.fov_h_rad, 0.0, kPi);
  require_in_half_open("moving_extent.fov_v_rad", field.fov_v_rad, 0.0, kPi);
  require_in_range("moving_extent.az_center_rad", field.az_center_rad, -0.5 * kPi, 0.5 * kPi);
  require_in_range("moving_extent.el_center_rad", field.el_center_rad, -0.5 * kPi, 0.5 * kPi);
}
}  // namespace

std::optional<std::vector<ElevationInterval>> Scene::moving_extent(double time_s,
                                                                   std::uint32_t /*frame*/,
                                                                   const Field& field) const {
  validate_field(field);
  const Compiled& c = *compiled_;
  const std::vector<Rigid> poses = c.all_poses(time_s);
  const FixedPoses posed(c, poses);
  const Rigid world_from_sensor = Rigid::from(sensor_pose(time_s));
  return extent_of(c, poses, posed, world_from_sensor, field,
                   [](const CompiledObject& o) { return o.moving; });
}

// Per-object evaluation: moving_extent per ground-truth id.
std::optional<std::vector<ObjectExtent>> Scene::moving_extents_by_object(double time_s,
                                                                         std::uint32_t /*frame*/,
                                                                         const Field& field) const {
  validate_field(field);
  const Compiled& c = *compiled_;
  const std::vector<Rigid> poses = c.all_poses(time_s);
  const FixedPoses posed(c, poses);
  const Rigid world_from_sensor = Rigid::from(sensor_pose(time_s));
  std::vector<ObjectExtent> out;
  std::vector<std::int16_t> done;
  for (std::size_t i = 0; i < c.objects.size(); ++i) {
    const CompiledObject& first = c.objects[i];
    if (!first.moving || std::find(done.begin(), done.end(), first.id) != done.end()) continue;
    done.push_back(first.id);
    const std::int16_t id = first.id;
    std::vector<ElevationInterval> intervals =
        extent_of(c, poses, posed, world_from_sensor, field,
                  [id](const CompiledObject& o) { return o.moving && o.id == id; });
    if (intervals.empty()) continue;
    ObjectExtent e;
    e.name = first.source ? first.source->name : std::string();
    e.id = id;
    e.extent = std::move(intervals);
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace fovea::sensor
