#include "fovea/ros/messages.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <optional>

#include <Eigen/Geometry>

#include "fovea/core/errors.hpp"
#include "fovea/ros/cdr.hpp"

namespace fovea::ros {
namespace {

constexpr std::string_view kPointCloud2Schema = R"(std_msgs/Header header
uint32 height
uint32 width
PointField[] fields
bool is_bigendian
uint32 point_step
uint32 row_step
uint8[] data
bool is_dense
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: sensor_msgs/PointField
uint8 INT8    = 1
uint8 UINT8   = 2
uint8 INT16   = 3
uint8 UINT16  = 4
uint8 INT32   = 5
uint8 UINT32  = 6
uint8 FLOAT32 = 7
uint8 FLOAT64 = 8
string name
uint32 offset
uint8 datatype
uint32 count)";

// foxglove_msgs' ros2 definitions as @foxglove/schemas generates them (comments left out).
constexpr std::string_view kRawImageSchema = R"(builtin_interfaces/Time timestamp
string frame_id
uint32 width
uint32 height
string encoding
uint32 step
uint8[] data)";

constexpr std::string_view kFrameTransformSchema = R"(builtin_interfaces/Time timestamp
string parent_frame_id
string child_frame_id
geometry_msgs/Vector3 translation
geometry_msgs/Quaternion rotation
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w)";

constexpr std::string_view kSceneUpdateSchema = R"(foxglove_msgs/SceneEntityDeletion[] deletions
foxglove_msgs/SceneEntity[] entities
================================================================================
MSG: foxglove_msgs/SceneEntityDeletion
builtin_interfaces/Time timestamp
uint8 MATCHING_ID=0
uint8 ALL=1
uint8 type
string id
================================================================================
MSG: foxglove_msgs/SceneEntity
builtin_interfaces/Time timestamp
string frame_id
string id
builtin_interfaces/Duration lifetime
bool frame_locked
foxglove_msgs/KeyValuePair[] metadata
foxglove_msgs/ArrowPrimitive[] arrows
foxglove_msgs/CubePrimitive[] cubes
foxglove_msgs/SpherePrimitive[] spheres
foxglove_msgs/CylinderPrimitive[] cylinders
foxglove_msgs/LinePrimitive[] lines
foxglove_msgs/TriangleListPrimitive[] triangles
foxglove_msgs/TextPrimitive[] texts
foxglove_msgs/ModelPrimitive[] models
================================================================================
MSG: foxglove_msgs/KeyValuePair
string key
string value
================================================================================
MSG: foxglove_msgs/ArrowPrimitive
geometry_msgs/Pose pose
float64 shaft_length
float64 shaft_diameter
float64 head_length
float64 head_diameter
foxglove_msgs/Color color
================================================================================
MSG: geometry_msgs/Pose
geometry_msgs/Point position
geometry_msgs/Quaternion orientation
================================================================================
MSG: geometry_msgs/Point
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w
================================================================================
MSG: foxglove_msgs/Color
float64 r
float64 g
float64 b
float64 a
================================================================================
MSG: foxglove_msgs/CubePrimitive
geometry_msgs/Pose pose
geometry_msgs/Vector3 size
foxglove_msgs/Color color
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
================================================================================
MSG: foxglove_msgs/SpherePrimitive
geometry_msgs/Pose pose
geometry_msgs/Vector3 size
foxglove_msgs/Color color
================================================================================
MSG: foxglove_msgs/CylinderPrimitive
geometry_msgs/Pose pose
geometry_msgs/Vector3 size
float64 bottom_scale
float64 top_scale
foxglove_msgs/Color color
================================================================================
MSG: foxglove_msgs/LinePrimitive
uint8 LINE_STRIP=0
uint8 LINE_LOOP=1
uint8 LINE_LIST=2
uint8 type
geometry_msgs/Pose pose
float64 thickness
bool scale_invariant
geometry_msgs/Point[] points
foxglove_msgs/Color color
foxglove_msgs/Color[] colors
uint32[] indices
================================================================================
MSG: foxglove_msgs/TriangleListPrimitive
geometry_msgs/Pose pose
geometry_msgs/Point[] points
foxglove_msgs/Color color
foxglove_msgs/Color[] colors
uint32[] indices
================================================================================
MSG: foxglove_msgs/TextPrimitive
geometry_msgs/Pose pose
bool billboard
float64 font_size
bool scale_invariant
foxglove_msgs/Color color
string text
================================================================================
MSG: foxglove_msgs/ModelPrimitive
geometry_msgs/Pose pose
geometry_msgs/Vector3 scale
foxglove_msgs/Color color
bool override_color
string url
string media_type
uint8[] data)";

enum Datatype : std::uint8_t { INT8 = 1, UINT8, INT16, UINT16, INT32, UINT32, FLOAT32, FLOAT64 };

std::size_t datatype_size(std::uint8_t t) {
  switch (t) {
    case INT8: case UINT8: return 1;
    case INT16: case UINT16: return 2;
    case INT32: case UINT32: case FLOAT32: return 4;
    case FLOAT64: return 8;
    default: return 0;
  }
}

void header(CdrWriter& w, Stamp stamp, std::string_view frame_id) {
  w.i32(stamp.sec);
  w.u32(stamp.nanosec);
  w.string(frame_id);
}

void time(CdrWriter& w, Stamp stamp) {
  w.i32(stamp.sec);
  w.u32(stamp.nanosec);
}

void point_field(CdrWriter& w, std::string_view name, std::uint32_t offset, std::uint8_t type) {
  w.string(name);
  w.u32(offset);
  w.u8(type);
  w.u32(1);
}

std::vector<std::uint8_t> raw_image(Stamp stamp, std::string_view frame_id, int width, int height,
                                    std::string_view encoding, int bytes_per_pixel,
                                    const auto& fill_row) {
  CdrWriter w;
  time(w, stamp);
  w.string(frame_id);
  w.u32(static_cast<std::uint32_t>(width));
  w.u32(static_cast<std::uint32_t>(height));
  w.string(encoding);
  const auto step = static_cast<std::uint32_t>(width * bytes_per_pixel);
  w.u32(step);
  const std::size_t at = w.reserve_bytes(step * static_cast<std::uint32_t>(height));
  for (int r = 0; r < height; ++r) fill_row(r, w.data().data() + at + std::size_t(r) * step);
  return w.take();
}

void vector3(CdrWriter& w, double x, double y, double z) {
  w.f64(x);
  w.f64(y);
  w.f64(z);
}

void identity_pose(CdrWriter& w) {
  vector3(w, 0, 0, 0);
  w.f64(0); w.f64(0); w.f64(0); w.f64(1);
}

void color(CdrWriter& w, double r, double g, double b, double a) {
  w.f64(r); w.f64(g); w.f64(b); w.f64(a);
}

/// One SceneEntity holding only line primitives; each polyline a LINE_STRIP (or LINE_LOOP).
void line_entity(CdrWriter& w, Stamp stamp, std::string_view frame_id, std::string_view id,
                 const std::vector<std::vector<Eigen::Vector3d>>& polylines, bool loop,
                 double r, double g, double b) {
  time(w, stamp);
  w.string(frame_id);
  w.string(id);
  w.i32(0);  // lifetime: 0 = until replaced
  w.u32(0);
  w.boolean(false);      // frame_locked
  w.sequence_length(0);  // metadata
  w.sequence_length(0);  // arrows
  w.sequence_length(0);  // cubes
  w.sequence_length(0);  // spheres
  w.sequence_length(0);  // cylinders
  w.sequence_length(static_cast<std::uint32_t>(polylines.size()));
  for (const auto& line : polylines) {
    w.u8(loop ? 1 : 0);  // LINE_LOOP or LINE_STRIP
    identity_pose(w);
    w.f64(2.0);          // thickness, pixels (scale_invariant)
    w.boolean(true);
    w.sequence_length(static_cast<std::uint32_t>(line.size()));
    for (const auto& p : line) vector3(w, p.x(), p.y(), p.z());
    color(w, r, g, b, 1.0);
    w.sequence_length(0);  // colors
    w.sequence_length(0);  // indices
  }
  w.sequence_length(0);  // triangles
  w.sequence_length(0);  // texts
  w.sequence_length(0);  // models
}

constexpr int kArcPoints = 17;  // points per drawn line across the field

/// Points of a line at elevation `el` across the field, `n` points, at distance `range_m`.
std::vector<Eigen::Vector3d> arc(double el, double fov_h, double range_m, int n, bool reverse) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    const double s = static_cast<double>(reverse ? n - 1 - i : i) / (n - 1);
    pts.push_back(range_m * ray_direction(0.5 * fov_h - s * fov_h, el));
  }
  return pts;
}

}  // namespace

Stamp Stamp::from_seconds(double s) noexcept {
  if (!std::isfinite(s) || s <= 0) return {};
  if (s >= 2147483647.0) return {2147483647, 0};
  double whole = std::floor(s);
  auto ns = static_cast<std::int64_t>(std::llround((s - whole) * 1e9));
  if (ns >= 1000000000) { whole += 1; ns -= 1000000000; }
  return {static_cast<std::int32_t>(whole), static_cast<std::uint32_t>(ns)};
}

std::uint64_t Stamp::nanoseconds() const noexcept {
  if (sec < 0) return 0;
  return static_cast<std::uint64_t>(sec) * 1000000000ULL + nanosec;
}

const Schema& point_cloud2_schema() noexcept {
  static const Schema s{"sensor_msgs/msg/PointCloud2", "ros2msg", kPointCloud2Schema};
  return s;
}
const Schema& raw_image_schema() noexcept {
  static const Schema s{"foxglove_msgs/msg/RawImage", "ros2msg", kRawImageSchema};
  return s;
}
const Schema& scene_update_schema() noexcept {
  static const Schema s{"foxglove_msgs/msg/SceneUpdate", "ros2msg", kSceneUpdateSchema};
  return s;
}
const Schema& frame_transform_schema() noexcept {
  static const Schema s{"foxglove_msgs/msg/FrameTransform", "ros2msg", kFrameTransformSchema};
  return s;
}

Channel cdr_channel(std::string topic, const Schema& schema) {
  return Channel{std::move(topic), "cdr", std::string(schema.name), std::string(schema.encoding),
                 std::string(schema.text)};
}

std::vector<std::uint8_t> encode_point_cloud(const Frame& frame, const ScanGeometry& geometry,
                                             std::string_view frame_id) {
  constexpr std::uint32_t kStep = 24;
  const auto n = static_cast<std::uint32_t>(cv::countNonZero(frame.valid));
  CdrWriter w;
  header(w, Stamp::from_seconds(frame.start_time_s), frame_id);
  w.u32(1);  // height: unorganised
  w.u32(n);
  w.sequence_length(7);
  point_field(w, "x", 0, FLOAT32);
  point_field(w, "y", 4, FLOAT32);
  point_field(w, "z", 8, FLOAT32);
  point_field(w, "intensity", 12, FLOAT32);
  point_field(w, "time", 16, FLOAT32);
  point_field(w, "line", 20, UINT16);
  point_field(w, "slot", 22, UINT16);
  w.boolean(false);  // is_bigendian
  w.u32(kStep);
  w.u32(kStep * n);
  const std::size_t at = w.reserve_bytes(kStep * n);
  std::uint8_t* out = w.data().data() + at;

  // Per column: the sample slot whose azimuth is nearest, for each sweep direction. The mirror
  // azimuth of slot k is -+A sin(phi), phi = pi (k + 0.5) / spl - pi / 2 (core/scan_geometry.hpp).
  const int spl = geometry.samples_per_line();
  const double amp = geometry.amplitude_rad();
  auto slot_of = [&](double az, bool left_to_right) {
    const double s = std::clamp((left_to_right ? -az : az) / amp, -1.0, 1.0);
    const double k = (std::asin(s) + 0.5 * std::numbers::pi) * spl / std::numbers::pi - 0.5;
    return static_cast<int>(std::clamp(std::lround(k), 0L, static_cast<long>(spl - 1)));
  };
  std::vector<std::uint16_t> slot_ltr(static_cast<std::size_t>(frame.width()));
  std::vector<std::uint16_t> slot_rtl(slot_ltr.size());
  for (int c = 0; c < frame.width(); ++c) {
    const double az = frame.col_azimuth_rad[static_cast<std::size_t>(c)];
    slot_ltr[std::size_t(c)] = static_cast<std::uint16_t>(slot_of(az, true));
    slot_rtl[std::size_t(c)] = static_cast<std::uint16_t>(slot_of(az, false));
  }
  const double frame_start = geometry.frame_start_s(frame.number);
  for (int r = 0; r < frame.height(); ++r) {
    const float* range = frame.range_m.ptr<float>(r);
    const float* inten = frame.intensity.empty() ? nullptr : frame.intensity.ptr<float>(r);
    const std::uint8_t* valid = frame.valid.ptr<std::uint8_t>(r);
    const double el = frame.row_elevation_rad[static_cast<std::size_t>(r)];
    const bool ltr = geometry.sweeps_left_to_right(frame.number, r);
    const double line_offset = geometry.line_start_s(frame.number, r) - frame_start;
    const auto line = static_cast<std::uint16_t>(r);
    for (int c = 0; c < frame.width(); ++c) {
      if (!valid[c]) continue;
      const Eigen::Vector3f p =
          (ray_direction(frame.col_azimuth_rad[std::size_t(c)], el) * range[c]).cast<float>();
      const std::uint16_t slot = ltr ? slot_ltr[std::size_t(c)] : slot_rtl[std::size_t(c)];
      const float values[5] = {p.x(), p.y(), p.z(), inten ? inten[c] : 0.0f,
                               static_cast<float>(line_offset +
                                                  (slot + 0.5) / geometry.config().sample_rate_hz)};
      std::memcpy(out, values, sizeof values);
      std::memcpy(out + 20, &line, 2);
      std::memcpy(out + 22, &slot, 2);
      out += kStep;
    }
  }
  w.boolean(true);  // is_dense: only valid points are sent
  return w.take();
}

std::vector<std::uint8_t> encode_range_image(const Frame& frame, double range_unit_m,
                                             std::string_view frame_id) {
  return raw_image(Stamp::from_seconds(frame.start_time_s), frame_id, frame.width(),
                   frame.height(), "16UC1", 2, [&](int r, std::uint8_t* out) {
                     const float* range = frame.range_m.ptr<float>(r);
                     const std::uint8_t* valid = frame.valid.ptr<std::uint8_t>(r);
                     for (int c = 0; c < frame.width(); ++c) {
                       const double counts = valid[c] ? std::round(range[c] / range_unit_m) : 0.0;
                       const auto v = static_cast<std::uint16_t>(std::clamp(counts, 0.0, 65535.0));
                       std::memcpy(out + 2 * c, &v, 2);
                     }
                   });
}

std::vector<std::uint8_t> encode_intensity_image(const Frame& frame, std::string_view frame_id) {
  return raw_image(Stamp::from_seconds(frame.start_time_s), frame_id, frame.width(),
                   frame.height(), "mono8", 1, [&](int r, std::uint8_t* out) {
                     const std::uint8_t* valid = frame.valid.ptr<std::uint8_t>(r);
                     const float* in = frame.intensity.empty() ? nullptr
                                                               : frame.intensity.ptr<float>(r);
                     for (int c = 0; c < frame.width(); ++c) {
                       const double v = (valid[c] && in) ? std::clamp(in[c] * 255.0, 0.0, 255.0)
                                                         : 0.0;
                       out[c] = static_cast<std::uint8_t>(std::lround(v));
                     }
                   });
}

std::vector<std::uint8_t> encode_saliency_image(const SaliencyMap& map, Stamp stamp,
                                                std::string_view frame_id) {
  const cv::Mat1f& s = map.saliency;
  return raw_image(stamp, frame_id, s.cols, s.rows, "32FC1", 4, [&](int r, std::uint8_t* out) {
    std::memcpy(out, s.ptr<float>(r), std::size_t(s.cols) * 4);
  });
}

void SceneStyle::validate() const {
  require_in_half_open("scene.draw_range_m", draw_range_m, 0.0, 1000.0);
  require_in_half_open("scene.fov_h_rad", fov_h_rad, 0.0, 2 * std::numbers::pi);
}

namespace {

std::vector<std::uint8_t> scene(Stamp stamp, std::string_view frame_id, std::string_view id,
                                const std::vector<std::vector<Eigen::Vector3d>>& lines, bool loop,
                                double r, double g, double b) {
  CdrWriter w;
  w.sequence_length(0);  // deletions: an entity of the same id replaces the previous one
  w.sequence_length(1);
  line_entity(w, stamp, frame_id, id, lines, loop, r, g, b);
  return w.take();
}

}  // namespace

std::vector<std::uint8_t> encode_plan_scene(const planner::PlanResult& plan, Stamp stamp,
                                            std::string_view frame_id, const SceneStyle& style) {
  std::vector<std::vector<Eigen::Vector3d>> lines;
  for (double el : plan.plan.elevation_rad) {
    lines.push_back(arc(el, style.fov_h_rad, style.draw_range_m, kArcPoints, false));
  }
  return scene(stamp, frame_id, "plan", lines, false, 1.0, 0.85, 0.1);
}

std::vector<std::uint8_t> encode_roi_scene(const planner::PlanResult& plan, Stamp stamp,
                                           std::string_view frame_id, const SceneStyle& style) {
  std::vector<std::vector<Eigen::Vector3d>> outlines;
  if (plan.salient) {
    for (const ElevationInterval& roi : plan.regions) {
      auto top = arc(roi.top_rad, style.fov_h_rad, style.draw_range_m, kArcPoints, false);
      const auto bottom = arc(roi.bottom_rad, style.fov_h_rad, style.draw_range_m, kArcPoints, true);
      top.insert(top.end(), bottom.begin(), bottom.end());
      outlines.push_back(std::move(top));
    }
  }
  return scene(stamp, frame_id, "roi", outlines, true, 1.0, 0.2, 0.2);
}

std::vector<std::uint8_t> encode_frame_transform(const Eigen::Isometry3d& parent_from_child,
                                                 Stamp stamp, std::string_view parent,
                                                 std::string_view child) {
  CdrWriter w;
  time(w, stamp);
  w.string(parent);
  w.string(child);
  const Eigen::Vector3d t = parent_from_child.translation();
  vector3(w, t.x(), t.y(), t.z());
  const Eigen::Quaterniond q(parent_from_child.rotation());
  w.f64(q.x()); w.f64(q.y()); w.f64(q.z()); w.f64(q.w());
  return w.take();
}

namespace {

struct Field {
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;
};

double read_value(const std::uint8_t* p, std::uint8_t type) {
  auto get = [p]<typename T>(T) { T v; std::memcpy(&v, p, sizeof(T)); return static_cast<double>(v); };
  switch (type) {
    case INT8: return get(std::int8_t{});
    case UINT8: return get(std::uint8_t{});
    case INT16: return get(std::int16_t{});
    case UINT16: return get(std::uint16_t{});
    case INT32: return get(std::int32_t{});
    case UINT32: return get(std::uint32_t{});
    case FLOAT32: return get(float{});
    default: return get(double{});
  }
}

}  // namespace

PointCloud decode_point_cloud(std::span<const std::uint8_t> cdr, const std::string& what) {
  CdrReader r(cdr, what);
  PointCloud cloud;
  cloud.stamp.sec = r.i32();
  cloud.stamp.nanosec = r.u32();
  cloud.frame_id = r.string();
  cloud.height = r.u32();
  cloud.width = r.u32();
  const std::uint32_t nfields = r.sequence_length(9);
  std::optional<Field> x, y, z, intensity, ring;
  int intensity_rank = 99;  // lower is preferred
  struct Named { std::string name; Field field; std::uint32_t count; };
  std::vector<Named> fields;
  for (std::uint32_t i = 0; i < nfields; ++i) {
    Named f;
    f.name = r.string();
    f.field.offset = r.u32();
    f.field.datatype = r.u8();
    f.count = r.u32();
    fields.push_back(std::move(f));
  }
  if (r.boolean()) {
    throw FormatError(what, "PointCloud2: big-endian data (is_bigendian) is not supported");
  }
  const std::uint32_t point_step = r.u32();
  const std::uint32_t row_step = r.u32();
  const std::span<const std::uint8_t> data = r.bytes();
  for (const Named& f : fields) {
    const std::size_t size = datatype_size(f.field.datatype);
    if (size == 0) {
      throw FormatError(what, "PointCloud2: field '" + f.name + "' has unknown datatype " +
                                  std::to_string(f.field.datatype));
    }
    if (std::uint64_t(f.field.offset) + size * std::max<std::uint32_t>(f.count, 1) > point_step) {
      throw FormatError(what, "PointCloud2: field '" + f.name + "' (offset " +
                                  std::to_string(f.field.offset) + ") lies outside the " +
                                  std::to_string(point_step) + "-byte point");
    }
    static constexpr std::string_view kIntensityNames[] = {"intensity", "reflectivity",
                                                           "reflectance", "i"};
    if (f.name == "x") x = f.field;
    if (f.name == "y") y = f.field;
    if (f.name == "z") z = f.field;
    if (f.name == "ring") ring = f.field;
    for (int k = 0; k < 4; ++k) {
      if (f.name == kIntensityNames[k] && k < intensity_rank) {
        intensity = f.field;
        intensity_rank = k;
      }
    }
  }
  for (const auto& [name, f] : {std::pair{"x", &x}, {"y", &y}, {"z", &z}}) {
    if (!*f) throw FormatError(what, std::string("PointCloud2: no field '") + name + "'");
  }
  const std::uint64_t row_bytes = std::uint64_t(point_step) * cloud.width;
  if (row_step < row_bytes) {
    throw FormatError(what, "PointCloud2: row_step " + std::to_string(row_step) +
                                " is shorter than width * point_step = " +
                                std::to_string(row_bytes));
  }
  if (std::uint64_t(row_step) * cloud.height != data.size()) {
    throw FormatError(what, "PointCloud2: data holds " + std::to_string(data.size()) +
                                " bytes, row_step * height = " +
                                std::to_string(std::uint64_t(row_step) * cloud.height));
  }
  const std::size_t n = std::size_t(cloud.width) * cloud.height;
  cloud.points.reserve(n);
  if (intensity) cloud.intensity.reserve(n);
  if (ring) cloud.ring.reserve(n);
  for (std::uint32_t row = 0; row < cloud.height; ++row) {
    const std::uint8_t* base = data.data() + std::size_t(row) * row_step;
    for (std::uint32_t col = 0; col < cloud.width; ++col) {
      const std::uint8_t* p = base + std::size_t(col) * point_step;
      const Eigen::Vector3f v(static_cast<float>(read_value(p + x->offset, x->datatype)),
                              static_cast<float>(read_value(p + y->offset, y->datatype)),
                              static_cast<float>(read_value(p + z->offset, z->datatype)));
      if (!v.allFinite()) {
        ++cloud.non_finite;
        continue;
      }
      cloud.points.push_back(v);
      if (intensity) {
        cloud.intensity.push_back(
            static_cast<float>(read_value(p + intensity->offset, intensity->datatype)));
      }
      if (ring) {
        const double laser = read_value(p + ring->offset, ring->datatype);
        if (!(laser >= 0.0 && laser <= 65535.0 && laser == std::floor(laser))) {
          const std::size_t index = std::size_t(row) * cloud.width + col;
          throw FormatError(what, "PointCloud2: point " + std::to_string(index) + " has ring " +
                                      std::to_string(laser) +
                                      " (a laser index, a whole number 0 .. 65535)");
        }
        cloud.ring.push_back(static_cast<std::uint16_t>(laser));
      }
    }
  }
  return cloud;
}

}  // namespace fovea::ros
