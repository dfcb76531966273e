#pragma once
// Dense rendering of any World on a regular spherical grid, every pixel a ray at one instant
// (the frame's time, no rolling shutter): what `fovea export` writes as a range sequence, and
// the dense ground truth the evaluation uses.

#include <cstdint>

#include "fovea/core/frame.hpp"
#include "fovea/sensor/world.hpp"

namespace fovea::sensor {

struct DenseGrid {
  int width = 366;          ///< columns, (0, 20000]
  int height = 254;         ///< rows, (0, 20000]
  double fov_h_deg = 90.0;  ///< (0, 180]
  double fov_v_deg = 62.5;  ///< (0, 180)
  double az_center_deg = 0.0;  ///< the grid's centre (an off-centre field), [-90, 90]
  double el_center_deg = 0.0;  ///< [-89, 89], the grid inside +-90 deg
  void validate() const;
};

/// Renders world frame `frame` at time frame / frame_rate_hz on the grid, with the
/// range-sequence pixel convention (column 0 at the left edge, azimuth decreasing; row 0 at
/// the top). Noise-free. Truth is filled when the world has it (255 moving, 0 background).
/// The frame's odometry is the world's true pose.
///
/// Details: pixel (i, j) casts az = az_center + fov_h/2 - (j + 0.5) fov_h / width,
/// el = el_center + fov_v/2 - (i + 0.5) fov_v / height (stored in col_azimuth_rad /
/// row_elevation_rad); range_m is 0 and valid 0
/// where nothing is hit; intensity = reflectivity * cos_incidence; truth is empty when
/// world.info().has_truth is false, and 170 (unknown) for rays whose hit carries no truth.
/// kind is uniform whatever the frame number; plan is left empty (no mirror plan: every pixel
/// is a ray at one instant); start_time_s = end_time_s = the render time; odometry is nullopt
/// when the world has no true pose. Throws ConfigError (fields "export.width", "export.height",
/// "export.fov_h_deg", "export.fov_v_deg", "export.az_center_deg", "export.el_center_deg") for a
/// bad grid. Cost: one world cast per pixel
/// (about 12 ms for the default grid on a built-in scene).
Frame render_dense(const World& world, std::uint32_t frame, const DenseGrid& grid);

}  // namespace fovea::sensor
