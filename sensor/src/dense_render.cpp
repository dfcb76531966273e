#include "fovea/sensor/dense_render.hpp"

#include <cmath>
#include <optional>
#include <string>

#include "fovea/core/errors.hpp"
#include "fovea/core/frame.hpp"
#include "fovea/core/units.hpp"

namespace fovea::sensor {

void DenseGrid::validate() const {
  require_in_half_open("export.width", width, 0.0, 20000.0);
  require_in_half_open("export.height", height, 0.0, 20000.0);
  require_in_half_open("export.fov_h_deg", fov_h_deg, 0.0, 180.0);
  if (!(fov_v_deg > 0.0 && fov_v_deg < 180.0)) {  // also rejects NaN
    throw ConfigError("export.fov_v_deg",
                      std::to_string(fov_v_deg) + " is outside the allowed range (0, 180)");
  }
  require_in_range("export.az_center_deg", az_center_deg, -90.0, 90.0);
  require_in_range("export.el_center_deg", el_center_deg, -89.0, 89.0);
  if (std::abs(el_center_deg) + 0.5 * fov_v_deg > 90.0) {
    throw ConfigError("export.el_center_deg", std::to_string(el_center_deg) +
                                                  " puts the grid (+-fov_v_deg / 2 around it) "
                                                  "beyond +-90 deg");
  }
}

Frame render_dense(const World& world, std::uint32_t frame, const DenseGrid& grid) {
  grid.validate();
  const WorldInfo& info = world.info();
  const double time_s = frame / info.frame_rate_hz;
  const double fov_h = deg_to_rad(grid.fov_h_deg), fov_v = deg_to_rad(grid.fov_v_deg);
  const double az_c = deg_to_rad(grid.az_center_deg), el_c = deg_to_rad(grid.el_center_deg);

  Frame out;
  out.number = frame;
  out.kind = FrameKind::uniform;
  out.plan.kind = FrameKind::uniform;  // no mirror plan: every pixel is a ray at one instant
  out.start_time_s = time_s;
  out.end_time_s = time_s;
  out.row_elevation_rad.resize(static_cast<std::size_t>(grid.height));
  out.col_azimuth_rad.resize(static_cast<std::size_t>(grid.width));
  for (int i = 0; i < grid.height; ++i) {
    out.row_elevation_rad[static_cast<std::size_t>(i)] =
        el_c + 0.5 * fov_v - (i + 0.5) * fov_v / grid.height;
  }
  for (int j = 0; j < grid.width; ++j) {
    out.col_azimuth_rad[static_cast<std::size_t>(j)] =
        az_c + 0.5 * fov_h - (j + 0.5) * fov_h / grid.width;
  }
  out.range_m = cv::Mat1f(grid.height, grid.width, 0.0f);
  out.intensity = cv::Mat1f(grid.height, grid.width, 0.0f);
  out.valid = cv::Mat1b(grid.height, grid.width, std::uint8_t{0});
  if (info.has_truth) out.truth = cv::Mat1b(grid.height, grid.width, kTruthBackground);

  for (int i = 0; i < grid.height; ++i) {
    const double el = out.row_elevation_rad[static_cast<std::size_t>(i)];
    for (int j = 0; j < grid.width; ++j) {
      const WorldHit hit =
          world.cast(time_s, frame, out.col_azimuth_rad[static_cast<std::size_t>(j)], el);
      if (info.has_truth && !hit.has_truth) out.truth(i, j) = kTruthUnknown;
      if (!hit.hit) continue;
      out.range_m(i, j) = static_cast<float>(hit.range_m);
      out.intensity(i, j) = static_cast<float>(hit.reflectivity * hit.cos_incidence);
      out.valid(i, j) = 255;
      if (info.has_truth && hit.has_truth && hit.moving) out.truth(i, j) = kTruthMoving;
    }
  }
  if (const std::optional<Pose> pose = world.true_pose(time_s, frame)) {
    out.odometry = StampedPose{time_s, *pose};
  }
  return out;
}

}  // namespace fovea::sensor
