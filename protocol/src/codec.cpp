#include "fovea/protocol/codec.hpp"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <type_traits>

#include "fovea/core/errors.hpp"

namespace fovea::protocol {
namespace {

// ------------------------------------------------------------------ little-endian primitives

template <class T>
inline std::uint8_t* store(std::uint8_t* p, T value) noexcept {
  static_assert(std::is_trivially_copyable_v<T>);
  if constexpr (std::is_floating_point_v<T>) {
    using U = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;
    return store(p, std::bit_cast<U>(value));
  } else if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(p, &value, sizeof(T));
    return p + sizeof(T);
  } else {
    using U = std::make_unsigned_t<T>;
    const U u = static_cast<U>(value);
    for (std::size_t i = 0; i < sizeof(T); ++i) p[i] = static_cast<std::uint8_t>(u >> (8 * i));
    return p + sizeof(T);
  }
}

template <class T>
inline T load(const std::uint8_t* p) noexcept {
  if constexpr (std::is_floating_point_v<T>) {
    using U = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;
    return std::bit_cast<T>(load<U>(p));
  } else if constexpr (std::endian::native == std::endian::little) {
    T value;
    std::memcpy(&value, p, sizeof(T));
    return value;
  } else {
    using U = std::make_unsigned_t<T>;
    U u = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) u |= static_cast<U>(U(p[i]) << (8 * i));
    return static_cast<T>(u);
  }
}

/// Appends to a byte vector. Limit violations are recorded (first one wins) and make the whole
/// encode fail.
class Writer {
 public:
  Writer(std::vector<std::uint8_t>& out, const Limits& limits) : out_(out), limits_(limits) {}
  std::uint8_t* grow(std::size_t n) {
    const std::size_t size = out_.size();
    out_.resize(size + n);
    return out_.data() + size;
  }
  template <class T>
  void put(T value) {
    store(grow(sizeof(T)), value);
  }
  void u8(std::uint8_t v) { put(v); }
  void boolean(bool v) { put<std::uint8_t>(v ? 1 : 0); }
  void u16(std::uint16_t v) { put(v); }
  void u32(std::uint32_t v) { put(v); }
  void u64(std::uint64_t v) { put(v); }
  void i64(std::int64_t v) { put(v); }
  void f64(double v) { put(v); }
  void str(const std::string& s, const char* field) {
    if (s.size() > limits_.max_string_bytes) {
      fail(std::string(field) + ": string of " + std::to_string(s.size()) + " bytes exceeds " +
           std::to_string(limits_.max_string_bytes));
      return;
    }
    u16(static_cast<std::uint16_t>(s.size()));
    std::memcpy(grow(s.size()), s.data(), s.size());
  }
  template <class T>
  void array(const T* data, std::size_t n) {
    std::uint8_t* p = grow(n * sizeof(T));
    if constexpr (std::endian::native == std::endian::little || sizeof(T) == 1) {
      if (n > 0) std::memcpy(p, data, n * sizeof(T));
    } else {
      for (std::size_t i = 0; i < n; ++i) p = store(p, data[i]);
    }
  }
  void fail(std::string why) {
    if (error_.empty()) error_ = std::move(why);
  }
  bool failed() const noexcept { return !error_.empty(); }
  const std::string& error() const noexcept { return error_; }
  const Limits& limits() const noexcept { return limits_; }

 private:
  std::vector<std::uint8_t>& out_;
  const Limits& limits_;
  std::string error_;
};

/// Reads a payload with bounds checks. The first failure sticks; later reads return zeros.
class Reader {
 public:
  Reader(std::span<const std::uint8_t> bytes, const char* what, const Limits& limits)
      : bytes_(bytes), what_(what), limits_(limits) {}

  const std::uint8_t* take(std::size_t n) {
    if (failed()) return nullptr;
    if (bytes_.size() - pos_ < n) {
      fail(DecodeErrorCode::truncated, "payload ends at byte " + std::to_string(bytes_.size()) +
                                           ", a field needs " + std::to_string(n) +
                                           " bytes at offset " + std::to_string(pos_));
      return nullptr;
    }
    const std::uint8_t* p = bytes_.data() + pos_;
    pos_ += n;
    return p;
  }
  template <class T>
  T get() {
    const std::uint8_t* p = take(sizeof(T));
    return p ? load<T>(p) : T{};
  }
  std::uint8_t u8() { return get<std::uint8_t>(); }
  std::uint16_t u16() { return get<std::uint16_t>(); }
  std::uint32_t u32() { return get<std::uint32_t>(); }
  std::uint64_t u64() { return get<std::uint64_t>(); }
  std::int64_t i64() { return get<std::int64_t>(); }
  double f64() { return get<double>(); }
  bool boolean(const char* field) {
    const std::uint8_t v = u8();
    if (v > 1) bad(std::string(field) + " = " + std::to_string(v) + ": must be 0 or 1");
    return v == 1;
  }
  double finite(const char* field) {
    const double v = f64();
    if (!std::isfinite(v)) bad(std::string(field) + " is not finite");
    return v;
  }
  std::string str(const char* field) {
    const std::uint16_t n = u16();
    if (n > limits_.max_string_bytes) {
      fail(DecodeErrorCode::limit_exceeded, std::string(field) + ": string of " +
                                                std::to_string(n) + " bytes exceeds " +
                                                std::to_string(limits_.max_string_bytes));
      return {};
    }
    const std::uint8_t* p = take(n);
    return p ? std::string(reinterpret_cast<const char*>(p), n) : std::string{};
  }
  /// A count field with its limit.
  std::uint32_t count(const char* field, std::uint32_t value, std::uint32_t limit) {
    if (!failed() && value > limit) {
      fail(DecodeErrorCode::limit_exceeded, std::string(field) + " = " + std::to_string(value) +
                                                " exceeds the limit " + std::to_string(limit));
    }
    return value;
  }
  /// Checks that `n` elements of `size` bytes fit in what is left, before allocating them.
  bool fits(std::uint64_t n, std::size_t size, const char* field) {
    if (failed()) return false;
    if (n * size > bytes_.size() - pos_) {
      fail(DecodeErrorCode::truncated, std::string(field) + ": " + std::to_string(n) +
                                           " elements need " + std::to_string(n * size) +
                                           " bytes, " + std::to_string(bytes_.size() - pos_) +
                                           " left");
      return false;
    }
    return true;
  }
  void bad(const std::string& why) { fail(DecodeErrorCode::bad_field, why); }
  void fail(DecodeErrorCode code, const std::string& why) {
    if (failed()) return;
    error_.code = code;
    error_.reason = std::string(what_) + ": " + why;
    failed_ = true;
  }
  bool failed() const noexcept { return failed_; }
  /// Call at the end: trailing bytes are an error.
  void finish() {
    if (!failed() && pos_ != bytes_.size()) {
      fail(DecodeErrorCode::trailing_bytes,
           std::to_string(bytes_.size() - pos_) + " bytes after the last field");
    }
  }
  const DecodeError& error() const noexcept { return error_; }
  const Limits& limits() const noexcept { return limits_; }
  std::size_t remaining() const noexcept { return bytes_.size() - pos_; }

 private:
  std::span<const std::uint8_t> bytes_;
  std::size_t pos_ = 0;
  const char* what_;
  const Limits& limits_;
  bool failed_ = false;
  DecodeError error_;
};

// -------------------------------------------------------------------------- shared blocks

void put_scanner(Writer& w, const ScannerConfig& c) {
  w.f64(c.fov_h_deg);
  w.f64(c.fov_v_deg);
  w.f64(c.sample_rate_hz);
  w.f64(c.frame_rate_hz);
  w.f64(c.mirror_frequency_hz);
  w.f64(c.blanking_share);
  w.f64(c.optical_resolution_deg);
  w.f64(c.max_line_step_deg);
  w.f64(c.flyback_s);
}

ScannerConfig get_scanner(Reader& r) {
  ScannerConfig c;
  c.fov_h_deg = r.f64();
  c.fov_v_deg = r.f64();
  c.sample_rate_hz = r.f64();
  c.frame_rate_hz = r.f64();
  c.mirror_frequency_hz = r.f64();
  c.blanking_share = r.f64();
  c.optical_resolution_deg = r.f64();
  c.max_line_step_deg = r.f64();
  c.flyback_s = r.f64();
  if (!r.failed()) {
    try {
      ScanGeometry geometry(c);  // validates, and checks the derived counts are usable
      if (static_cast<std::uint32_t>(geometry.lines_per_frame()) > r.limits().max_plan_lines) {
        r.fail(DecodeErrorCode::limit_exceeded,
               "scanner: " + std::to_string(geometry.lines_per_frame()) +
                   " lines per frame exceed the limit " +
                   std::to_string(r.limits().max_plan_lines));
      } else if (geometry.samples_per_line() > 65536) {
        r.bad("scanner: " + std::to_string(geometry.samples_per_line()) +
              " sample slots per line exceed 65536 (the 16-bit sample index)");
      }
    } catch (const std::exception& e) {
      r.bad(std::string("scanner: ") + e.what());
    }
  }
  return c;
}

void put_plan(Writer& w, const MirrorPlan& plan) {
  w.u8(static_cast<std::uint8_t>(plan.kind));
  w.u64(plan.sequence);
  w.i64(plan.source_uniform_frame);
  if (plan.elevation_rad.size() > w.limits().max_plan_lines) {
    w.fail("plan: " + std::to_string(plan.elevation_rad.size()) + " lines exceed the limit " +
           std::to_string(w.limits().max_plan_lines));
    return;
  }
  w.u32(static_cast<std::uint32_t>(plan.elevation_rad.size()));
  w.array(plan.elevation_rad.data(), plan.elevation_rad.size());
}

FrameKind get_kind(Reader& r, const char* field) {
  const std::uint8_t k = r.u8();
  if (k > 1)
    r.bad(std::string(field) + " = " + std::to_string(k) + ": must be 0 (uniform) or 1 (zoomed)");
  return k == 1 ? FrameKind::zoomed : FrameKind::uniform;
}

MirrorPlan get_plan(Reader& r) {
  MirrorPlan plan;
  plan.kind = get_kind(r, "plan.kind");
  plan.sequence = r.u64();
  plan.source_uniform_frame = r.i64();
  if (plan.source_uniform_frame < -1) {
    r.bad("plan.source_uniform_frame = " + std::to_string(plan.source_uniform_frame) +
          ": must be >= -1");
  }
  const std::uint32_t n = r.count("plan.lines", r.u32(), r.limits().max_plan_lines);
  if (!r.fits(n, 8, "plan.elevation_rad")) return plan;
  plan.elevation_rad.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    plan.elevation_rad[i] = r.f64();
    if (!std::isfinite(plan.elevation_rad[i])) {
      r.bad("plan.elevation_rad[" + std::to_string(i) + "] is not finite");
    }
  }
  return plan;
}

void put_pose(Writer& w, const std::optional<StampedPose>& pose) {
  w.boolean(pose.has_value());
  if (!pose) return;
  w.f64(pose->time_s);
  const Eigen::Vector3d t = pose->world_from_sensor.translation();
  const Eigen::Quaterniond q(pose->world_from_sensor.rotation());
  w.f64(t.x());
  w.f64(t.y());
  w.f64(t.z());
  w.f64(q.x());
  w.f64(q.y());
  w.f64(q.z());
  w.f64(q.w());
}

std::optional<StampedPose> get_pose(Reader& r, const char* field) {
  if (!r.boolean(field)) return std::nullopt;
  StampedPose pose;
  pose.time_s = r.f64();
  double v[7];
  for (double& x : v) x = r.f64();
  if (r.failed()) return std::nullopt;
  bool finite = std::isfinite(pose.time_s);
  for (double x : v) finite = finite && std::isfinite(x);
  if (!finite) {
    r.bad(std::string(field) + ": not finite");
    return std::nullopt;
  }
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (std::abs(q.norm() - 1.0) > 1e-6) {
    r.bad(std::string(field) + ": quaternion norm " + std::to_string(q.norm()) +
          " is not 1 (within 1e-6)");
    return std::nullopt;
  }
  pose.world_from_sensor = Pose::Identity();
  pose.world_from_sensor.linear() = q.normalized().toRotationMatrix();
  pose.world_from_sensor.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return pose;
}

void put_input_state(Writer& w, const InputState& s) {
  w.u32(s.input_id);
  w.str(s.attention, "input.attention");
  w.boolean(s.heuristics);
  w.boolean(s.roi_active);
  w.f64(s.roi.top_rad);
  w.f64(s.roi.bottom_rad);
  w.u32(s.roi_frames_left);
  w.u64(s.since_frame);
}

InputState get_input_state(Reader& r) {
  InputState s;
  s.input_id = r.u32();
  s.attention = r.str("input.attention");
  s.heuristics = r.boolean("input.heuristics");
  s.roi_active = r.boolean("input.roi_active");
  s.roi.top_rad = r.finite("input.roi.top_rad");
  s.roi.bottom_rad = r.finite("input.roi.bottom_rad");
  s.roi_frames_left = r.u32();
  s.since_frame = r.u64();
  if (s.roi_active && !(s.roi.top_rad > s.roi.bottom_rad)) {
    r.bad("input.roi: top_rad must be above bottom_rad");
  }
  return s;
}

/// Image block of h x w cells, row-major.
template <class T>
void put_image(Writer& w, const cv::Mat_<T>& m, int rows, int cols, const char* field) {
  if (m.rows != rows || m.cols != cols) {
    w.fail(std::string(field) + " is " + std::to_string(m.rows) + " x " + std::to_string(m.cols) +
           ", the frame " + std::to_string(rows) + " x " + std::to_string(cols));
    return;
  }
  for (int y = 0; y < rows; ++y) w.array(m.template ptr<T>(y), static_cast<std::size_t>(cols));
}

template <class T>
cv::Mat_<T> get_image(Reader& r, int rows, int cols) {
  cv::Mat_<T> m(rows, cols);
  const std::size_t n = static_cast<std::size_t>(cols);
  for (int y = 0; y < rows; ++y) {
    const std::uint8_t* p = r.take(n * sizeof(T));
    if (!p) return {};
    T* row = m.template ptr<T>(y);
    if constexpr (std::endian::native == std::endian::little || sizeof(T) == 1) {
      std::memcpy(row, p, n * sizeof(T));
    } else {
      for (std::size_t i = 0; i < n; ++i) row[i] = load<T>(p + i * sizeof(T));
    }
  }
  return m;
}

struct GridSize {
  int rows = 0, cols = 0;
};

GridSize get_grid(Reader& r, const char* what) {
  const std::uint32_t rows = r.u32();
  const std::uint32_t cols = r.u32();
  if (r.failed()) return {};
  const Limits& l = r.limits();
  if (rows == 0 || cols == 0) {
    r.bad(std::string(what) + ": empty grid " + std::to_string(rows) + " x " +
          std::to_string(cols));
  } else if (rows > l.max_plan_lines || cols > l.max_columns ||
             static_cast<std::uint64_t>(rows) * cols > l.max_cells) {
    r.fail(DecodeErrorCode::limit_exceeded,
           std::string(what) + ": grid " + std::to_string(rows) + " x " + std::to_string(cols) +
               " exceeds the limits (" + std::to_string(l.max_plan_lines) + " rows, " +
               std::to_string(l.max_columns) + " columns, " + std::to_string(l.max_cells) +
               " cells)");
  }
  return r.failed() ? GridSize{} : GridSize{static_cast<int>(rows), static_cast<int>(cols)};
}

std::vector<double> get_angles(Reader& r, int n, const char* field) {
  std::vector<double> v;
  if (!r.fits(static_cast<std::uint64_t>(n), 8, field)) return v;
  v.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    v[static_cast<std::size_t>(i)] = r.f64();
    if (!std::isfinite(v[static_cast<std::size_t>(i)])) {
      r.bad(std::string(field) + "[" + std::to_string(i) + "] is not finite");
    }
  }
  return v;
}

// ------------------------------------------------------------------------ per-message payload

void put(Writer& w, const SensorHello& m) {
  w.str(m.sensor_name, "sensor_name");
  put_scanner(w, m.scanner);
  w.f64(m.speed);
  w.boolean(m.has_truth);
  w.u64(m.frames);
  w.u64(m.next_frame);
}
void get(Reader& r, SensorHello& m) {
  m.sensor_name = r.str("sensor_name");
  m.scanner = get_scanner(r);
  m.speed = r.finite("speed");
  if (!r.failed() && !(m.speed > 0)) r.bad("speed = " + std::to_string(m.speed) + ": must be > 0");
  m.has_truth = r.boolean("has_truth");
  m.frames = r.u64();
  m.next_frame = r.u64();
}

void put(Writer& w, const ControllerHello& m) { w.str(m.node_name, "node_name"); }
void get(Reader& r, ControllerHello& m) { m.node_name = r.str("node_name"); }

void put(Writer& w, const FrameStart& m) {
  w.u64(m.info.frame);
  w.u8(static_cast<std::uint8_t>(m.info.kind));
  w.boolean(m.info.plan_fallback);
  w.boolean(m.info.instant);
  w.f64(m.info.start_time_s);
  put_plan(w, m.info.plan);
  put_pose(w, m.info.odometry);
}
void get(Reader& r, FrameStart& m) {
  m.info.frame = r.u64();
  m.info.kind = get_kind(r, "kind");
  m.info.plan_fallback = r.boolean("plan_fallback");
  m.info.instant = r.boolean("instant");
  m.info.start_time_s = r.finite("start_time_s");
  m.info.plan = get_plan(r);
  m.info.odometry = get_pose(r, "odometry");
  if (!r.failed() && m.info.kind != kind_of_frame(m.info.frame)) {
    r.bad("kind " + std::string(to_string(m.info.kind)) + " of frame " +
          std::to_string(m.info.frame) + ": even frames are uniform, odd zoomed");
  }
  if (!r.failed() && m.info.plan_fallback && m.info.kind != FrameKind::zoomed) {
    r.bad("plan_fallback set on a uniform slot");
  }
}

constexpr std::uint8_t kSampleValid = 1, kSampleHasTruth = 2, kSampleMoving = 4;

void put(Writer& w, const SampleBatch& m) {
  if (m.samples.size() > w.limits().max_samples_per_batch) {
    w.fail("sample_batch: " + std::to_string(m.samples.size()) + " samples exceed the limit " +
           std::to_string(w.limits().max_samples_per_batch));
    return;
  }
  w.u64(m.frame);
  w.u32(static_cast<std::uint32_t>(m.samples.size()));
  std::uint8_t* p = w.grow(m.samples.size() * kSampleBytes);
  for (const Sample& s : m.samples) {
    p = store(p, s.time_s);
    p = store(p, s.line);
    p = store(p, s.index);
    p = store(p, s.azimuth_rad);
    p = store(p, s.elevation_rad);
    p = store(p, s.range_m);
    p = store(p, s.intensity);
    const std::uint8_t flags = (s.valid ? kSampleValid : 0) | (s.has_truth ? kSampleHasTruth : 0) |
                               (s.truth_moving ? kSampleMoving : 0);
    p = store(p, flags);
    p = store(p, s.truth_object);
  }
}
void get(Reader& r, SampleBatch& m) {
  m.frame = r.u64();
  const std::uint32_t n = r.count("count", r.u32(), r.limits().max_samples_per_batch);
  if (r.failed()) return;
  if (r.remaining() != static_cast<std::size_t>(n) * kSampleBytes) {
    r.fail(r.remaining() < static_cast<std::size_t>(n) * kSampleBytes
               ? DecodeErrorCode::truncated
               : DecodeErrorCode::trailing_bytes,
           "count " + std::to_string(n) + " needs " + std::to_string(n * kSampleBytes) +
               " sample bytes, payload has " + std::to_string(r.remaining()));
    return;
  }
  const std::uint8_t* p = r.take(static_cast<std::size_t>(n) * kSampleBytes);
  m.samples.resize(n);
  const auto frame32 = static_cast<std::uint32_t>(m.frame);
  for (std::uint32_t i = 0; i < n; ++i, p += kSampleBytes) {
    Sample& s = m.samples[i];
    s.frame = frame32;
    s.time_s = load<double>(p);
    s.line = load<std::uint16_t>(p + 8);
    s.index = load<std::uint16_t>(p + 10);
    s.azimuth_rad = load<float>(p + 12);
    s.elevation_rad = load<float>(p + 16);
    s.range_m = load<float>(p + 20);
    s.intensity = load<float>(p + 24);
    const std::uint8_t flags = p[28];
    s.truth_object = load<std::int16_t>(p + 29);
    s.valid = (flags & kSampleValid) != 0;
    s.has_truth = (flags & kSampleHasTruth) != 0;
    s.truth_moving = (flags & kSampleMoving) != 0;
    const char* problem = nullptr;
    if (flags & ~(kSampleValid | kSampleHasTruth | kSampleMoving))
      problem = "unknown flag bits";
    else if (!std::isfinite(s.time_s))
      problem = "time_s is not finite";
    else if (!std::isfinite(s.azimuth_rad) || !std::isfinite(s.elevation_rad))
      problem = "angles are not finite";
    else if (s.valid && !(std::isfinite(s.range_m) && s.range_m > 0.0f))
      problem = "valid sample without a finite positive range";
    else if (s.valid && !(s.intensity >= 0.0f && s.intensity <= 1.0f))
      problem = "valid sample with intensity outside [0, 1]";
    else if (!s.valid && (s.range_m != 0.0f || s.intensity != 0.0f))
      problem = "invalid sample with nonzero range or intensity";
    else if (s.truth_object < kNoObject)
      problem = "truth_object below -1";
    if (problem) {
      r.bad("sample " + std::to_string(i) + ": " + problem);
      return;
    }
  }
}

void put(Writer& w, const FrameEnd& m) {
  w.u64(m.frame);
  w.u32(m.sample_count);
  w.f64(m.end_time_s);
}
void get(Reader& r, FrameEnd& m) {
  m.frame = r.u64();
  m.sample_count = r.u32();
  m.end_time_s = r.finite("end_time_s");
}

void put(Writer& w, const MirrorPlanMessage& m) {
  w.u64(m.target_frame);
  put_plan(w, m.plan);
}
void get(Reader& r, MirrorPlanMessage& m) {
  m.target_frame = r.u64();
  m.plan = get_plan(r);
}

void put(Writer& w, const PlanAck& m) {
  w.u64(m.sequence);
  w.u64(m.target_frame);
  w.f64(m.latency_ms);
  w.f64(m.slack_ms);
}
void get(Reader& r, PlanAck& m) {
  m.sequence = r.u64();
  m.target_frame = r.u64();
  m.latency_ms = r.finite("latency_ms");
  m.slack_ms = r.finite("slack_ms");
}

void put(Writer& w, const PlanRejected& m) {
  w.u64(m.sequence);
  w.u64(m.target_frame);
  w.u8(static_cast<std::uint8_t>(m.code));
  w.str(m.reason, "reason");
}
void get(Reader& r, PlanRejected& m) {
  m.sequence = r.u64();
  m.target_frame = r.u64();
  const std::uint8_t code = r.u8();
  if (!r.failed() && (code < 1 || code > 5)) {
    r.bad("code = " + std::to_string(code) + ": must be 1..5");
  }
  m.code = static_cast<PlanRejectReason>(code);
  m.reason = r.str("reason");
}

void put(Writer& w, const ControllerRefused& m) { w.str(m.reason, "reason"); }
void get(Reader& r, ControllerRefused& m) { m.reason = r.str("reason"); }

void put(Writer& w, const NodeHello& m) {
  w.str(m.node_name, "node_name");
  w.boolean(m.sensor_connected);
  put_scanner(w, m.scanner);
}
void get(Reader& r, NodeHello& m) {
  m.node_name = r.str("node_name");
  m.sensor_connected = r.boolean("sensor_connected");
  m.scanner = get_scanner(r);
}

void put(Writer& w, const Subscribe& m) {
  w.str(m.client_name, "client_name");
  w.u8(m.streams);
}
void get(Reader& r, Subscribe& m) {
  m.client_name = r.str("client_name");
  m.streams = r.u8();
  if (!r.failed() && (m.streams & ~kStreamAll)) {
    r.bad("streams = " + std::to_string(m.streams) + ": only bits 0..2 are defined");
  }
}

constexpr std::uint8_t kHasTruth = 1, kHasMissing = 2;

void put_range_frame_tail(Writer& w, const RangeFrame& m) {
  const Frame& f = m.frame;
  const int rows = f.range_m.rows, cols = f.range_m.cols;
  w.u64(f.number);
  w.u8(static_cast<std::uint8_t>(f.kind));
  w.boolean(f.plan_fallback);
  w.f64(f.start_time_s);
  w.f64(f.end_time_s);
  put_plan(w, f.plan);
  w.boolean(f.complete);
  w.u64(f.missing_samples);
  put_pose(w, f.odometry);
  put_input_state(w, m.input);
  if (f.row_elevation_rad.size() != static_cast<std::size_t>(rows) ||
      f.col_azimuth_rad.size() != static_cast<std::size_t>(cols)) {
    w.fail("range_frame: row/column angles do not match the " + std::to_string(rows) + " x " +
           std::to_string(cols) + " grid");
    return;
  }
  w.u32(static_cast<std::uint32_t>(rows));
  w.u32(static_cast<std::uint32_t>(cols));
  const bool missing = !f.missing.empty();
  w.u8((f.has_truth() ? kHasTruth : 0) | (missing ? kHasMissing : 0));
  w.array(f.row_elevation_rad.data(), f.row_elevation_rad.size());
  w.array(f.col_azimuth_rad.data(), f.col_azimuth_rad.size());
  put_image(w, f.range_m, rows, cols, "range_m");
  put_image(w, f.intensity, rows, cols, "intensity");
  put_image(w, f.valid, rows, cols, "valid");
  if (f.has_truth()) put_image(w, f.truth, rows, cols, "truth");
  if (missing) put_image(w, f.missing, rows, cols, "missing");
}
void put(Writer& w, const RangeFrame& m) {
  w.u64(m.dropped_for_client);
  w.u64(m.ready_ns);
  put_range_frame_tail(w, m);
}
void get(Reader& r, RangeFrame& m) {
  Frame& f = m.frame;
  m.dropped_for_client = r.u64();
  m.ready_ns = r.u64();
  f.number = r.u64();
  f.kind = get_kind(r, "kind");
  f.plan_fallback = r.boolean("plan_fallback");
  f.start_time_s = r.finite("start_time_s");
  f.end_time_s = r.finite("end_time_s");
  f.plan = get_plan(r);
  f.complete = r.boolean("complete");
  f.missing_samples = r.u64();
  f.odometry = get_pose(r, "odometry");
  m.input = get_input_state(r);
  if (!r.failed() && f.kind != kind_of_frame(f.number)) {
    r.bad("kind " + std::string(to_string(f.kind)) + " of frame " + std::to_string(f.number) +
          ": even frames are uniform, odd zoomed");
  }
  const GridSize g = get_grid(r, "grid");
  const std::uint8_t flags = r.u8();
  if (r.failed()) return;
  if (flags & ~(kHasTruth | kHasMissing)) {
    r.bad("image flags = " + std::to_string(flags) + ": only bits 0..1 are defined");
    return;
  }
  const std::uint64_t cells =
      static_cast<std::uint64_t>(g.rows) * static_cast<std::uint64_t>(g.cols);
  const std::uint64_t images = 9 + ((flags & kHasTruth) ? 1 : 0) + ((flags & kHasMissing) ? 1 : 0);
  if (r.remaining() != 8ull * static_cast<std::uint64_t>(g.rows + g.cols) + images * cells) {
    r.fail(r.remaining() < 8ull * static_cast<std::uint64_t>(g.rows + g.cols) + images * cells
               ? DecodeErrorCode::truncated
               : DecodeErrorCode::trailing_bytes,
           "grid " + std::to_string(g.rows) + " x " + std::to_string(g.cols) + " needs " +
               std::to_string(8ull * static_cast<std::uint64_t>(g.rows + g.cols) + images * cells) +
               " image bytes, payload has " + std::to_string(r.remaining()));
    return;
  }
  f.row_elevation_rad = get_angles(r, g.rows, "row_elevation_rad");
  f.col_azimuth_rad = get_angles(r, g.cols, "col_azimuth_rad");
  if (r.failed()) return;
  f.range_m = get_image<float>(r, g.rows, g.cols);
  f.intensity = get_image<float>(r, g.rows, g.cols);
  f.valid = get_image<std::uint8_t>(r, g.rows, g.cols);
  if (flags & kHasTruth) f.truth = get_image<std::uint8_t>(r, g.rows, g.cols);
  if (flags & kHasMissing) f.missing = get_image<std::uint8_t>(r, g.rows, g.cols);
  if (r.failed()) return;
  std::uint64_t missing_cells = 0;
  for (int y = 0; y < g.rows; ++y) {
    const float* range = f.range_m.ptr<float>(y);
    const float* intensity = f.intensity.ptr<float>(y);
    const std::uint8_t* valid = f.valid.ptr<std::uint8_t>(y);
    const std::uint8_t* truth = f.truth.empty() ? nullptr : f.truth.ptr<std::uint8_t>(y);
    const std::uint8_t* missing = f.missing.empty() ? nullptr : f.missing.ptr<std::uint8_t>(y);
    for (int x = 0; x < g.cols; ++x) {
      const char* problem = nullptr;
      if (valid[x] != 0 && valid[x] != 255)
        problem = "valid must be 0 or 255";
      else if (valid[x] == 255 && !(std::isfinite(range[x]) && range[x] > 0.0f))
        problem = "valid cell without a finite positive range";
      else if (valid[x] == 0 && range[x] != 0.0f)
        problem = "invalid cell with a nonzero range";
      else if (!std::isfinite(intensity[x]))
        problem = "intensity is not finite";
      else if (truth && truth[x] != kTruthBackground && truth[x] != kTruthUnknown &&
               truth[x] != kTruthMoving)
        problem = "truth must be 0, 170 or 255";
      else if (missing && missing[x] != 0 && missing[x] != 255)
        problem = "missing must be 0 or 255";
      if (problem) {
        r.bad("cell (" + std::to_string(y) + ", " + std::to_string(x) + "): " + problem);
        return;
      }
      if (missing && missing[x] == 255) ++missing_cells;
    }
  }
  if (f.complete && (f.missing_samples != 0 || !f.missing.empty())) {
    r.bad("a complete frame with missing samples");
  } else if (!f.complete && f.missing_samples == 0) {
    r.bad("an incomplete frame without missing samples");
  } else if (!f.missing.empty() && missing_cells != f.missing_samples) {
    r.bad("missing_samples = " + std::to_string(f.missing_samples) + " but the mask marks " +
          std::to_string(missing_cells) + " cells");
  }
}

void put(Writer& w, const SaliencyMessage& m) {
  const SaliencyMap& s = m.map;
  w.u64(s.frame);
  w.f64(s.compute_ms);
  if (s.row_elevation_rad.size() != static_cast<std::size_t>(s.saliency.rows)) {
    w.fail("saliency: row_elevation_rad does not match the map's rows");
    return;
  }
  w.u32(static_cast<std::uint32_t>(s.saliency.rows));
  w.u32(static_cast<std::uint32_t>(s.saliency.cols));
  w.array(s.row_elevation_rad.data(), s.row_elevation_rad.size());
  put_image(w, s.saliency, s.saliency.rows, s.saliency.cols, "saliency");
}
void get(Reader& r, SaliencyMessage& m) {
  SaliencyMap& s = m.map;
  s.frame = r.u64();
  s.compute_ms = r.finite("compute_ms");
  if (!r.failed() && s.compute_ms < 0) r.bad("compute_ms is negative");
  const GridSize g = get_grid(r, "saliency");
  if (r.failed()) return;
  const std::uint64_t need =
      8ull * static_cast<std::uint64_t>(g.rows) +
      4ull * static_cast<std::uint64_t>(g.rows) * static_cast<std::uint64_t>(g.cols);
  if (r.remaining() != need) {
    r.fail(r.remaining() < need ? DecodeErrorCode::truncated : DecodeErrorCode::trailing_bytes,
           "grid needs " + std::to_string(need) + " bytes, payload has " +
               std::to_string(r.remaining()));
    return;
  }
  s.row_elevation_rad = get_angles(r, g.rows, "row_elevation_rad");
  s.saliency = get_image<float>(r, g.rows, g.cols);
  if (r.failed()) return;
  for (int y = 0; y < g.rows; ++y) {
    const float* p = s.saliency.ptr<float>(y);
    for (int x = 0; x < g.cols; ++x) {
      if (!(p[x] >= 0.0f && p[x] <= 1.0f)) {
        r.bad("saliency (" + std::to_string(y) + ", " + std::to_string(x) + ") outside [0, 1]");
        return;
      }
    }
  }
}

void put(Writer& w, const RegionOfInterest& m) {
  w.u64(m.uniform_frame);
  w.u64(m.target_frame);
  w.u64(m.plan_sequence);
  w.u8(static_cast<std::uint8_t>(m.source));
  w.boolean(m.salient);
  w.boolean(m.plan_sent);
  if (m.regions.size() > w.limits().max_regions) {
    w.fail("region_of_interest: too many regions");
    return;
  }
  w.u32(static_cast<std::uint32_t>(m.regions.size()));
  for (const ElevationInterval& i : m.regions) {
    w.f64(i.top_rad);
    w.f64(i.bottom_rad);
  }
}
void get(Reader& r, RegionOfInterest& m) {
  m.uniform_frame = r.u64();
  m.target_frame = r.u64();
  m.plan_sequence = r.u64();
  const std::uint8_t source = r.u8();
  if (!r.failed() && source > 1) r.bad("source = " + std::to_string(source) + ": must be 0 or 1");
  m.source = static_cast<RoiSource>(source);
  m.salient = r.boolean("salient");
  m.plan_sent = r.boolean("plan_sent");
  const std::uint32_t n = r.count("regions", r.u32(), r.limits().max_regions);
  if (!r.fits(n, 16, "regions")) return;
  m.regions.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    m.regions[i].top_rad = r.finite("regions.top_rad");
    m.regions[i].bottom_rad = r.finite("regions.bottom_rad");
    if (!r.failed() && m.regions[i].top_rad < m.regions[i].bottom_rad) {
      r.bad("region " + std::to_string(i) + ": top_rad below bottom_rad");
    }
  }
}

void put(Writer& w, const UserInput& m) {
  w.u32(m.request_id);
  w.u8(static_cast<std::uint8_t>(m.kind));
  switch (m.kind) {
    case UserInputKind::set_attention:
      w.str(m.algorithm, "algorithm");
      if (m.parameters.size() > w.limits().max_parameters) {
        w.fail("user_input: too many parameters");
        return;
      }
      w.u16(static_cast<std::uint16_t>(m.parameters.size()));
      for (const Parameter& p : m.parameters) {
        w.str(p.name, "parameter name");
        w.f64(p.value);
      }
      break;
    case UserInputKind::set_heuristics:
      w.boolean(m.heuristics);
      break;
    case UserInputKind::roi_band:
      w.f64(m.band.top_rad);
      w.f64(m.band.bottom_rad);
      w.u32(m.frames);
      break;
    case UserInputKind::withdraw:
      break;
  }
}
void get(Reader& r, UserInput& m) {
  m.request_id = r.u32();
  if (!r.failed() && m.request_id == 0) r.bad("request_id must be > 0");
  const std::uint8_t kind = r.u8();
  if (r.failed()) return;
  if (kind < 1 || kind > 4) {
    r.bad("kind = " + std::to_string(kind) + ": must be 1..4");
    return;
  }
  m.kind = static_cast<UserInputKind>(kind);
  switch (m.kind) {
    case UserInputKind::set_attention: {
      m.algorithm = r.str("algorithm");
      if (!r.failed() && m.algorithm.empty()) r.bad("algorithm is empty");
      const std::uint32_t n = r.count("parameters", r.u16(), r.limits().max_parameters);
      if (r.failed()) return;
      m.parameters.resize(n);
      for (Parameter& p : m.parameters) {
        p.name = r.str("parameter name");
        p.value = r.finite("parameter value");
        if (!r.failed() && p.name.empty()) r.bad("parameter name is empty");
      }
      break;
    }
    case UserInputKind::set_heuristics:
      m.heuristics = r.boolean("heuristics");
      break;
    case UserInputKind::roi_band:
      m.band.top_rad = r.finite("band.top_rad");
      m.band.bottom_rad = r.finite("band.bottom_rad");
      m.frames = r.u32();
      if (!r.failed() && !(m.band.top_rad > m.band.bottom_rad)) {
        r.bad("band: top_rad must be above bottom_rad");
      }
      break;
    case UserInputKind::withdraw:
      break;
  }
}

void put(Writer& w, const UserInputReply& m) {
  w.u32(m.request_id);
  w.boolean(m.accepted);
  w.str(m.reason, "reason");
}
void get(Reader& r, UserInputReply& m) {
  m.request_id = r.u32();
  m.accepted = r.boolean("accepted");
  m.reason = r.str("reason");
}

void put(Writer& w, const InputInForce& m) { put_input_state(w, m.state); }
void get(Reader& r, InputInForce& m) { m.state = get_input_state(r); }

template <class T>
DecodeResult decode_as(std::span<const std::uint8_t> payload, const char* what,
                       const Limits& limits) {
  Reader r(payload, what, limits);
  T message;
  get(r, message);
  r.finish();
  DecodeResult result;
  if (r.failed()) {
    result.error = r.error();
  } else {
    result.message.emplace(std::move(message));
  }
  return result;
}

void write_header(std::uint8_t* p, MessageType type, std::uint32_t length, std::uint32_t crc) {
  std::uint8_t* q = store(p, kMagic);
  q = store(q, kProtocolVersion);
  q = store(q, static_cast<std::uint8_t>(type));
  q = store(q, std::uint16_t{0});
  q = store(q, length);
  q = store(q, crc);
  store(q, crc32(std::span<const std::uint8_t>(p, 16)));
}

}  // namespace

std::uint32_t Limits::max_payload(MessageType type) const noexcept {
  switch (type) {
    case MessageType::sample_batch:
      return static_cast<std::uint32_t>(std::min<std::uint64_t>(
          12 + std::uint64_t{max_samples_per_batch} * kSampleBytes, max_image_payload));
    case MessageType::range_frame:
    case MessageType::saliency:
      return max_image_payload;
    default:
      return is_message_type(static_cast<std::uint8_t>(type)) ? max_control_payload : 0;
  }
}

const char* to_string(DecodeErrorCode code) noexcept {
  switch (code) {
    case DecodeErrorCode::bad_magic:
      return "bad_magic";
    case DecodeErrorCode::bad_header_crc:
      return "bad_header_crc";
    case DecodeErrorCode::unsupported_version:
      return "unsupported_version";
    case DecodeErrorCode::unknown_type:
      return "unknown_type";
    case DecodeErrorCode::bad_flags:
      return "bad_flags";
    case DecodeErrorCode::oversized:
      return "oversized";
    case DecodeErrorCode::bad_payload_crc:
      return "bad_payload_crc";
    case DecodeErrorCode::truncated:
      return "truncated";
    case DecodeErrorCode::trailing_bytes:
      return "trailing_bytes";
    case DecodeErrorCode::bad_field:
      return "bad_field";
    case DecodeErrorCode::limit_exceeded:
      return "limit_exceeded";
  }
  return "unknown";
}

std::uint32_t crc32(std::span<const std::uint8_t> bytes) noexcept {
  uLong crc = ::crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths; feed in pieces so any span size works.
  const std::uint8_t* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const uInt n = static_cast<uInt>(std::min<std::size_t>(left, 1u << 30));
    crc = ::crc32(crc, p, n);
    p += n;
    left -= n;
  }
  return static_cast<std::uint32_t>(crc);
}

bool encode(const Message& message, std::vector<std::uint8_t>& out, const Limits& limits,
            std::string* why) {
  const std::size_t start = out.size();
  out.resize(start + kHeaderBytes);
  Writer w(out, limits);
  std::visit([&w](const auto& m) { put(w, m); }, message);
  const MessageType type = type_of(message);
  const std::size_t length = out.size() - start - kHeaderBytes;
  if (!w.failed() && length > limits.max_payload(type)) {
    w.fail(std::string(to_string(type)) + ": payload of " + std::to_string(length) +
           " bytes exceeds the limit " + std::to_string(limits.max_payload(type)));
  }
  if (w.failed()) {
    if (why) *why = w.error();
    out.resize(start);
    return false;
  }
  const std::uint32_t crc =
      crc32(std::span<const std::uint8_t>(out.data() + start + kHeaderBytes, length));
  write_header(out.data() + start, type, static_cast<std::uint32_t>(length), crc);
  return true;
}

std::vector<std::uint8_t> encode(const Message& message, const Limits& limits) {
  std::vector<std::uint8_t> out;
  std::string why;
  if (!encode(message, out, limits, &why)) throw std::invalid_argument("encode: " + why);
  return out;
}

bool encode_range_frame_tail(const RangeFrame& message, SharedRangeFrame& out, const Limits& limits,
                             std::string* why) {
  out.tail.clear();
  Writer w(out.tail, limits);
  put_range_frame_tail(w, message);
  if (!w.failed() && out.tail.size() + 16 > limits.max_payload(MessageType::range_frame)) {
    w.fail("range_frame: payload of " + std::to_string(out.tail.size() + 16) +
           " bytes exceeds the limit");
  }
  if (w.failed()) {
    if (why) *why = w.error();
    out.tail.clear();
    return false;
  }
  out.tail_crc = crc32(out.tail);
  return true;
}

std::array<std::uint8_t, kRangeFramePrefixBytes> range_frame_prefix(
    const SharedRangeFrame& shared, std::uint64_t dropped_for_client, std::uint64_t ready_ns) {
  std::array<std::uint8_t, kRangeFramePrefixBytes> out{};
  std::uint8_t* fields = out.data() + kHeaderBytes;
  store(store(fields, dropped_for_client), ready_ns);
  const std::uint32_t prefix_crc = crc32(std::span<const std::uint8_t>(fields, 16));
  const auto crc = static_cast<std::uint32_t>(
      ::crc32_combine(prefix_crc, shared.tail_crc, static_cast<z_off_t>(shared.tail.size())));
  write_header(out.data(), MessageType::range_frame,
               static_cast<std::uint32_t>(16 + shared.tail.size()), crc);
  return out;
}

HeaderResult parse_header(std::span<const std::uint8_t> bytes, const Limits& limits) {
  HeaderResult result;
  auto fail = [&](DecodeErrorCode code, std::string why) {
    result.error = DecodeError{code, "header: " + std::move(why)};
    return result;
  };
  if (bytes.size() < kHeaderBytes) {
    return fail(DecodeErrorCode::truncated, std::to_string(bytes.size()) + " bytes, a header has " +
                                                std::to_string(kHeaderBytes));
  }
  const std::uint8_t* p = bytes.data();
  if (load<std::uint32_t>(p) != kMagic) return fail(DecodeErrorCode::bad_magic, "no magic");
  const std::uint32_t header_crc = load<std::uint32_t>(p + 16);
  if (crc32(bytes.first(16)) != header_crc) {
    return fail(DecodeErrorCode::bad_header_crc, "header CRC mismatch");
  }
  Header h;
  h.version = p[4];
  const std::uint8_t type = p[5];
  h.flags = load<std::uint16_t>(p + 6);
  h.payload_length = load<std::uint32_t>(p + 8);
  h.payload_crc = load<std::uint32_t>(p + 12);
  if (h.version != kProtocolVersion) {
    return fail(DecodeErrorCode::unsupported_version, "version " + std::to_string(h.version) +
                                                          ", this program speaks " +
                                                          std::to_string(kProtocolVersion));
  }
  if (!is_message_type(type)) {
    return fail(DecodeErrorCode::unknown_type, "unknown type " + std::to_string(type));
  }
  h.type = static_cast<MessageType>(type);
  if (h.flags != 0) {
    return fail(DecodeErrorCode::bad_flags, "flags = " + std::to_string(h.flags) + ", must be 0");
  }
  if (h.payload_length > limits.max_payload(h.type)) {
    return fail(DecodeErrorCode::oversized,
                std::string(to_string(h.type)) + " payload of " + std::to_string(h.payload_length) +
                    " bytes exceeds the limit " + std::to_string(limits.max_payload(h.type)));
  }
  result.header = h;
  return result;
}

DecodeResult decode_payload(MessageType type, std::span<const std::uint8_t> payload,
                            const Limits& limits) {
  switch (type) {
    case MessageType::sensor_hello:
      return decode_as<SensorHello>(payload, "sensor_hello", limits);
    case MessageType::controller_hello:
      return decode_as<ControllerHello>(payload, "controller_hello", limits);
    case MessageType::frame_start:
      return decode_as<FrameStart>(payload, "frame_start", limits);
    case MessageType::sample_batch:
      return decode_as<SampleBatch>(payload, "sample_batch", limits);
    case MessageType::frame_end:
      return decode_as<FrameEnd>(payload, "frame_end", limits);
    case MessageType::mirror_plan:
      return decode_as<MirrorPlanMessage>(payload, "mirror_plan", limits);
    case MessageType::plan_ack:
      return decode_as<PlanAck>(payload, "plan_ack", limits);
    case MessageType::plan_rejected:
      return decode_as<PlanRejected>(payload, "plan_rejected", limits);
    case MessageType::controller_refused:
      return decode_as<ControllerRefused>(payload, "controller_refused", limits);
    case MessageType::node_hello:
      return decode_as<NodeHello>(payload, "node_hello", limits);
    case MessageType::subscribe:
      return decode_as<Subscribe>(payload, "subscribe", limits);
    case MessageType::range_frame:
      return decode_as<RangeFrame>(payload, "range_frame", limits);
    case MessageType::saliency:
      return decode_as<SaliencyMessage>(payload, "saliency", limits);
    case MessageType::region_of_interest:
      return decode_as<RegionOfInterest>(payload, "region_of_interest", limits);
    case MessageType::user_input:
      return decode_as<UserInput>(payload, "user_input", limits);
    case MessageType::user_input_reply:
      return decode_as<UserInputReply>(payload, "user_input_reply", limits);
    case MessageType::input_in_force:
      return decode_as<InputInForce>(payload, "input_in_force", limits);
  }
  DecodeResult result;
  result.error = {DecodeErrorCode::unknown_type,
                  "unknown type " + std::to_string(static_cast<int>(type))};
  return result;
}

DecodeResult decode(std::span<const std::uint8_t> bytes, const Limits& limits) {
  DecodeResult result;
  const HeaderResult h = parse_header(bytes, limits);
  if (!h.header) {
    result.error = h.error;
    return result;
  }
  const std::size_t total = kHeaderBytes + h.header->payload_length;
  if (bytes.size() != total) {
    result.error = {
        bytes.size() < total ? DecodeErrorCode::truncated : DecodeErrorCode::trailing_bytes,
        std::string(to_string(h.header->type)) + ": frame of " + std::to_string(total) +
            " bytes, given " + std::to_string(bytes.size())};
    return result;
  }
  const auto payload = bytes.subspan(kHeaderBytes);
  if (crc32(payload) != h.header->payload_crc) {
    result.error = {DecodeErrorCode::bad_payload_crc,
                    std::string(to_string(h.header->type)) + ": payload CRC mismatch"};
    return result;
  }
  return decode_payload(h.header->type, payload, limits);
}

// ------------------------------------------------------------------------------ StreamDecoder

StreamDecoder::StreamDecoder(const Limits& limits) : limits_(limits) {}

void StreamDecoder::feed(std::span<const std::uint8_t> bytes) {
  if (fatal_ || bytes.empty()) return;
  if (begin_ > 0 && (begin_ == buffer_.size() || begin_ >= (64u << 10))) {
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(begin_));
    begin_ = 0;
  }
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
}

void StreamDecoder::reset() {
  buffer_.clear();
  begin_ = 0;
  fatal_.reset();
  resyncing_ = false;
  pending_garbage_ = 0;
}

std::size_t StreamDecoder::skip_to_magic(std::size_t from) {
  static constexpr std::uint8_t kMagicBytes[4] = {'F', 'O', 'V', 'A'};
  const auto first =
      buffer_.begin() + static_cast<std::ptrdiff_t>(std::min(begin_ + from, buffer_.size()));
  const auto found =
      std::search(first, buffer_.end(), std::begin(kMagicBytes), std::end(kMagicBytes));
  std::size_t next;
  if (found != buffer_.end()) {
    next = static_cast<std::size_t>(found - buffer_.begin());
  } else {
    // Keep a tail that may be the start of a magic split across chunks.
    next = std::max(begin_ + std::min(from, buffer_.size() - begin_),
                    buffer_.size() >= 3 ? buffer_.size() - 3 : 0);
  }
  const std::size_t dropped = next - begin_;
  begin_ = next;
  skipped_ += dropped;
  return dropped;
}

StreamDecoder::Event StreamDecoder::next() {
  Event event;
  if (fatal_) {
    event.kind = Event::Kind::fatal;
    event.error = *fatal_;
    return event;
  }
  auto error = [&](DecodeError e) {
    ++errors_;
    event.kind = Event::Kind::error;
    event.error = std::move(e);
    return event;
  };
  for (;;) {
    const std::size_t available = buffer_.size() - begin_;
    if (available < 4) break;
    const std::uint8_t* p = buffer_.data() + begin_;
    if (load<std::uint32_t>(p) != kMagic) {
      // Bytes after an error already reported are part of it; others are a garbage run,
      // reported once when it ends (at the next magic).
      const std::size_t n = skip_to_magic(1);
      if (!resyncing_) pending_garbage_ += n;
      continue;
    }
    if (pending_garbage_ > 0) {
      const std::size_t n = pending_garbage_;
      pending_garbage_ = 0;
      return error({DecodeErrorCode::bad_magic,
                    "skipped " + std::to_string(n) + " bytes that were not a message header"});
    }
    if (available < kHeaderBytes) break;
    const HeaderResult h = parse_header(std::span<const std::uint8_t>(p, kHeaderBytes), limits_);
    if (!h.header) {
      if (h.error.code == DecodeErrorCode::unsupported_version ||
          h.error.code == DecodeErrorCode::oversized) {
        ++errors_;
        fatal_ = h.error;
        fatal_->reason += " (connection must be closed)";
        event.kind = Event::Kind::fatal;
        event.error = *fatal_;
        return event;
      }
      skip_to_magic(1);
      resyncing_ = true;
      DecodeError e = h.error;
      e.reason += " (resynchronised on the next magic)";
      return error(std::move(e));
    }
    const std::size_t total = kHeaderBytes + h.header->payload_length;
    if (available < total) break;
    const auto payload = std::span<const std::uint8_t>(p + kHeaderBytes, h.header->payload_length);
    if (crc32(payload) != h.header->payload_crc) {
      skip_to_magic(1);
      resyncing_ = true;
      return error({DecodeErrorCode::bad_payload_crc,
                    std::string(to_string(h.header->type)) +
                        ": payload CRC mismatch (resynchronised on the next magic)"});
    }
    resyncing_ = false;
    DecodeResult decoded = decode_payload(h.header->type, payload, limits_);
    begin_ += total;
    if (!decoded.ok()) {
      DecodeError e = std::move(decoded.error);
      e.reason += " (message skipped)";
      return error(std::move(e));
    }
    ++messages_;
    event.kind = Event::Kind::message;
    event.message = std::move(decoded.message);
    return event;
  }
  event.kind = Event::Kind::need_more;
  return event;
}

}  // namespace fovea::protocol
