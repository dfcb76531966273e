#include "fovea/viewer/snapshot.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

namespace fovea::viewer {
namespace {

using nlohmann::json;

void require_same_size(const char* what, const cv::Mat& a, const cv::Mat& mask) {
  if (!mask.empty() && mask.size() != a.size()) {
    throw std::invalid_argument(std::string(what) + ": the validity mask is " +
                                std::to_string(mask.cols) + "x" + std::to_string(mask.rows) +
                                ", the image " + std::to_string(a.cols) + "x" +
                                std::to_string(a.rows));
  }
}

std::vector<std::uint8_t> make_lut(int colormap, bool reversed) {
  cv::Mat1b ramp(1, 256);
  for (int i = 0; i < 256; ++i) ramp(0, i) = static_cast<std::uint8_t>(reversed ? 255 - i : i);
  cv::Mat3b bgr;
  cv::applyColorMap(ramp, bgr, colormap);
  std::vector<std::uint8_t> rgb(768);
  for (int i = 0; i < 256; ++i) {
    const cv::Vec3b c = bgr(0, i);
    rgb[3 * i] = c[2];
    rgb[3 * i + 1] = c[1];
    rgb[3 * i + 2] = c[0];
  }
  return rgb;
}

// ---- Section layout (docs/viewer.md) --------------------------------------------------------
// header:  "FOVS" | u16 version | u16 section count | u32 total bytes
// section: tag[4] | u8 type | u8 0 | u16 0 | u32 width | u32 height | u32 bytes | data, padded
//          with zeros to a multiple of 4 bytes (so float32 data stays aligned in the page)
enum class SectionType : std::uint8_t { json = 1, plane8 = 2, f32 = 3, bytes = 4 };
constexpr std::size_t kHeaderBytes = 12;
constexpr std::size_t kSectionHeaderBytes = 20;

class Writer {
 public:
  Writer() { out_.resize(kHeaderBytes); }

  void section(const char (&tag)[5], SectionType type, std::uint32_t width, std::uint32_t height,
               const void* data, std::size_t bytes) {
    out_.insert(out_.end(), tag, tag + 4);
    out_.push_back(static_cast<std::uint8_t>(type));
    out_.push_back(0);
    put16(0);
    put32(width);
    put32(height);
    put32(static_cast<std::uint32_t>(bytes));
    const auto* p = static_cast<const std::uint8_t*>(data);
    if (bytes > 0) out_.insert(out_.end(), p, p + bytes);
    while (out_.size() % 4 != 0) out_.push_back(0);
    ++sections_;
  }
  void plane(const char (&tag)[5], const Plane8& p) {
    if (p.empty() || p.width <= 0 || p.height <= 0 ||
        p.data.size() != static_cast<std::size_t>(p.width) * static_cast<std::size_t>(p.height)) {
      return;
    }
    section(tag, SectionType::plane8, static_cast<std::uint32_t>(p.width),
            static_cast<std::uint32_t>(p.height), p.data.data(), p.data.size());
  }
  void floats(const char (&tag)[5], const std::vector<float>& v) {
    section(tag, SectionType::f32, static_cast<std::uint32_t>(v.size()), 1, v.data(),
            v.size() * sizeof(float));
  }
  std::vector<std::uint8_t> finish() {
    const char magic[4] = {'F', 'O', 'V', 'S'};
    std::memcpy(out_.data(), magic, 4);
    set16(4, kSnapshotFormatVersion);
    set16(6, sections_);
    set32(8, static_cast<std::uint32_t>(out_.size()));
    return std::move(out_);
  }

 private:
  void put16(std::uint16_t v) {
    out_.push_back(static_cast<std::uint8_t>(v));
    out_.push_back(static_cast<std::uint8_t>(v >> 8));
  }
  void put32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void set16(std::size_t at, std::uint16_t v) {
    out_[at] = static_cast<std::uint8_t>(v);
    out_[at + 1] = static_cast<std::uint8_t>(v >> 8);
  }
  void set32(std::size_t at, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out_[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
  }
  std::vector<std::uint8_t> out_;
  std::uint16_t sections_ = 0;
};

std::uint16_t get16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint32_t get32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

json frame_meta(const FrameView& f) {
  return {{"number", f.number},
          {"kind", to_string(f.kind)},
          {"complete", f.complete},
          {"plan_fallback", f.plan_fallback},
          {"range_scale_m", f.range_scale_m}};
}

json optional_number(const std::optional<double>& v) {
  return v && std::isfinite(*v) ? json(*v) : json(nullptr);
}

struct RawSection {
  SectionType type;
  std::uint32_t width;
  std::uint32_t height;
  std::span<const std::uint8_t> data;
};

Plane8 to_plane(const RawSection& s) {
  return Plane8{static_cast<int>(s.width), static_cast<int>(s.height),
                std::vector<std::uint8_t>(s.data.begin(), s.data.end())};
}
std::vector<float> to_floats(const RawSection& s) {
  std::vector<float> v(s.width);
  if (!v.empty()) std::memcpy(v.data(), s.data.data(), v.size() * sizeof(float));
  return v;
}

}  // namespace

Plane8 encode_range(const cv::Mat1f& range_m, const cv::Mat1b& valid, double range_scale_m) {
  require_same_size("encode_range", range_m, valid);
  if (!(range_scale_m > 0.0) || !std::isfinite(range_scale_m)) {
    throw std::invalid_argument("encode_range: range_scale_m must be finite and > 0");
  }
  // OpenCV's vectorised conversion: 1 + 254 r / scale, rounded, saturated at 255.
  Plane8 out{range_m.cols, range_m.rows, std::vector<std::uint8_t>(range_m.total())};
  if (out.data.empty()) return out;
  cv::Mat1b levels(range_m.rows, range_m.cols, out.data.data());
  range_m.convertTo(levels, CV_8U, 254.0 / range_scale_m, 1.0);
  // Invalid: masked out, or (without a mask) not > 0; NaN compares false, so NaN is invalid.
  cv::Mat1b ok = valid.empty() ? cv::Mat1b(range_m > 0.0f) : cv::Mat1b(valid != 0);
  if (!valid.empty()) ok &= (range_m >= 0.0f);
  levels.setTo(0, ~ok);
  return out;
}

Plane8 encode_unit(const cv::Mat1f& values, const cv::Mat1b& valid) {
  require_same_size("encode_unit", values, valid);
  Plane8 out{values.cols, values.rows, std::vector<std::uint8_t>(values.total())};
  if (out.data.empty()) return out;
  cv::Mat1b levels(values.rows, values.cols, out.data.data());
  values.convertTo(levels, CV_8U, 255.0);  // rounds, saturates to [0, 255]
  cv::Mat1b bad = values != values;        // NaN
  if (!valid.empty()) bad |= (valid == 0);
  levels.setTo(0, bad);
  return out;
}

Plane8 copy_plane(const cv::Mat1b& image) {
  Plane8 out{image.cols, image.rows, {}};
  out.data.reserve(image.total());
  for (int r = 0; r < image.rows; ++r)
    out.data.insert(out.data.end(), image[r], image[r] + image.cols);
  if (out.data.empty()) out = Plane8{};
  return out;
}

const std::vector<std::uint8_t>& range_lut() {
  static const std::vector<std::uint8_t> lut = make_lut(cv::COLORMAP_TURBO, false);
  return lut;
}
const std::vector<std::uint8_t>& saliency_lut() {
  static const std::vector<std::uint8_t> lut = make_lut(cv::COLORMAP_INFERNO, false);
  return lut;
}

std::vector<std::uint8_t> encode_snapshot(const Snapshot& s) {
  json meta;
  meta["sequence"] = s.sequence;
  meta["source"] = s.source;
  meta["fov_h_rad"] = s.fov_h_rad;
  meta["fov_v_rad"] = s.fov_v_rad;
  meta["az_center_rad"] = s.az_center_rad;
  meta["el_center_rad"] = s.el_center_rad;
  meta["line_period_s"] = s.line_period_s;
  meta["frame_period_s"] = s.frame_period_s;
  meta["latest_frame"] = s.latest_frame;
  meta["uniform"] = s.uniform ? frame_meta(*s.uniform) : json(nullptr);
  meta["zoomed"] = s.zoomed ? frame_meta(*s.zoomed) : json(nullptr);
  meta["salient"] = s.salient;
  json regions = json::array();
  for (const auto& r : s.regions) regions.push_back({r.top_rad, r.bottom_rad});
  meta["regions"] = regions;
  meta["plan_target"] = s.plan_target ? json(*s.plan_target) : json(nullptr);
  meta["increase_achieved"] = optional_number(s.increase_achieved);
  meta["increase_maximum"] = optional_number(s.increase_maximum);
  json stages = json::array();
  for (const auto& t : s.stages)
    stages.push_back({{"name", t.name}, {"ms", t.ms}, {"budget_ms", t.budget_ms}});
  meta["stages"] = stages;
  json counters = json::array();
  for (const auto& c : s.counters) counters.push_back({{"name", c.name}, {"value", c.value}});
  meta["counters"] = counters;
  const ControlState& c = s.control;
  meta["control"] = {{"attention", c.attention},
                     {"heuristics", c.heuristics},
                     {"planner", c.planner},
                     {"threshold", c.threshold},
                     {"sigma_deg", c.sigma_deg},
                     {"margin_deg", c.margin_deg},
                     {"paused", c.paused},
                     {"since_frame", c.since_frame},
                     {"attention_choices", c.attention_choices},
                     {"planner_choices", c.planner_choices}};
  // Replace invalid UTF-8 rather than throw: names come from the host.
  const std::string text = meta.dump(-1, ' ', false, json::error_handler_t::replace);

  Writer w;
  w.section("META", SectionType::json, static_cast<std::uint32_t>(text.size()), 1, text.data(),
            text.size());
  if (s.uniform) {
    w.plane("URNG", s.uniform->range);
    w.plane("UINT", s.uniform->intensity);
    w.plane("UTRU", s.uniform->truth);
    w.floats("UELV", s.uniform->row_elevation_rad);
  }
  if (s.zoomed) {
    w.plane("ZRNG", s.zoomed->range);
    w.plane("ZINT", s.zoomed->intensity);
    w.plane("ZTRU", s.zoomed->truth);
    w.floats("ZELV", s.zoomed->row_elevation_rad);
  }
  w.plane("SALI", s.saliency);
  w.floats("RSCR", s.row_score);
  w.floats("DENS", s.density_per_deg);
  w.floats("PELV", s.plan_elevation_rad);
  const History& h = s.history;
  w.floats("HFRM", h.frame);
  w.floats("HACH", h.achieved);
  w.floats("HMAX", h.maximum);
  w.floats("HREC", h.receiver_ms);
  w.floats("HATT", h.attention_ms);
  w.floats("HPLN", h.planner_ms);
  w.floats("HSCN", h.scan_ms);
  w.section("LRNG", SectionType::bytes, 768, 1, range_lut().data(), 768);
  w.section("LSAL", SectionType::bytes, 768, 1, saliency_lut().data(), 768);
  return w.finish();
}

std::optional<Snapshot> decode_snapshot(std::span<const std::uint8_t> m, std::string* error) {
  auto fail = [&](const std::string& why) -> std::optional<Snapshot> {
    if (error) *error = why;
    return std::nullopt;
  };
  if (m.size() < kHeaderBytes || std::memcmp(m.data(), "FOVS", 4) != 0) {
    return fail("not a fovea snapshot (no FOVS header)");
  }
  if (get16(m.data() + 4) != kSnapshotFormatVersion) {
    return fail("snapshot format version " + std::to_string(get16(m.data() + 4)) + ", expected " +
                std::to_string(kSnapshotFormatVersion));
  }
  if (get32(m.data() + 8) != m.size()) return fail("total length does not match the message");
  const std::uint16_t count = get16(m.data() + 6);
  std::map<std::string, RawSection> sections;
  std::size_t at = kHeaderBytes;
  for (std::uint16_t i = 0; i < count; ++i) {
    if (m.size() - at < kSectionHeaderBytes) return fail("section header past the end");
    const std::string tag(reinterpret_cast<const char*>(m.data() + at), 4);
    const auto type = static_cast<SectionType>(m[at + 4]);
    const std::uint32_t width = get32(m.data() + at + 8);
    const std::uint32_t height = get32(m.data() + at + 12);
    const std::uint32_t bytes = get32(m.data() + at + 16);
    at += kSectionHeaderBytes;
    if (m.size() - at < bytes) return fail("section " + tag + " runs past the end");
    const std::uint64_t expected = type == SectionType::plane8 ? std::uint64_t{width} * height
                                   : type == SectionType::f32 ? std::uint64_t{width} * sizeof(float)
                                                              : std::uint64_t{width};
    if (expected != bytes) return fail("section " + tag + ": size does not match its dimensions");
    sections[tag] = RawSection{type, width, height, m.subspan(at, bytes)};
    at += (bytes + 3) / 4 * 4;
  }
  if (at != m.size()) return fail("bytes after the last section");
  const auto meta_it = sections.find("META");
  if (meta_it == sections.end()) return fail("no META section");
  const auto& md = meta_it->second.data;
  const json meta = json::parse(md.begin(), md.end(), nullptr, false);
  if (meta.is_discarded() || !meta.is_object()) return fail("META is not a JSON object");

  auto plane = [&](const char* tag) {
    const auto it = sections.find(tag);
    return it == sections.end() || it->second.type != SectionType::plane8 ? Plane8{}
                                                                          : to_plane(it->second);
  };
  auto floats = [&](const char* tag) {
    const auto it = sections.find(tag);
    return it == sections.end() || it->second.type != SectionType::f32 ? std::vector<float>{}
                                                                       : to_floats(it->second);
  };
  try {
    Snapshot s;
    s.sequence = meta.at("sequence").get<std::uint64_t>();
    s.source = meta.at("source").get<std::string>();
    s.fov_h_rad = meta.at("fov_h_rad").get<double>();
    s.fov_v_rad = meta.at("fov_v_rad").get<double>();
    s.az_center_rad = meta.at("az_center_rad").get<double>();
    s.el_center_rad = meta.at("el_center_rad").get<double>();
    s.line_period_s = meta.at("line_period_s").get<double>();
    s.frame_period_s = meta.at("frame_period_s").get<double>();
    s.latest_frame = meta.at("latest_frame").get<std::uint64_t>();
    auto frame = [&](const json& j, const char* prefix) {
      FrameView f;
      f.number = j.at("number").get<std::uint64_t>();
      f.kind = j.at("kind").get<std::string>() == "zoomed" ? FrameKind::zoomed : FrameKind::uniform;
      f.complete = j.at("complete").get<bool>();
      f.plan_fallback = j.at("plan_fallback").get<bool>();
      f.range_scale_m = j.at("range_scale_m").get<double>();
      const std::string p(prefix);
      f.range = plane((p + "RNG").c_str());
      f.intensity = plane((p + "INT").c_str());
      f.truth = plane((p + "TRU").c_str());
      f.row_elevation_rad = floats((p + "ELV").c_str());
      return f;
    };
    if (!meta.at("uniform").is_null()) s.uniform = frame(meta.at("uniform"), "U");
    if (!meta.at("zoomed").is_null()) s.zoomed = frame(meta.at("zoomed"), "Z");
    s.salient = meta.at("salient").get<bool>();
    for (const auto& r : meta.at("regions")) {
      s.regions.push_back({r.at(0).get<double>(), r.at(1).get<double>()});
    }
    if (!meta.at("plan_target").is_null())
      s.plan_target = meta.at("plan_target").get<std::uint64_t>();
    if (!meta.at("increase_achieved").is_null()) {
      s.increase_achieved = meta.at("increase_achieved").get<double>();
    }
    if (!meta.at("increase_maximum").is_null()) {
      s.increase_maximum = meta.at("increase_maximum").get<double>();
    }
    for (const auto& t : meta.at("stages")) {
      s.stages.push_back({t.at("name").get<std::string>(), t.at("ms").get<double>(),
                          t.at("budget_ms").get<double>()});
    }
    for (const auto& c : meta.at("counters")) {
      s.counters.push_back({c.at("name").get<std::string>(), c.at("value").get<std::uint64_t>()});
    }
    const json& c = meta.at("control");
    s.control.attention = c.at("attention").get<std::string>();
    s.control.heuristics = c.at("heuristics").get<bool>();
    s.control.planner = c.at("planner").get<std::string>();
    s.control.threshold = c.at("threshold").get<double>();
    s.control.sigma_deg = c.at("sigma_deg").get<double>();
    s.control.margin_deg = c.at("margin_deg").get<double>();
    s.control.paused = c.at("paused").get<bool>();
    s.control.since_frame = c.at("since_frame").get<std::uint64_t>();
    s.control.attention_choices = c.at("attention_choices").get<std::vector<std::string>>();
    s.control.planner_choices = c.at("planner_choices").get<std::vector<std::string>>();
    s.saliency = plane("SALI");
    s.row_score = floats("RSCR");
    s.density_per_deg = floats("DENS");
    s.plan_elevation_rad = floats("PELV");
    s.history.frame = floats("HFRM");
    s.history.achieved = floats("HACH");
    s.history.maximum = floats("HMAX");
    s.history.receiver_ms = floats("HREC");
    s.history.attention_ms = floats("HATT");
    s.history.planner_ms = floats("HPLN");
    s.history.scan_ms = floats("HSCN");
    return s;
  } catch (const json::exception& e) {
    return fail(std::string("META: ") + e.what());
  }
}

}  // namespace fovea::viewer
