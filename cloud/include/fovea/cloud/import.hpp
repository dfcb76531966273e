#pragma once
// A folder of sweep files into a range sequence (what `fovea import SRC DIR` does): lists and
// checks the folder, measures the data, derives the projection, then projects and writes one
// frame per sweep. Reads every sweep twice (measure, then write) so memory stays one sweep.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "fovea/cloud/projection.hpp"
#include "fovea/cloud/sweep.hpp"

namespace fovea::cloud {

struct ImportOptions {
  ProjectionRequest projection;
  std::optional<double> frame_rate_hz;       ///< else from timestamps, else from TUM poses
  std::optional<std::filesystem::path> poses;       ///< TUM or KITTI poses, one per sweep
  /// One time per sweep; default SRC/timestamps.txt when it exists (KITTI raw's layout).
  std::optional<std::filesystem::path> timestamps;
  std::string name;                 ///< default: the source folder's name
  std::string camera_motion = "moving";
  bool overwrite = false;
  int intensity_bits = 16;
};

struct ImportSummary {
  std::size_t sweeps = 0;
  SweepFormat format = SweepFormat::pcd;
  SweepLayout layout;                           ///< the first sweep's (all are alike)
  std::vector<std::filesystem::path> ignored;   ///< files of SRC that are not sweeps
  std::size_t padded_files = 0;                 ///< sweeps with zero padding after their data
  std::size_t padding_bytes = 0;                ///< over all sweeps
  std::filesystem::path first_padded;
  ProjectionConfig projection;
  std::size_t laser_rows_found = 0;  ///< distinct lasers find_laser_rows() saw in sweep 0
  /// No ring field, but sweep 0's scan order showed its lasers (find_scan_order_rings): every
  /// sweep's rings come from its scan order, except these, whose order did not show them.
  bool rings_from_scan_order = false;
  std::size_t sweeps_without_scan_rings = 0;
  double frame_rate_hz = 0.0;
  std::string frame_rate_source;     ///< "--frame-rate", the timestamps file, the poses file
  bool poses = false;
  ProjectionStats stats;             ///< over all sweeps
  DataExtent extent;
};

/// Throws FormatError naming the file (bad sweep, a sweep whose layout differs from the first,
/// an empty folder, poses/timestamps count differing from the sweeps) and ConfigError naming the
/// option (a bad or contradictory request, no frame rate).
ImportSummary import_folder(const std::filesystem::path& source,
                            const std::filesystem::path& destination,
                            const ImportOptions& options);

}  // namespace fovea::cloud
