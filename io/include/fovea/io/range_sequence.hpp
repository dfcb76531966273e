#pragma once
// Range sequences: the on-disk format for dense range recordings (shared/formats/
// range-sequence.md). Reader and writer for both projections; every violation of the format is
// a FormatError naming the file and what is wrong.
//
// What this implementation requires of sequence.json (format "range-sequence/1"):
//   required  format (string, exactly "range-sequence/1"), frames (integer, 1 .. 1,000,000:
//             names have six digits), width and height (integers, 1 .. 100,000),
//             frame_rate_hz (number > 0), range_unit_m (number > 0), projection (object) with
//             type (string "spherical" or "pinhole");
//             spherical: fov_h_deg (0, 360], fov_v_deg (0, 180]; optional az_center_deg
//             [-180, 180] and el_center_deg (default 0), the field must stay inside +-90 deg
//             of elevation;
//             pinhole: fx > 0, fy > 0, cx, cy (numbers).
//   optional  name (string; default: the folder's name), max_range_m (number > 0; default:
//             the largest encodable range, 65535 * range_unit_m), camera_motion ("static" or
//             "moving"; default "static"), description (string; default empty).
//   A present optional key of the wrong type or value is an error too; unknown keys are
//   ignored.
//
// Frame files: range/ must hold NNNNNN.png for every frame. intensity/ is all-or-nothing:
// when it holds any file it must hold one per frame (SequenceMeta has one has_intensity flag).
// mask/ and lines/ are per frame (a frame without a mask has no ground truth; lines/ only for
// frames whose rows are unevenly spaced, spherical only). In all four folders a file beyond
// `frames`, or any non-hidden entry that is not a six-digit frame name with the folder's
// extension (.png, lines/: .txt), is an error; hidden entries (".*") are ignored.
// Images: range/ 16-bit grey, intensity/ 8- or 16-bit grey, mask/ 8-bit grey, all width x
// height (checked when a frame is read). lines/ files: one elevation in degrees per non-blank
// line, `height` of them, finite, within the field (1e-9 deg tolerance), non-increasing.
// poses.txt: '#' comment and blank lines skipped, one "timestamp tx ty tz qx qy qz qw" line per
// frame, all finite, |q| within 1e-3 of 1.
//
// Thread safety: a RangeSequenceReader is immutable after construction; all its const
// functions may be called concurrently. A RangeSequenceWriter is not thread-safe.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "fovea/core/frame.hpp"
#include "fovea/core/geometry.hpp"

namespace fovea::io {

enum class Projection { spherical, pinhole };

/// The name written in sequence.json for a projection ("spherical", "pinhole").
const char* to_string(Projection projection) noexcept;

/// The contents of sequence.json. Angles in degrees as in the file.
struct SequenceMeta {
  std::string format = "range-sequence/1";
  std::string name;
  std::uint32_t frames = 0;
  int width = 0;
  int height = 0;
  double frame_rate_hz = 25.0;
  double range_unit_m = 0.001;  ///< metres per PNG count
  /// Euclidean range limit (both projections). The writer stores ranges beyond it as no return;
  /// the reader returns pixels as stored (replay treats ranges beyond it as no return).
  double max_range_m = 20.0;
  Projection projection = Projection::spherical;
  // The field: centre +- fov / 2. Spherical: read from and written to the file. Pinhole: derived
  // by the reader from the intrinsics (the field the pixel edges span along the principal
  // row and column: left = atan((cx + 0.5) / fx), right = atan((width - 0.5 - cx) / fx),
  // fov_h = left + right, az_center = (left - right) / 2; likewise vertically with fy, cy),
  // ignored by the writer.
  double fov_h_deg = 90.0;
  double fov_v_deg = 62.5;
  double az_center_deg = 0.0;
  double el_center_deg = 0.0;
  // pinhole intrinsics, pixels (OpenCV convention: u = column, v = row, centres at integers)
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  std::string camera_motion = "static";  ///< "static" or "moving"
  std::string description;
};

/// One frame of a sequence as stored (range in metres, 0 = no return).
struct SequenceFrame {
  cv::Mat1f range_m;                      ///< height x width; pinhole: converted to Euclidean range
  cv::Mat1f intensity;                    ///< [0, 1]; empty when the sequence has none
  cv::Mat1b truth;                        ///< CDnet 0/170/255 (other values -> 170); empty if none
  std::vector<double> row_elevation_rad;  ///< from lines/ when present (spherical only), else empty
  std::optional<StampedPose> pose;        ///< from poses.txt when present
};

/// Opens and validates a sequence folder. The constructor does the cheap checks: sequence.json,
/// the listing of range/, intensity/, mask/ and lines/ (no gaps, no extras beyond `frames`,
/// no stray names) and poses.txt (one line per frame, 8 finite numbers, unit quaternions
/// within 1e-3, which are then normalised). Image sizes, bit depths and lines/ files are
/// checked when a frame is read; validate_all() reads every frame.
class RangeSequenceReader {
 public:
  explicit RangeSequenceReader(const std::filesystem::path& folder);  // throws FormatError
  const SequenceMeta& meta() const noexcept { return meta_; }
  const std::filesystem::path& folder() const noexcept { return folder_; }
  bool has_intensity() const noexcept { return has_intensity_; }
  bool has_truth(std::uint32_t frame) const;  ///< mask/NNNNNN.png exists (false beyond the end)
  bool has_lines(std::uint32_t frame) const;  ///< lines/NNNNNN.txt exists (false beyond the end)
  std::uint32_t frames_with_truth() const noexcept { return frames_with_truth_; }
  std::uint32_t frames_with_lines() const noexcept { return frames_with_lines_; }
  bool has_poses() const noexcept { return !poses_.empty(); }
  /// world_from_sensor per frame from poses.txt (quaternions normalised); empty without it.
  const std::vector<StampedPose>& poses() const noexcept { return poses_; }

  /// Reads frame `index`: range (count * range_unit_m; pinhole z-depth converted to Euclidean
  /// range), intensity (8-bit / 255, 16-bit / 65535), truth (CDnet, other values -> 170), row
  /// elevations from lines/, pose. Throws FormatError naming the file (not a PNG, undecodable
  /// or truncated, colour, wrong bit depth, wrong size, bad lines/ file) and std::out_of_range
  /// when index >= frames.
  SequenceFrame read(std::uint32_t index) const;
  /// Reads every frame (throws the first FormatError): the whole-sequence check.
  void validate_all() const;

  /// Ray direction (unit, sensor axes) through the fractional pixel (row, col) of a frame
  /// without lines/ file; pixel centres are at whole numbers. Pure formula, no range check.
  Eigen::Vector3d pixel_ray(double row, double col) const;
  /// As above for a frame with row elevations `row_elevation_rad` (empty: the formula;
  /// otherwise `height` entries as read() returns them; elevation is interpolated linearly
  /// between row centres and extrapolated beyond the end rows).
  Eigen::Vector3d pixel_ray(double row, double col,
                            std::span<const double> row_elevation_rad) const;
  /// Fractional pixel (row, col; centres at whole numbers) that a sensor-axes direction falls
  /// in; false when it falls outside the image (a pixel covers +-0.5 around its centre; for
  /// pinhole also when the direction does not point forward, x <= 0).
  bool ray_pixel(const Eigen::Vector3d& direction, double& row, double& col) const;
  /// As above for a frame with row elevations (see pixel_ray). With lines, the row coordinate
  /// is linear in elevation between row centres; the end rows reach half their spacing to the
  /// neighbour beyond their centre. Returns false when `row_elevation_rad` is neither empty
  /// nor `height` long; pinhole sequences have no lines and ignore them.
  bool ray_pixel(const Eigen::Vector3d& direction, std::span<const double> row_elevation_rad,
                 double& row, double& col) const;
  /// ray_pixel for the direction (azimuth, elevation), radians, sensor axes; avoids the
  /// round trip through a vector for spherical sequences (the replay hot path).
  bool angles_pixel(double azimuth_rad, double elevation_rad,
                    std::span<const double> row_elevation_rad, double& row, double& col) const;

 private:
  std::filesystem::path folder_;
  SequenceMeta meta_;
  bool has_intensity_ = false;
  std::vector<bool> has_mask_;
  std::vector<bool> has_lines_;
  std::uint32_t frames_with_truth_ = 0;
  std::uint32_t frames_with_lines_ = 0;
  std::vector<StampedPose> poses_;
  // The projection in radians (spherical): azimuth of column 0's left edge, elevation of row
  // 0's top edge, and the angular size of a pixel.
  double az_left_rad_ = 0.0, col_step_rad_ = 0.0, el_top_rad_ = 0.0, row_step_rad_ = 0.0;
  double az_center_rad_ = 0.0, fov_h_rad_ = 0.0;
};

/// Options of the writer beyond the pinned (folder, meta, overwrite) constructor.
struct WriterOptions {
  bool overwrite = false;   ///< replace a sequence already in the folder
  int intensity_bits = 16;  ///< 8 or 16: bit depth of intensity/ PNGs
};

/// Writes frames one at a time, in order. The folder is created; it must not hold a sequence
/// (sequence.json, or frame files in range/) unless overwrite is set, in which case
/// sequence.json, poses.txt and the folders range/, intensity/, mask/ and lines/ are removed
/// first (nothing else in the folder is touched). finish() writes poses.txt and then
/// sequence.json (with frames = written()); a writer destroyed before finish() leaves a folder
/// without sequence.json, which no reader accepts.
///
/// Encoding, per pixel:
///   range      NaN, +inf, 0 and ranges above max_range_m are written as 0 (no return);
///              pinhole ranges (Euclidean) are converted back to z-depth; otherwise
///              round(value / range_unit_m), at least 1 (a return stays a return) and at most
///              65535 (the constructor requires max_range_m <= 65535 * range_unit_m, so this
///              clamp only guards rounding). A negative range is an error.
///   intensity  clamped to [0, 1] (NaN -> 0), scaled to 255 or 65535 and rounded.
///   truth      0 and 255 kept, every other value written as 170 (unknown), 8-bit.
///   lines      degrees, shortest representation that round-trips (std::to_chars).
///   poses      TUM "timestamp tx ty tz qx qy qz qw" (qw >= 0), shortest round-trip digits.
/// Either every frame carries intensity (and a pose) or none does; the first frame decides.
class RangeSequenceWriter {
 public:
  /// Throws ConfigError naming "sequence.<key>" for a meta that no reader would accept (see
  /// the file comment; meta.frames is ignored), "sequence.max_range_m" beyond 65535 counts and
  /// "writer.intensity_bits" other than 8 or 16; FormatError when the folder holds a sequence
  /// and overwrite is false, or cannot be created.
  RangeSequenceWriter(const std::filesystem::path& folder, SequenceMeta meta, bool overwrite);
  RangeSequenceWriter(const std::filesystem::path& folder, SequenceMeta meta,
                      const WriterOptions& options);
  /// Writes the next frame (index written()). row_elevation_rad, when non-empty, goes to
  /// lines/ (spherical only) and must satisfy the lines/ rules. Throws std::invalid_argument for
  /// a frame that does not fit the sequence (sizes, negative range, bad lines, intensity or pose
  /// present in some frames only, non-rigid pose), std::logic_error after finish(), FormatError
  /// when a file cannot be written.
  void write(const SequenceFrame& frame);
  /// Writes poses.txt (when the frames carried poses) and sequence.json. Throws
  /// std::logic_error when no frame was written or finish() was already called.
  void finish();
  std::uint32_t written() const noexcept { return written_; }
  const std::filesystem::path& folder() const noexcept { return folder_; }

 private:
  std::filesystem::path folder_;
  SequenceMeta meta_;
  WriterOptions options_;
  std::uint32_t written_ = 0;
  std::vector<StampedPose> poses_;
  bool any_intensity_ = false;
  bool any_pose_ = false;
  bool finished_ = false;
};

/// Reads only sequence.json (throws FormatError). Pinhole fields are derived as in SequenceMeta.
SequenceMeta read_meta(const std::filesystem::path& folder);

/// What `fovea info` prints about a sequence.
struct SequenceSummary {
  SequenceMeta meta;
  std::uint32_t frames_with_truth = 0;
  std::uint32_t frames_with_lines = 0;
  bool has_intensity = false;
  bool has_poses = false;
  std::uint64_t pixels = 0;        ///< frames * width * height
  std::uint64_t valid_pixels = 0;  ///< pixels with a return (range > 0)
  double valid_share = 0.0;        ///< valid_pixels / pixels
  double range_min_m = 0.0;        ///< over valid pixels (Euclidean); 0 when none is valid
  double range_max_m = 0.0;
  double range_mean_m = 0.0;
  std::uint64_t moving_pixels = 0;  ///< mask value 255, over frames with a mask
};

/// Reads every frame of the sequence (so it validates it completely, throwing FormatError like
/// validate_all()) and summarises it.
SequenceSummary summarize(const RangeSequenceReader& reader);

}  // namespace fovea::io
