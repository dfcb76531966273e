#include "fovea/core/frame.hpp"

namespace fovea {

Frame deep_copy(const Frame& frame) {
  Frame copy = frame;
  copy.range_m = frame.range_m.clone();
  copy.intensity = frame.intensity.clone();
  copy.valid = frame.valid.clone();
  copy.truth = frame.truth.clone();
  copy.truth_object = frame.truth_object.clone();
  copy.missing = frame.missing.clone();
  return copy;
}

std::vector<Eigen::Vector3f> frame_points(const Frame& frame) {
  std::vector<Eigen::Vector3f> points;
  points.reserve(static_cast<std::size_t>(cv::countNonZero(frame.valid)));
  for (int r = 0; r < frame.height(); ++r) {
    const float* range = frame.range_m.ptr<float>(r);
    const std::uint8_t* valid = frame.valid.ptr<std::uint8_t>(r);
    for (int c = 0; c < frame.width(); ++c) {
      if (!valid[c]) continue;
      const Eigen::Vector3d d = ray_direction(frame.col_azimuth_rad[static_cast<std::size_t>(c)],
                                              frame.row_elevation_rad[static_cast<std::size_t>(r)]);
      points.emplace_back((d * range[c]).cast<float>());
    }
  }
  return points;
}

}  // namespace fovea
