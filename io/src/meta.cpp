// sequence.json: parsing, value checks, writing; shared number helpers.

#include <charconv>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"
#include "sequence_detail.hpp"

namespace fovea::io {

const char* to_string(Projection projection) noexcept {
  return projection == Projection::pinhole ? "pinhole" : "spherical";
}

namespace detail {
namespace {

using nlohmann::json;

// Reads typed keys of one JSON object; every problem is a FormatError naming the file and the
// key with its full path ("projection.fx").
class KeyReader {
 public:
  KeyReader(const json& object, std::string prefix, const fs::path& file)
      : object_(object), prefix_(std::move(prefix)), file_(file) {}

  const json* find(const char* key) const {
    const auto it = object_.find(key);
    return it == object_.end() ? nullptr : &*it;
  }
  const json& require(const char* key) const {
    const json* value = find(key);
    if (value == nullptr) fail(key, "missing required key \"" + full(key) + "\"");
    return *value;
  }

  std::string string(const char* key, const json& value) const {
    if (!value.is_string()) wrong_type(key, value, "a string");
    return value.get<std::string>();
  }
  double number(const char* key, const json& value) const {
    if (!value.is_number()) wrong_type(key, value, "a number");
    return value.get<double>();
  }
  std::int64_t integer(const char* key, const json& value) const {
    if (!value.is_number_integer()) wrong_type(key, value, "an integer");
    if (value.is_number_unsigned()) {
      const auto u = value.get<std::uint64_t>();
      return u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())
                 ? std::numeric_limits<std::int64_t>::max()
                 : static_cast<std::int64_t>(u);
    }
    return value.get<std::int64_t>();
  }

  std::string full(const char* key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

  [[noreturn]] void fail(const char* /*key*/, const std::string& message) const {
    throw FormatError(file_.string(), message);
  }
  [[noreturn]] void wrong_type(const char* key, const json& value, const char* expected) const {
    fail(key, "key \"" + full(key) + "\" must be " + expected + ", got " + value.type_name() + " " +
                  value.dump());
  }

 private:
  const json& object_;
  std::string prefix_;
  const fs::path& file_;
};

}  // namespace

std::string frame_name(std::uint32_t index, const std::string& extension) {
  char digits[16];
  std::snprintf(digits, sizeof digits, "%06u", static_cast<unsigned>(index));
  return std::string(digits) + extension;
}

std::string describe(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

std::string format_double(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::optional<double> parse_double(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return std::nullopt;
  double value = 0.0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size()) return std::nullopt;
  return value;
}

std::optional<MetaProblem> check_meta(const SequenceMeta& meta, bool check_frames) {
  const auto in = [](double v, double lo, double hi) {
    return std::isfinite(v) && v >= lo && v <= hi;
  };
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (meta.format != kFormat) {
    return MetaProblem{"format", "unknown format version \"" + meta.format +
                                     "\" (this reader reads \"" + kFormat + "\")"};
  }
  if (check_frames && (meta.frames < 1 || meta.frames > kMaxFrames)) {
    return MetaProblem{"frames", "frames = " + std::to_string(meta.frames) +
                                     " must be in [1, 1000000] (six-digit frame names)"};
  }
  if (meta.width < 1 || meta.width > kMaxSide) {
    return MetaProblem{"width",
                       "width = " + std::to_string(meta.width) + " must be in [1, 100000]"};
  }
  if (meta.height < 1 || meta.height > kMaxSide) {
    return MetaProblem{"height",
                       "height = " + std::to_string(meta.height) + " must be in [1, 100000]"};
  }
  if (!positive(meta.frame_rate_hz)) {
    return MetaProblem{"frame_rate_hz",
                       "frame_rate_hz = " + describe(meta.frame_rate_hz) + " must be positive"};
  }
  if (!positive(meta.range_unit_m)) {
    return MetaProblem{"range_unit_m",
                       "range_unit_m = " + describe(meta.range_unit_m) + " must be positive"};
  }
  if (!positive(meta.max_range_m)) {
    return MetaProblem{"max_range_m",
                       "max_range_m = " + describe(meta.max_range_m) + " must be positive"};
  }
  if (meta.projection == Projection::spherical) {
    if (!(std::isfinite(meta.fov_h_deg) && meta.fov_h_deg > 0.0 && meta.fov_h_deg <= 360.0)) {
      return MetaProblem{
          "projection.fov_h_deg",
          "projection.fov_h_deg = " + describe(meta.fov_h_deg) + " must be in (0, 360]"};
    }
    if (!(std::isfinite(meta.fov_v_deg) && meta.fov_v_deg > 0.0 && meta.fov_v_deg <= 180.0)) {
      return MetaProblem{
          "projection.fov_v_deg",
          "projection.fov_v_deg = " + describe(meta.fov_v_deg) + " must be in (0, 180]"};
    }
    if (!in(meta.az_center_deg, -180.0, 180.0)) {
      return MetaProblem{
          "projection.az_center_deg",
          "projection.az_center_deg = " + describe(meta.az_center_deg) + " must be in [-180, 180]"};
    }
    if (!std::isfinite(meta.el_center_deg) ||
        std::abs(meta.el_center_deg) + 0.5 * meta.fov_v_deg > 90.0 + 1e-9) {
      return MetaProblem{"projection.el_center_deg",
                         "projection.el_center_deg = " + describe(meta.el_center_deg) +
                             " puts the field (+-fov_v_deg / 2 around it) beyond +-90 deg"};
    }
  } else {
    if (!positive(meta.fx)) {
      return MetaProblem{"projection.fx",
                         "projection.fx = " + describe(meta.fx) + " must be positive"};
    }
    if (!positive(meta.fy)) {
      return MetaProblem{"projection.fy",
                         "projection.fy = " + describe(meta.fy) + " must be positive"};
    }
    if (!std::isfinite(meta.cx))
      return MetaProblem{"projection.cx", "projection.cx must be finite"};
    if (!std::isfinite(meta.cy))
      return MetaProblem{"projection.cy", "projection.cy must be finite"};
  }
  if (meta.camera_motion != "static" && meta.camera_motion != "moving") {
    return MetaProblem{"camera_motion", "camera_motion = \"" + meta.camera_motion +
                                            "\" must be \"static\" or \"moving\""};
  }
  return std::nullopt;
}

void derive_pinhole_field(SequenceMeta& meta) {
  if (meta.projection != Projection::pinhole) return;
  // Field spanned by the pixel edges (-0.5 and size - 0.5) along the principal row / column.
  const double left = std::atan((meta.cx + 0.5) / meta.fx);
  const double right = std::atan((meta.width - 0.5 - meta.cx) / meta.fx);
  const double top = std::atan((meta.cy + 0.5) / meta.fy);
  const double bottom = std::atan((meta.height - 0.5 - meta.cy) / meta.fy);
  meta.fov_h_deg = rad_to_deg(left + right);
  meta.az_center_deg = rad_to_deg(0.5 * (left - right));
  meta.fov_v_deg = rad_to_deg(top + bottom);
  meta.el_center_deg = rad_to_deg(0.5 * (top - bottom));
}

double depth_to_range(const SequenceMeta& meta, int row, int col) noexcept {
  const double a = (col - meta.cx) / meta.fx;
  const double b = (row - meta.cy) / meta.fy;
  return std::sqrt(1.0 + a * a + b * b);
}

SequenceMeta parse_meta(const std::string& text, const fs::path& json_path,
                        const fs::path& folder) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {
    // parse_error, and out_of_range for a number beyond double ("311e1201"): both broken JSON.
    throw FormatError(json_path.string(), std::string("broken JSON: ") + e.what());
  }
  if (!root.is_object()) {
    throw FormatError(json_path.string(),
                      std::string("must hold a JSON object, got ") + root.type_name());
  }
  const KeyReader keys(root, "", json_path);
  SequenceMeta meta;
  meta.format = keys.string("format", keys.require("format"));
  if (meta.format != kFormat) {  // before anything else: a newer format may differ in every key
    throw FormatError(json_path.string(), "unknown format version \"" + meta.format +
                                              "\" (this reader reads \"" + kFormat + "\")");
  }
  const auto whole = [&](const char* key, std::int64_t lo, std::int64_t hi) {
    const std::int64_t v = keys.integer(key, keys.require(key));
    if (v < lo || v > hi) {
      throw FormatError(json_path.string(),
                        std::string(key) + " = " + std::to_string(v) +
                            (v <= 0 ? " must be positive"
                                    : " is too large (at most " + std::to_string(hi) + ")"));
    }
    return v;
  };
  meta.frames = static_cast<std::uint32_t>(whole("frames", 1, kMaxFrames));
  meta.width = static_cast<int>(whole("width", 1, kMaxSide));
  meta.height = static_cast<int>(whole("height", 1, kMaxSide));
  meta.frame_rate_hz = keys.number("frame_rate_hz", keys.require("frame_rate_hz"));
  meta.range_unit_m = keys.number("range_unit_m", keys.require("range_unit_m"));
  meta.max_range_m = kMaxCount * meta.range_unit_m;
  if (const json* v = keys.find("max_range_m")) meta.max_range_m = keys.number("max_range_m", *v);
  meta.name = folder.filename().string();
  if (meta.name.empty()) meta.name = folder.parent_path().filename().string();
  if (const json* v = keys.find("name")) meta.name = keys.string("name", *v);
  meta.camera_motion = "static";
  if (const json* v = keys.find("camera_motion"))
    meta.camera_motion = keys.string("camera_motion", *v);
  meta.description.clear();
  if (const json* v = keys.find("description")) meta.description = keys.string("description", *v);

  const json& projection = keys.require("projection");
  if (!projection.is_object()) keys.wrong_type("projection", projection, "an object");
  const KeyReader proj(projection, "projection", json_path);
  const std::string type = proj.string("type", proj.require("type"));
  if (type == "spherical") {
    meta.projection = Projection::spherical;
    meta.fov_h_deg = proj.number("fov_h_deg", proj.require("fov_h_deg"));
    meta.fov_v_deg = proj.number("fov_v_deg", proj.require("fov_v_deg"));
    meta.az_center_deg = 0.0;
    meta.el_center_deg = 0.0;
    if (const json* v = proj.find("az_center_deg"))
      meta.az_center_deg = proj.number("az_center_deg", *v);
    if (const json* v = proj.find("el_center_deg"))
      meta.el_center_deg = proj.number("el_center_deg", *v);
  } else if (type == "pinhole") {
    meta.projection = Projection::pinhole;
    meta.fx = proj.number("fx", proj.require("fx"));
    meta.fy = proj.number("fy", proj.require("fy"));
    meta.cx = proj.number("cx", proj.require("cx"));
    meta.cy = proj.number("cy", proj.require("cy"));
  } else {
    throw FormatError(json_path.string(), "unknown projection type \"" + type +
                                              "\" (known: \"spherical\", \"pinhole\")");
  }

  if (const auto problem = check_meta(meta, true)) {
    throw FormatError(json_path.string(), problem->message);
  }
  derive_pinhole_field(meta);
  return meta;
}

std::string meta_to_json(const SequenceMeta& meta) {
  nlohmann::ordered_json root;
  root["format"] = meta.format;
  if (!meta.name.empty()) root["name"] = meta.name;
  root["frames"] = meta.frames;
  root["width"] = meta.width;
  root["height"] = meta.height;
  root["frame_rate_hz"] = meta.frame_rate_hz;
  root["range_unit_m"] = meta.range_unit_m;
  root["max_range_m"] = meta.max_range_m;
  nlohmann::ordered_json projection;
  projection["type"] = to_string(meta.projection);
  if (meta.projection == Projection::spherical) {
    projection["fov_h_deg"] = meta.fov_h_deg;
    projection["fov_v_deg"] = meta.fov_v_deg;
    projection["az_center_deg"] = meta.az_center_deg;
    projection["el_center_deg"] = meta.el_center_deg;
  } else {
    projection["fx"] = meta.fx;
    projection["fy"] = meta.fy;
    projection["cx"] = meta.cx;
    projection["cy"] = meta.cy;
  }
  root["projection"] = projection;
  root["camera_motion"] = meta.camera_motion;
  if (!meta.description.empty()) root["description"] = meta.description;
  return root.dump(2) + "\n";
}

std::optional<std::string> check_lines_deg(std::span<const double> elevation_deg,
                                           const SequenceMeta& meta) {
  if (elevation_deg.size() != static_cast<std::size_t>(meta.height)) {
    return "has " + std::to_string(elevation_deg.size()) + " rows, must have one per image row (" +
           "height = " + std::to_string(meta.height) + ")";
  }
  const double top = meta.el_center_deg + 0.5 * meta.fov_v_deg;
  const double bottom = meta.el_center_deg - 0.5 * meta.fov_v_deg;
  for (std::size_t i = 0; i < elevation_deg.size(); ++i) {
    const double e = elevation_deg[i];
    const std::string row = "row " + std::to_string(i + 1) + ": ";
    if (!std::isfinite(e)) return row + "elevation is not finite (NaN or infinite)";
    if (e > top + kLinesToleranceDeg || e < bottom - kLinesToleranceDeg) {
      return row + "elevation " + describe(e) + " deg is outside the field [" + describe(bottom) +
             ", " + describe(top) + "] deg";
    }
    if (i > 0 && e > elevation_deg[i - 1]) {
      return row + "elevation " + describe(e) + " deg is above the previous row's " +
             describe(elevation_deg[i - 1]) + " deg (rows must be non-increasing, top first)";
    }
  }
  return std::nullopt;
}

}  // namespace detail

SequenceMeta read_meta(const std::filesystem::path& folder) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw FormatError(folder.string(),
                      fs::exists(folder, ec) ? "is not a folder" : "no such range-sequence folder");
  }
  const fs::path json_path = folder / "sequence.json";
  if (!fs::is_regular_file(json_path, ec)) {
    throw FormatError(json_path.string(),
                      "missing: a range-sequence folder needs sequence.json (its metadata)");
  }
  std::ifstream in(json_path, std::ios::binary);
  if (!in) throw FormatError(json_path.string(), "cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return detail::parse_meta(text.str(), json_path, folder);
}

}  // namespace fovea::io
