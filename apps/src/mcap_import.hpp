#pragma once
// `fovea import FILE.mcap DIR --topic T`: the sensor_msgs/msg/PointCloud2 messages of one topic
// of an MCAP file (rosbag2, Foxglove, fovea) into a range sequence, with the projection and
// options of the folder import (fovea::cloud). One sweep per message, in file order.

#include <filesystem>
#include <string>

#include "fovea/cloud/import.hpp"
#include "fovea/cloud/trajectory.hpp"

namespace fovea::app {

struct McapImportSummary {
  std::size_t sweeps = 0;
  std::size_t non_finite = 0;  ///< NaN points of organised clouds, left out by the decoder
  std::string frame_id;        ///< of the first message
  cloud::ProjectionConfig projection;
  std::size_t laser_rows_found = 0;     ///< as cloud::ImportSummary's, from the first message
  bool rings_from_scan_order = false;
  std::size_t sweeps_without_scan_rings = 0;
  double frame_rate_hz = 0.0;
  std::string frame_rate_source;
  cloud::ProjectionStats stats;
  cloud::DataExtent extent;
};

/// Throws FormatError naming the file (bad MCAP, no such topic, a topic that is not
/// PointCloud2 in cdr, a message that does not decode) and ConfigError naming the option
/// (--poses and --timestamps do not apply: the messages carry their stamps).
McapImportSummary import_mcap(const std::filesystem::path& file,
                              const std::filesystem::path& destination, const std::string& topic,
                              const cloud::ImportOptions& options);

}  // namespace fovea::app
