#pragma once
// A configuration's parameters as one declarative table: each row names a field, points at
// it, gives its allowed range and a one-line meaning. Validation, setting by name (the CLI's
// --set, the node's set_attention input), the docs list and the config tests all read the
// table, so a parameter is added in one place: its member (with its default) and its row.

#include <cmath>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <variant>

#include "fovea/core/errors.hpp"

namespace fovea {

/// Allowed values of a number: [lo, hi], or (lo, hi] when lo_open.
struct ParamRange {
  double lo = 0.0;
  double hi = 0.0;
  bool lo_open = false;

  bool contains(double v) const { return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi; }
  /// "[0, 1]" or "(0, 1]".
  std::string text() const {
    std::ostringstream out;
    out << (lo_open ? '(' : '[') << lo << ", " << hi << ']';
    return out.str();
  }
};
constexpr ParamRange closed(double lo, double hi) { return {lo, hi, false}; }
constexpr ParamRange above(double lo, double hi) { return {lo, hi, true}; }  ///< (lo, hi]

/// One row: a real, an integer or a boolean member of Config (booleans have no range).
template <typename Config>
struct Param {
  std::string_view name;  ///< the field's name, e.g. "match_sigmas"
  std::variant<double Config::*, int Config::*, bool Config::*> member;
  ParamRange range;
  std::string_view meaning;  ///< one line: what it does, with its unit
};

template <typename Config>
using ParamTable = std::span<const Param<Config>>;

template <typename Config>
Param<Config> real(std::string_view name, double Config::*m, ParamRange r, std::string_view what) {
  return {name, m, r, what};
}
template <typename Config>
Param<Config> integer(std::string_view name, int Config::*m, ParamRange r, std::string_view what) {
  return {name, m, r, what};
}
template <typename Config>
Param<Config> flag(std::string_view name, bool Config::*m, std::string_view what) {
  return {name, m, closed(0, 1), what};
}

/// The row named `name`, or nullptr.
template <typename Config>
const Param<Config>* find_param(ParamTable<Config> table, std::string_view name) {
  for (const Param<Config>& p : table) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

/// The row's value in `config` as a number (booleans 0 or 1).
template <typename Config>
double param_value(const Param<Config>& p, const Config& config) {
  return std::visit([&config](auto m) { return static_cast<double>(config.*m); }, p.member);
}

template <typename Config>
bool param_is_flag(const Param<Config>& p) {
  return std::holds_alternative<bool Config::*>(p.member);
}
template <typename Config>
bool param_is_integer(const Param<Config>& p) {
  return std::holds_alternative<int Config::*>(p.member);
}

/// Throws ConfigError(prefix + name, ...) for the first row whose value is outside its range.
template <typename Config>
void validate_all(ParamTable<Config> table, const Config& config, std::string_view prefix) {
  for (const Param<Config>& p : table) {
    if (param_is_flag(p)) continue;
    const std::string field = std::string(prefix) + std::string(p.name);
    const double v = param_value(p, config);
    if (p.range.lo_open) {
      require_in_half_open(field, v, p.range.lo, p.range.hi);
    } else {
      require_in_range(field, v, p.range.lo, p.range.hi);
    }
  }
}

/// Sets the row named `name` to `value`. Returns "" when set, else why not ("not a
/// parameter", "must be 0 or 1", "must be an integer", out of range); `config` is then
/// unchanged. Cross-field rules stay with the config's validate().
template <typename Config>
std::string set_by_name(ParamTable<Config> table, Config& config, std::string_view name,
                        double value) {
  const Param<Config>* p = find_param(table, name);
  if (p == nullptr) return "is not a parameter";
  if (!std::isfinite(value)) return "is not finite";
  if (param_is_flag(*p)) {
    if (value != 0.0 && value != 1.0) return "must be 0 or 1";
    config.*std::get<bool Config::*>(p->member) = value == 1.0;
    return "";
  }
  if (param_is_integer(*p) && value != std::floor(value)) return "must be an integer";
  if (!p->range.contains(value)) {
    std::ostringstream out;
    out << "= " << value << " is outside the allowed range " << p->range.text();
    return out.str();
  }
  if (param_is_integer(*p)) {
    config.*std::get<int Config::*>(p->member) = static_cast<int>(value);
  } else {
    config.*std::get<double Config::*>(p->member) = value;
  }
  return "";
}

/// One markdown table row per parameter: `prefix.name` | range (or 0 / 1) | default (from a
/// default-constructed Config) | meaning. The docs list is this text.
template <typename Config>
std::string param_markdown_rows(ParamTable<Config> table, std::string_view prefix) {
  static const Config defaults{};
  std::ostringstream out;
  for (const Param<Config>& p : table) {
    out << "| `" << prefix << p.name << "` | ";
    if (param_is_flag(p)) {
      out << "0 / 1";
    } else {
      out << p.range.text() << (param_is_integer(p) ? " integer" : "");
    }
    out << " | " << param_value(p, defaults) << " | " << p.meaning << " |\n";
  }
  return out.str();
}

}  // namespace fovea
