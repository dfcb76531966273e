#pragma once
// Angle helpers. Internally fovea uses radians; configuration and files use degrees.

#include <numbers>

namespace fovea {

constexpr double kPi = std::numbers::pi;
constexpr double deg_to_rad(double deg) noexcept { return deg * kPi / 180.0; }
constexpr double rad_to_deg(double rad) noexcept { return rad * 180.0 / kPi; }

}  // namespace fovea
