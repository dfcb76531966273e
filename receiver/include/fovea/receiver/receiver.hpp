#pragma once
// The data receiver (paper Figure 3, green): one frame's samples to images.
//
// Resampling: every line holds the elevation its plan gave it, so each line becomes one image
// row. Horizontally the sinusoidal sweep samples azimuth unevenly (dense near the turnarounds);
// the receiver puts the samples on a regular azimuth grid of `width` columns spanning the
// horizontal field (column c centred at az = fov_h/2 - (c + 0.5) fov_h / width, column 0 on the
// left) by taking, for each column, the active sample whose mirror azimuth is nearest to the
// column's centre. Sample azimuths are fixed by the mirror timing, so the column -> sample
// table is computed once per sweep direction. Nearest-sample resampling never blends ranges
// across a depth edge.
//
// Missing samples: a cell whose nearest sample never arrived is marked missing (Frame::missing
// 255, range/intensity/valid 0, truth 170 "unknown"), even when a neighbouring sample of the
// same line did arrive. The receiver never substitutes a neighbour: the image keeps saying
// exactly which cells were measured, and consumers decide (the project rule "incomplete frames
// are kept and flagged, missing samples marked").
//
// Not thread-safe; one assembler per receiving thread. No allocation per frame once the first
// frame has been assembled (images are reused when the caller hands the previous frame back).

#include <cstdint>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "fovea/core/frame.hpp"
#include "fovea/core/sample.hpp"
#include "fovea/core/scan_geometry.hpp"

namespace fovea::receiver {

struct ReceiverConfig {
  int width = 0;  ///< grid columns; 0 = active samples per line. [0, 20000]
  /// Throws ConfigError naming "receiver.width" and its allowed range.
  void validate() const;
};

/// "Add samples, take the finished frame": begin() a frame, add() its samples in any batches,
/// finish() it. Samples of other frames, out-of-range lines or indices, and duplicates are
/// counted and ignored; cells that received no sample are marked missing and the frame is
/// flagged incomplete. Data errors never throw.
class FrameAssembler {
 public:
  /// Copies the geometry (the assembler does not keep a reference to it). Throws ConfigError
  /// when `config` is invalid.
  FrameAssembler(const ScanGeometry& geometry, const ReceiverConfig& config = {});

  /// Starts frame `info.frame`, dropping whatever was staged. The frame gets one row per line
  /// of `info.plan` (normally lines_per_frame(); a plan of another length is a sender's error
  /// that is not hidden: extra plan lines become rows that stay missing, lines beyond the plan
  /// are rejected as out of range).
  void begin(const ScanInfo& info);

  /// Stages samples of the current frame, in any order and batches. A sample is staged when
  /// its `frame` equals the low 32 bits of the current frame number, its line is below both
  /// lines_per_frame() and the plan's line count, its index is an active slot
  /// ([first_active_sample, first_active_sample + active_samples_per_line)), its slot has not
  /// been staged yet (the first copy wins), and, when valid, its range is finite and positive
  /// and its intensity finite. Every other sample is counted in rejected_samples() and
  /// ignored, as is every sample added when no frame is open (before begin() or after
  /// finish()).
  void add(std::span<const Sample> samples);

  /// Closes the current frame and hands it out: number, kind, plan, plan_fallback, odometry
  /// from the ScanInfo; end_time_s = start_time_s + frame period; row_elevation_rad = the
  /// plan's elevations; col_azimuth_rad = the column centres; range_m / intensity / valid from
  /// each cell's nearest sample; truth (only when some sample of the frame carries truth,
  /// empty otherwise) 255 where the sample hit a moving object, 0 where it did not, 170
  /// (unknown) where the sample carries no truth or is missing; truth_object (with truth) the
  /// sample's truth_object, -1 where it carries no truth or is missing; missing (only when
  /// incomplete) 255 where the cell's sample never arrived. `reuse` may hold a previous frame whose
  /// buffers are reused (pass it with std::move): an image is reused when it has the right
  /// size and type and its buffer is not shared with another cv::Mat; a shared buffer is left
  /// untouched (a fresh one is allocated), so handing back a frame that is still referenced
  /// elsewhere is safe, only slower. Calling finish() again without begin() builds the same
  /// frame again.
  Frame finish(Frame reuse = {});

  /// Samples rejected since construction.
  std::uint64_t rejected_samples() const noexcept { return rejected_; }
  /// Samples rejected since the last begin().
  std::uint64_t rejected_in_frame() const noexcept { return rejected_in_frame_; }
  int width() const noexcept { return width_; }
  const ScanGeometry& geometry() const noexcept { return geometry_; }
  /// Column centres of the grid, radians, left first (decreasing).
  const std::vector<double>& column_azimuth_rad() const noexcept { return column_azimuth_rad_; }
  /// The resampling table of one sweep direction: per column, the index (within the line, in
  /// [first_active_sample, first_active_sample + active_samples_per_line)) of the active
  /// sample whose azimuth is nearest to the column's centre. On an exact tie the sample with
  /// the larger azimuth (further left) wins, so both directions pick the same scene point.
  std::span<const int> column_samples(bool left_to_right) const noexcept {
    return column_sample_[left_to_right ? 0 : 1];
  }

 private:
  /// A staged sample, only what the images need.
  struct Slot {
    float range_m = 0.0f;
    float intensity = 0.0f;
    std::uint8_t valid = 0;  ///< the cell's Frame::valid value
    std::uint8_t truth = 0;  ///< the cell's Frame::truth value
    std::int16_t object = -1;  ///< the cell's Frame::truth_object value
  };
  template <bool kTruth, bool kMissing>
  void fill_images(Frame& out, int rows, int lines) const;

  ScanGeometry geometry_;
  int width_ = 0;
  std::vector<double> column_azimuth_rad_;
  std::vector<int> column_sample_[2];         ///< [0] left to right, [1] right to left
  std::vector<int> sample_uses_[2];           ///< per direction and sample index: columns it serves
  std::vector<std::uint8_t> line_direction_;  ///< per line of the current frame: 0 ltr, 1 rtl
  std::size_t covered_cells_ = 0;             ///< grid cells served by the staged samples
  ScanInfo info_;
  bool open_ = false;               ///< a frame has begun and is not finished
  bool any_truth_ = false;          ///< a staged sample of this frame carries truth
  std::vector<Slot> slots_;         ///< staging, lines_per_frame x samples_per_line
  std::vector<std::uint8_t> have_;  ///< per slot: a sample arrived
  cv::Mat1b spare_truth_;           ///< buffers kept while a frame does not need them
  cv::Mat1b spare_missing_;
  cv::Mat1s spare_truth_object_;
  std::uint64_t rejected_ = 0;
  std::uint64_t rejected_in_frame_ = 0;
};

/// Convenience: assembles a whole scanned frame.
Frame assemble(const ScanGeometry& geometry, const ScannedFrame& scanned,
               const ReceiverConfig& config = {});

}  // namespace fovea::receiver
