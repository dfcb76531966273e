#pragma once
// Dense rendering of any World on a regular spherical grid, every pixel a ray at one instant
// (the frame's time, no rolling shutter): what `fovea export` writes as a range sequence, and
// the dense ground truth the evaluation uses.

#include <cstdint>

#include "fovea/core/frame.hpp"
#include "fovea/sensor/world.hpp"

namespace fovea::sensor {

struct DenseGrid {
  int width = 366;           ///< columns, (0, 20000]
  int height = 254;          ///< rows, (0, 20000]
  double fov_h_deg = 90.0;
  double fov_v_deg = 62.5;
  void validate() const;
};

/// Renders world frame `frame` at time frame / frame_rate_hz on the grid, with the
/// range-sequence pixel convention (column 0 at the left edge, azimuth decreasing; row 0 at
/// the top). Noise-free. Truth is filled when the world has it (255 moving, 0 background).
/// The frame's odometry is the world's true pose.
Frame render_dense(const World& world, std::uint32_t frame, const DenseGrid& grid);

}  // namespace fovea::sensor
