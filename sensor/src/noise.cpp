// Validation of the scanner's noise and odometry settings (ranges documented in scanner.hpp).

#include "fovea/core/errors.hpp"
#include "fovea/sensor/scanner.hpp"

namespace fovea::sensor {

void NoiseConfig::validate() const {
  require_in_range("sensor.noise.range_sigma_m", range_sigma_m, 0.0, 1.0);
  require_in_half_open("sensor.noise.max_range_m", max_range_m, 0.0, 1000.0);
  require_in_half_open("sensor.noise.grazing_limit_deg", grazing_limit_deg, 0.0, 90.0);
  require_in_range("sensor.noise.dropout_probability", dropout_probability, 0.0, 1.0);
  require_in_range("sensor.noise.mixed_pixel_probability", mixed_pixel_probability, 0.0, 1.0);
  require_in_range("sensor.noise.vibration_sigma_deg", vibration_sigma_deg, 0.0, 5.0);
  require_in_half_open("sensor.noise.vibration_hz", vibration_hz, 0.0, 1000.0);
}

void OdometryConfig::validate() const {
  require_in_range("sensor.odometry.translation_sigma_m", translation_sigma_m, 0.0, 1.0);
  require_in_range("sensor.odometry.rotation_sigma_deg", rotation_sigma_deg, 0.0, 10.0);
}

}  // namespace fovea::sensor
