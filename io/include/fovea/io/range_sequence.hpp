#pragma once
// Range sequences: the on-disk format for dense range recordings (shared/formats/
// range-sequence.md). Reader and writer for both projections; every violation of the format is
// a FormatError naming the file and what is wrong.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "fovea/core/frame.hpp"
#include "fovea/core/geometry.hpp"

namespace fovea::io {

enum class Projection { spherical, pinhole };

struct SequenceMeta {
  std::string format = "range-sequence/1";
  std::string name;
  std::uint32_t frames = 0;
  int width = 0;
  int height = 0;
  double frame_rate_hz = 25.0;
  double range_unit_m = 0.001;
  double max_range_m = 20.0;
  Projection projection = Projection::spherical;
  // spherical
  double fov_h_deg = 90.0;
  double fov_v_deg = 62.5;
  double az_center_deg = 0.0;
  double el_center_deg = 0.0;
  // pinhole
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  std::string camera_motion = "static";
  std::string description;
};

/// One frame of a sequence as stored (range in metres, 0 = no return).
struct SequenceFrame {
  cv::Mat1f range_m;                  ///< height x width; pinhole: converted to Euclidean range
  cv::Mat1f intensity;                ///< [0, 1]; empty when the sequence has none
  cv::Mat1b truth;                    ///< CDnet 0/170/255 (other values -> 170); empty if none
  std::vector<double> row_elevation_rad;  ///< from lines/ when present (spherical only), else empty
  std::optional<StampedPose> pose;    ///< from poses.txt when present
};

/// Opens and validates a sequence folder: sequence.json, the frame files (no gaps, no extras
/// beyond `frames`, sizes and bit depths), and poses.txt (line count, unit quaternions).
class RangeSequenceReader {
 public:
  explicit RangeSequenceReader(const std::filesystem::path& folder);  // throws FormatError
  const SequenceMeta& meta() const noexcept { return meta_; }
  const std::filesystem::path& folder() const noexcept { return folder_; }
  bool has_intensity() const noexcept { return has_intensity_; }
  bool has_truth(std::uint32_t frame) const;   ///< mask/NNNNNN.png exists
  bool has_poses() const noexcept { return !poses_.empty(); }
  /// Reads frame `index` (throws FormatError naming the file).
  SequenceFrame read(std::uint32_t index) const;
  /// Ray direction (unit, sensor axes) of pixel (row, col) of a frame without lines/ file.
  Eigen::Vector3d pixel_ray(int row, int col) const;
  /// Pixel (row, col, fractional) that a sensor-axes direction falls in; false when outside.
  bool ray_pixel(const Eigen::Vector3d& direction, double& row, double& col) const;

 private:
  std::filesystem::path folder_;
  SequenceMeta meta_;
  bool has_intensity_ = false;
  std::vector<StampedPose> poses_;
};

/// Writes frames one at a time. The folder is created (it must not hold a sequence already
/// unless overwrite is set). finish() writes sequence.json and poses.txt.
class RangeSequenceWriter {
 public:
  RangeSequenceWriter(const std::filesystem::path& folder, SequenceMeta meta, bool overwrite);
  /// Writes frame `index` (must be the next one). row_elevation_rad, when non-empty, goes to
  /// lines/ (spherical only).
  void write(const SequenceFrame& frame);
  void finish();
  std::uint32_t written() const noexcept { return written_; }

 private:
  std::filesystem::path folder_;
  SequenceMeta meta_;
  std::uint32_t written_ = 0;
  std::vector<StampedPose> poses_;
  bool any_intensity_ = false;
};

/// Reads only sequence.json (throws FormatError).
SequenceMeta read_meta(const std::filesystem::path& folder);

}  // namespace fovea::io
