#pragma once
// Helpers shared by the range-sequence reader and writer (private to fovea::io).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>

#include "fovea/io/range_sequence.hpp"

namespace fovea::io::detail {

namespace fs = std::filesystem;

constexpr const char* kFormat = "range-sequence/1";
constexpr std::uint32_t kMaxFrames = 1000000;  // six-digit names
constexpr int kMaxSide = 100000;
constexpr double kMaxCount = 65535.0;
constexpr double kQuaternionTolerance = 1e-3;
constexpr double kLinesToleranceDeg = 1e-9;

/// "000042" + extension.
std::string frame_name(std::uint32_t index, const std::string& extension);

/// A semantic problem of a meta: the key (as in sequence.json, e.g. "projection.fx") and what
/// is wrong with its value.
struct MetaProblem {
  std::string key;
  std::string message;
};
/// Value checks shared by reader and writer; `check_frames` is off for the writer (it counts).
std::optional<MetaProblem> check_meta(const SequenceMeta& meta, bool check_frames);

/// Pinhole: fills fov_h_deg, fov_v_deg, az_center_deg, el_center_deg from the intrinsics.
void derive_pinhole_field(SequenceMeta& meta);

/// Parses sequence.json text (throws FormatError naming `json_path`). `folder` gives the
/// default name.
SequenceMeta parse_meta(const std::string& text, const fs::path& json_path, const fs::path& folder);
/// sequence.json text for a meta.
std::string meta_to_json(const SequenceMeta& meta);

/// Pinhole: Euclidean range / z-depth at pixel (row, col).
double depth_to_range(const SequenceMeta& meta, int row, int col) noexcept;

/// Checks row elevations (degrees, top first) against the lines/ rules; returns what is wrong,
/// with the 1-based row number.
std::optional<std::string> check_lines_deg(std::span<const double> elevation_deg,
                                           const SequenceMeta& meta);

/// Shortest text that parses back to the same double.
std::string format_double(double value);
/// Parses the whole of `text` as a double (a leading '+' allowed); nullopt when it is not one.
std::optional<double> parse_double(std::string_view text);

/// Number as short text for messages.
std::string describe(double value);

}  // namespace fovea::io::detail
