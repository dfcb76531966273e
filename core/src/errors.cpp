#include "fovea/core/errors.hpp"

#include <cmath>
#include <sstream>

namespace fovea {
namespace {
std::string describe(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}
}  // namespace

void require_in_range(const std::string& field, double value, double lo, double hi) {
  if (!std::isfinite(value) || value < lo || value > hi) {
    throw ConfigError(field, describe(value) + " is outside the allowed range [" + describe(lo) +
                                 ", " + describe(hi) + "]");
  }
}

void require_in_half_open(const std::string& field, double value, double lo, double hi) {
  if (!std::isfinite(value) || value <= lo || value > hi) {
    throw ConfigError(field, describe(value) + " is outside the allowed range (" + describe(lo) +
                                 ", " + describe(hi) + "]");
  }
}

}  // namespace fovea
