#include "fovea/core/scan_geometry.hpp"

#include <cmath>
#include <limits>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"

namespace fovea {
namespace {

// A ratio that must be a whole number (samples per frame, samples per line): within 1e-6.
int whole_ratio(const std::string& field, double numerator, double denominator) {
  const double ratio = numerator / denominator;
  const double rounded = std::round(ratio);
  // Checked before the cast below: a ratio beyond int is undefined behaviour to convert (found
  // by fuzz/protocol.cpp: a sensor_hello with a mirror_frequency_hz of 1e-200).
  if (!(rounded <= static_cast<double>(std::numeric_limits<int>::max()))) {
    throw ConfigError(field, "gives " + std::to_string(ratio) + " samples, more than " +
                                 std::to_string(std::numeric_limits<int>::max()));
  }
  if (rounded < 1.0 || std::abs(ratio - rounded) > 1e-6 * std::max(1.0, ratio)) {
    throw ConfigError(
        field, "gives " + std::to_string(ratio) + " samples, which must be a whole number >= 1");
  }
  return static_cast<int>(rounded);
}

}  // namespace

void ScannerConfig::validate() const {
  require_in_half_open("scanner.fov_h_deg", fov_h_deg, 0.0, 180.0);
  require_in_half_open("scanner.fov_v_deg", fov_v_deg, 0.0, 179.0);
  require_in_half_open("scanner.sample_rate_hz", sample_rate_hz, 0.0, 1e9);
  require_in_half_open("scanner.frame_rate_hz", frame_rate_hz, 0.0, 1000.0);
  require_in_half_open("scanner.mirror_frequency_hz", mirror_frequency_hz, 0.0, 1e6);
  require_in_range("scanner.blanking_share", blanking_share, 0.0, 0.9);
  require_in_half_open("scanner.optical_resolution_deg", optical_resolution_deg, 0.0, 10.0);
  require_in_range("scanner.max_line_step_deg", max_line_step_deg, 0.0, 180.0);
  require_in_range("scanner.flyback_s", flyback_s, 0.0, 1.0);
  require_in_range("scanner.az_center_deg", az_center_deg, -90.0, 90.0);
  if (std::abs(az_center_deg) + 0.5 * fov_h_deg > 180.0) {
    throw ConfigError("scanner.az_center_deg", std::to_string(az_center_deg) +
                                                   " puts the field (+-fov_h_deg / 2 around it) "
                                                   "beyond +-180 deg");
  }
  require_in_range("scanner.el_center_deg", el_center_deg, -89.0, 89.0);
  if (std::abs(el_center_deg) + 0.5 * fov_v_deg > 90.0) {
    throw ConfigError("scanner.el_center_deg", std::to_string(el_center_deg) +
                                                   " puts the field (+-fov_v_deg / 2 around it) "
                                                   "beyond +-90 deg");
  }
  if (flyback_s >= 1.0 / frame_rate_hz) {
    throw ConfigError("scanner.flyback_s", "must be shorter than the frame period");
  }
  whole_ratio("scanner.sample_rate_hz / scanner.frame_rate_hz", sample_rate_hz, frame_rate_hz);
  const int per_line = whole_ratio("scanner.sample_rate_hz / (2 scanner.mirror_frequency_hz)",
                                   sample_rate_hz, 2.0 * mirror_frequency_hz);
  const double lines = (1.0 / frame_rate_hz - flyback_s) * 2.0 * mirror_frequency_hz;
  // Not implied by the ratios above: with denormal rates 1 / frame_rate_hz overflows to inf
  // (found by fuzz/plan.cpp: frame_rate_hz = 8e-313, mirror_frequency_hz = 2e-310).
  if (!(lines <= static_cast<double>(std::numeric_limits<int>::max()))) {
    throw ConfigError("scanner.mirror_frequency_hz",
                      "gives " + std::to_string(lines) + " lines per frame, more than " +
                          std::to_string(std::numeric_limits<int>::max()));
  }
  if (std::floor(lines + 1e-9) < 2.0) {
    throw ConfigError("scanner.mirror_frequency_hz",
                      "gives fewer than 2 lines per frame at this frame rate and flyback");
  }
  if (per_line - static_cast<int>(std::round(per_line * blanking_share)) < 2) {
    throw ConfigError("scanner.blanking_share", "leaves fewer than 2 active samples per line");
  }
  // A step limit below the uniform spacing would forbid the uniform plan itself, which every
  // uniform frame is scanned with (found by fuzz/plan.cpp: max_line_step_deg = 5e-310).
  const double uniform_spacing_deg = fov_v_deg / std::floor(lines + 1e-9);
  if (max_line_step_deg > 0.0 && max_line_step_deg < uniform_spacing_deg) {
    throw ConfigError("scanner.max_line_step_deg",
                      std::to_string(max_line_step_deg) + " is below the uniform line spacing " +
                          std::to_string(uniform_spacing_deg) +
                          " deg (fov_v_deg / lines per frame), so not even the uniform plan "
                          "could be scanned; 0 = unlimited");
  }
}

ScanGeometry::ScanGeometry(const ScannerConfig& config) : config_(config) {
  config_.validate();
  fov_h_rad_ = deg_to_rad(config_.fov_h_deg);
  fov_v_rad_ = deg_to_rad(config_.fov_v_deg);
  az_center_rad_ = deg_to_rad(config_.az_center_deg);
  el_center_rad_ = deg_to_rad(config_.el_center_deg);
  samples_per_frame_ = static_cast<int>(std::round(config_.sample_rate_hz / config_.frame_rate_hz));
  samples_per_line_ =
      static_cast<int>(std::round(config_.sample_rate_hz / (2.0 * config_.mirror_frequency_hz)));
  const int blanked = static_cast<int>(std::round(samples_per_line_ * config_.blanking_share));
  active_samples_ = samples_per_line_ - blanked;
  first_active_ = blanked / 2;
  lines_per_frame_ = static_cast<int>(std::floor((1.0 / config_.frame_rate_hz - config_.flyback_s) *
                                                     2.0 * config_.mirror_frequency_hz +
                                                 1e-9));
  const double phi_max = 0.5 * kPi * active_samples_ / samples_per_line_;
  amplitude_rad_ = 0.5 * fov_h_rad_ / std::sin(phi_max);
}

double ScanGeometry::frame_start_s(std::uint64_t frame) const noexcept {
  return static_cast<double>(frame) / config_.frame_rate_hz;
}

double ScanGeometry::line_start_s(std::uint64_t frame, int line) const noexcept {
  return frame_start_s(frame) + config_.flyback_s + line * line_period_s();
}

double ScanGeometry::sample_time_s(std::uint64_t frame, int line, int sample) const noexcept {
  return line_start_s(frame, line) + (sample + 0.5) / config_.sample_rate_hz;
}

bool ScanGeometry::sweeps_left_to_right(std::uint64_t frame, int line) const noexcept {
  const auto h = static_cast<long long>(std::llround(line_start_s(frame, line) / line_period_s()));
  return h % 2 == 0;
}

double ScanGeometry::sample_azimuth_rad(int sample, bool left_to_right) const noexcept {
  const double phi = kPi * (sample + 0.5) / samples_per_line_ - 0.5 * kPi;
  const double s = amplitude_rad_ * std::sin(phi);
  return az_center_rad_ + (left_to_right ? -s : s);
}

double ScanGeometry::uniform_elevation_rad(int row, int rows) const noexcept {
  return el_center_rad_ + 0.5 * fov_v_rad_ - (row + 0.5) * fov_v_rad_ / rows;
}

}  // namespace fovea
