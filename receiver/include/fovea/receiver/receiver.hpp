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
// Not thread-safe; one assembler per receiving thread. No allocation per frame once the first
// frame has been assembled (images are reused when the caller hands the previous frame back).

#include <cstdint>
#include <span>
#include <vector>

#include "fovea/core/frame.hpp"
#include "fovea/core/sample.hpp"
#include "fovea/core/scan_geometry.hpp"

namespace fovea::receiver {

struct ReceiverConfig {
  int width = 0;  ///< grid columns; 0 = active samples per line. [0, 20000]
  void validate() const;
};

/// "Add samples, take the finished frame": begin() a frame, add() its samples in any batches,
/// finish() it. Samples of other frames, out-of-range lines or indices, and duplicates are
/// counted and ignored; cells that received no sample are marked missing and the frame is
/// flagged incomplete.
class FrameAssembler {
 public:
  FrameAssembler(const ScanGeometry& geometry, const ReceiverConfig& config = {});
  void begin(const ScanInfo& info);
  void add(std::span<const Sample> samples);
  /// Hands out the finished frame. `reuse` may hold a previous frame whose buffers are reused.
  Frame finish(Frame reuse = {});
  std::uint64_t rejected_samples() const noexcept { return rejected_; }
  int width() const noexcept { return width_; }

 private:
  const ScanGeometry& geometry_;
  int width_ = 0;
  std::vector<int> column_sample_[2];  ///< per sweep direction: column -> sample index in line
  std::vector<int> sample_column_[2];  ///< per direction: sample index -> column, -1 if unused
  ScanInfo info_;
  std::vector<Sample> line_samples_;   ///< staging, lines_per_frame x samples_per_line
  std::vector<std::uint8_t> have_;     ///< per slot: a sample arrived
  std::uint64_t rejected_ = 0;
};

/// Convenience: assembles a whole scanned frame.
Frame assemble(const ScanGeometry& geometry, const ScannedFrame& scanned,
               const ReceiverConfig& config = {});

}  // namespace fovea::receiver
