#pragma once
// The scanner's geometry and timing (paper Section 2.2): a resonant horizontal mirror sweeping
// a constant-frequency sinusoid, one scan line per half-period in both directions, and a
// quasi-static vertical mirror holding each line at the elevation the mirror plan asks for.
//
// Timing of frame f (frame period T = 1 / frame_rate_hz):
//   frame start        t_f = f * T
//   flyback            the first flyback_s of the frame, the vertical mirror returns to the top
//                      (no lines are scanned); 0 by default
//   line l starts at   t_f + flyback_s + l * line_period_s, line_period_s = 1 / (2 mirror_hz)
//   sample k of line   t = line start + (k + 0.5) / sample_rate_hz, k in [0, samples_per_line)
// The mirror's phase over a half-period is phi = pi * (k + 0.5) / samples_per_line - pi / 2.
// The central active_samples_per_line samples are measured; the blanking_share of the half
// period nearest the turnarounds (split equally between both ends) is blanked (laser off).
// The amplitude A is chosen so that the active window spans exactly the horizontal field:
//   A = (fov_h / 2) / sin(phi_max), phi_max = (pi / 2) * active / samples_per_line.
// The field may be off-centre (az_center_deg, el_center_deg): the sweep is centred on
// az_center and the uniform rows on el_center.
// Sweep direction alternates with the global half-period index h = round(line start /
// line_period): even h sweeps left to right (az = -A sin phi), odd h right to left.
// Because the sweep is sinusoidal at a constant sample rate, azimuth spacing is densest near
// the turnarounds (|phi| large) and sparsest at the centre.

#include <cstdint>
#include <string>
#include <vector>

#include "fovea/core/field.hpp"

namespace fovea {

/// Every parameter of the simulated TACO scanner; defaults follow the paper. validate() throws
/// ConfigError naming the bad field and its allowed range.
struct ScannerConfig {
  double fov_h_deg = 90.0;                ///< horizontal field of view, (0, 180]
  double fov_v_deg = 62.5;                ///< vertical field of view, (0, 180)
  double sample_rate_hz = 1.0e6;          ///< points per second, (0, 1e9]
  double frame_rate_hz = 25.0;            ///< frames per second, (0, 1000]
  double mirror_frequency_hz = 1000.0;    ///< resonant horizontal mirror, one line per half-period
  double blanking_share = 0.10;           ///< share of each half-period blanked, [0, 0.9]
  double optical_resolution_deg = 0.082;  ///< beam's optical resolution (TACO: 0.082 deg)
  double max_line_step_deg = 0.0;         ///< largest elevation step between lines; 0 = unlimited
  double flyback_s = 0.0;  ///< vertical return time at frame start, [0, frame period)
  /// Centre of the field in sensor axes (a forward lidar often looks a few degrees down):
  /// azimuth in [-90, 90] with the field inside +-180, elevation with the field inside +-90.
  double az_center_deg = 0.0;
  double el_center_deg = 0.0;

  void validate() const;
};

/// Derived, immutable scan geometry. Construct from a validated config.
class ScanGeometry {
 public:
  explicit ScanGeometry(const ScannerConfig& config = {});  // validates

  const ScannerConfig& config() const noexcept { return config_; }
  double fov_h_rad() const noexcept { return fov_h_rad_; }
  double fov_v_rad() const noexcept { return fov_v_rad_; }
  double az_center_rad() const noexcept { return az_center_rad_; }
  double el_center_rad() const noexcept { return el_center_rad_; }
  /// The vertical field: el_center +- fov_v / 2 (every plan's lines must lie in it).
  ElevationInterval field_band() const noexcept {
    return {el_center_rad_ + 0.5 * fov_v_rad_, el_center_rad_ - 0.5 * fov_v_rad_};
  }
  /// The field as World::moving_extent takes it.
  Field field() const noexcept { return {fov_h_rad_, fov_v_rad_, az_center_rad_, el_center_rad_}; }
  double frame_period_s() const noexcept { return 1.0 / config_.frame_rate_hz; }
  double line_period_s() const noexcept { return 1.0 / (2.0 * config_.mirror_frequency_hz); }
  /// Sample slots in one frame period, e.g. 40,000 (1 MHz at 25 Hz).
  int samples_per_frame() const noexcept { return samples_per_frame_; }
  /// Sample slots in one half-period (one line), blanked ones included, e.g. 500.
  int samples_per_line() const noexcept { return samples_per_line_; }
  /// Measured samples per line, e.g. 450 with 10% blanking.
  int active_samples_per_line() const noexcept { return active_samples_; }
  /// Index of the first active sample in a line.
  int first_active_sample() const noexcept { return first_active_; }
  /// Lines per frame: floor((frame period - flyback) / line period), e.g. 80.
  int lines_per_frame() const noexcept { return lines_per_frame_; }
  /// Mirror amplitude A in radians (see the file comment).
  double amplitude_rad() const noexcept { return amplitude_rad_; }

  double frame_start_s(std::uint64_t frame) const noexcept;
  double line_start_s(std::uint64_t frame, int line) const noexcept;
  double sample_time_s(std::uint64_t frame, int line, int sample) const noexcept;
  /// True when line `line` of `frame` sweeps left to right (azimuth decreasing).
  bool sweeps_left_to_right(std::uint64_t frame, int line) const noexcept;
  /// Mirror azimuth of sample k (0 .. samples_per_line - 1) of a line sweeping in the given
  /// direction, radians: az_center -+ A sin phi.
  double sample_azimuth_rad(int sample, bool left_to_right) const noexcept;

  /// Elevation of row i of an evenly spaced grid of `rows` rows (row 0 at the top), radians:
  /// el_center + fov_v / 2 - (i + 0.5) fov_v / rows. This is the uniform plan and
  /// range-sequence formula.
  double uniform_elevation_rad(int row, int rows) const noexcept;
  /// Uniform line spacing V / N in radians.
  double uniform_spacing_rad() const noexcept { return fov_v_rad_ / lines_per_frame_; }

 private:
  ScannerConfig config_;
  double fov_h_rad_ = 0, fov_v_rad_ = 0, amplitude_rad_ = 0;
  double az_center_rad_ = 0, el_center_rad_ = 0;
  int samples_per_frame_ = 0, samples_per_line_ = 0, active_samples_ = 0, first_active_ = 0;
  int lines_per_frame_ = 0;
};

}  // namespace fovea
