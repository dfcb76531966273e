#pragma once
// Elevation intervals and the scanner's field, in sensor axes (see geometry.hpp), radians.

namespace fovea {

/// A closed elevation interval, radians, top >= bottom.
struct ElevationInterval {
  double top_rad = 0.0;
  double bottom_rad = 0.0;
  double extent_rad() const noexcept { return top_rad - bottom_rad; }
};

/// A scanner's field in sensor axes: fov_h x fov_v centred on (az_center, el_center).
struct Field {
  double fov_h_rad = 0.0;
  double fov_v_rad = 0.0;
  double az_center_rad = 0.0;
  double el_center_rad = 0.0;
  double top_rad() const noexcept { return el_center_rad + 0.5 * fov_v_rad; }
  double bottom_rad() const noexcept { return el_center_rad - 0.5 * fov_v_rad; }
  double left_rad() const noexcept { return az_center_rad + 0.5 * fov_h_rad; }
  double right_rad() const noexcept { return az_center_rad - 0.5 * fov_h_rad; }
};

}  // namespace fovea
