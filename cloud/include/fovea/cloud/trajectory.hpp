#pragma once
// Side files of a sweep folder: poses (TUM or KITTI) and sweep timestamps. Every violation is a
// FormatError naming the file and the line.

#include <filesystem>
#include <vector>

#include "fovea/core/geometry.hpp"

namespace fovea::cloud {

/// Reads a poses file, one world_from_sensor pose per sweep, in sweep order. The format is told
/// by the column count of its lines ('#' comments and blank lines skipped):
///   8   TUM "timestamp tx ty tz qx qy qz qw" (quaternion normalised, |q| within 1e-3 of 1);
///   12  KITTI "r11 r12 r13 tx r21 r22 r23 ty r31 r32 r33 tz" (row-major 3 x 4; the rotation must
///       be orthonormal within 1e-4, then re-orthonormalised); time_s is left 0.
/// Mixed column counts, non-finite values or a non-rigid pose are errors.
struct PosesFile {
  std::vector<StampedPose> poses;
  bool has_times = false;  ///< TUM: the poses' timestamps are meaningful
};
PosesFile read_poses(const std::filesystem::path& path);

/// Reads sweep timestamps, one per non-blank line: seconds (a number) or KITTI raw's
/// "YYYY-MM-DD HH:MM:SS.fffffffff" (seconds since that day's midnight, UTC). Times must not
/// decrease.
std::vector<double> read_timestamps(const std::filesystem::path& path);

/// The frame rate of equally spaced times: 1 / median interval. Throws FormatError naming
/// `source` when fewer than two times are given or an interval is not positive.
double frame_rate_from_times(const std::vector<double>& times_s, const std::string& source);

}  // namespace fovea::cloud
