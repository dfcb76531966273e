// summarize(): the whole-sequence statistics `fovea info` prints.

#include <algorithm>
#include <limits>

#include "fovea/io/range_sequence.hpp"

namespace fovea::io {

SequenceSummary summarize(const RangeSequenceReader& reader) {
  SequenceSummary s;
  s.meta = reader.meta();
  s.frames_with_truth = reader.frames_with_truth();
  s.frames_with_lines = reader.frames_with_lines();
  s.has_intensity = reader.has_intensity();
  s.has_poses = reader.has_poses();
  double sum = 0.0;
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (std::uint32_t k = 0; k < s.meta.frames; ++k) {
    const SequenceFrame frame = reader.read(k);
    s.pixels += frame.range_m.total();
    for (int i = 0; i < frame.range_m.rows; ++i) {
      const float* row = frame.range_m[i];
      for (int j = 0; j < frame.range_m.cols; ++j) {
        if (row[j] <= 0.0f) continue;
        ++s.valid_pixels;
        sum += row[j];
        lo = std::min(lo, static_cast<double>(row[j]));
        hi = std::max(hi, static_cast<double>(row[j]));
      }
    }
    if (!frame.truth.empty()) {
      s.moving_pixels += static_cast<std::uint64_t>(cv::countNonZero(frame.truth == kTruthMoving));
    }
  }
  if (s.valid_pixels > 0) {
    s.range_min_m = lo;
    s.range_max_m = hi;
    s.range_mean_m = sum / static_cast<double>(s.valid_pixels);
  }
  s.valid_share =
      s.pixels > 0 ? static_cast<double>(s.valid_pixels) / static_cast<double>(s.pixels) : 0.0;
  return s;
}

}  // namespace fovea::io
