#pragma once
// Typed exceptions for set-up errors. The real-time path never throws across the loop: it
// returns errors as values and counts them (see each module's header).

#include <stdexcept>
#include <string>

namespace fovea {

/// A configuration value is out of its allowed range. `field()` names it, e.g.
/// "scanner.fov_h_deg", and what() reads "scanner.fov_h_deg = -3: must be in (0, 180]".
class ConfigError : public std::invalid_argument {
 public:
  ConfigError(std::string field, const std::string& message)
      : std::invalid_argument(field + ": " + message), field_(std::move(field)) {}
  const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

/// A file or folder does not follow its format. `path()` names the offending file.
class FormatError : public std::runtime_error {
 public:
  FormatError(std::string path, const std::string& message)
      : std::runtime_error(path + ": " + message), path_(std::move(path)) {}
  const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
};

/// Throws ConfigError unless lo <= value <= hi (and value is finite).
void require_in_range(const std::string& field, double value, double lo, double hi);
/// Throws ConfigError unless lo < value <= hi (and value is finite).
void require_in_half_open(const std::string& field, double value, double lo, double hi);

}  // namespace fovea
