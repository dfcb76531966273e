#pragma once
// What the attention stages share (attention.cpp, task_attention.cpp, completion.cpp): frame
// checks and a stopwatch for SaliencyMap::compute_ms.

#include <chrono>
#include <cstdint>
#include <limits>

#include <opencv2/core.hpp>

#include "fovea/core/frame.hpp"

namespace fovea::attention {

/// Milliseconds since construction (steady clock): a stage's compute time.
class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  double ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_)
        .count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

/// valid, missing (when present) and the angle vectors match range_m's size, which is not empty.
inline bool well_formed(const Frame& frame) {
  const cv::Size size = frame.range_m.size();
  if (frame.range_m.empty() || frame.valid.size() != size) return false;
  if (!frame.missing.empty() && frame.missing.size() != size) return false;
  return frame.row_elevation_rad.size() == static_cast<std::size_t>(size.height) &&
         frame.col_azimuth_rad.size() == static_cast<std::size_t>(size.width);
}

/// Whether the pixels of row y have a usable range: valid, not missing, finite and > 0.
/// `frame` must be well_formed.
class UsableRow {
 public:
  UsableRow(const Frame& frame, int y)
      : r_(frame.range_m.ptr<float>(y)),
        v_(frame.valid.ptr<std::uint8_t>(y)),
        m_(frame.missing.empty() ? nullptr : frame.missing.ptr<std::uint8_t>(y)) {}
  bool operator()(int x) const noexcept {
    return v_[x] != 0 && (m_ == nullptr || m_[x] == 0) && r_[x] > 0.0f &&
           r_[x] <= std::numeric_limits<float>::max();
  }

 private:
  const float* r_;
  const std::uint8_t* v_;
  const std::uint8_t* m_;
};

/// 255 where the pixel has a usable range (UsableRow), 0 elsewhere. `frame` must be
/// well_formed.
inline void usable_pixels(const Frame& frame, cv::Mat1b& out) {
  out.create(frame.range_m.size());
  for (int y = 0; y < frame.range_m.rows; ++y) {
    const UsableRow usable(frame, y);
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < frame.range_m.cols; ++x) o[x] = usable(x) ? 255 : 0;
  }
}

}  // namespace fovea::attention
