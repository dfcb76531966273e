#pragma once
// Config tests from a parameter table: for every row, the default is in range and validates,
// both range ends are accepted, a value just outside either end (and NaN) is refused by the
// config's validate() with a ConfigError naming prefix + name, and set_by_name refuses it too.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "fovea/core/errors.hpp"
#include "fovea/core/param_table.hpp"

namespace fovea::test {

// The field of the ConfigError that config.validate() throws, "" when it accepts.
template <typename Config>
std::string refused_field(const Config& config) {
  try {
    config.validate();
  } catch (const ConfigError& e) {
    return e.field();
  }
  return "";
}

template <typename Config>
void assign(const Param<Config>& p, Config& config, double v) {
  if (param_is_flag(p)) {
    config.*std::get<bool Config::*>(p.member) = v != 0.0;
  } else if (param_is_integer(p)) {
    config.*std::get<int Config::*>(p.member) = static_cast<int>(v);
  } else {
    config.*std::get<double Config::*>(p.member) = v;
  }
}

// `base` must validate; rows whose range depends on another field are checked at base's values.
template <typename Config>
void check_param_table(ParamTable<Config> table, const std::string& prefix,
                       const Config& base = Config{}) {
  ASSERT_FALSE(table.empty());
  ASSERT_EQ(refused_field(base), "");
  for (const Param<Config>& p : table) {
    const std::string field = prefix + std::string(p.name);
    SCOPED_TRACE(field);
    EXPECT_FALSE(p.meaning.empty());
    EXPECT_EQ(find_param(table, p.name), &p) << "duplicate name";
    EXPECT_TRUE(p.range.contains(param_value(p, Config{}))) << "default outside its range";
    if (param_is_flag(p)) {
      Config c = base;
      EXPECT_NE(set_by_name(table, c, p.name, 0.5), "");
      EXPECT_EQ(set_by_name(table, c, p.name, 1.0), "");
      EXPECT_EQ(param_value(p, c), 1.0);
      continue;
    }
    const double step = param_is_integer(p) ? 1.0 : std::max(1e-6, 1e-6 * std::abs(p.range.hi));
    const double lo_ok = p.range.lo_open ? p.range.lo + step : p.range.lo;
    for (const double ok : {lo_ok, p.range.hi}) {
      Config c = base;
      assign(p, c, ok);
      EXPECT_EQ(refused_field(c), "") << "refused " << ok;
      Config d = base;
      EXPECT_EQ(set_by_name(table, d, p.name, ok), "") << ok;
    }
    const double lo_bad = p.range.lo_open ? p.range.lo : p.range.lo - step;
    for (const double bad : {lo_bad, p.range.hi + step}) {
      Config c = base;
      assign(p, c, bad);
      EXPECT_EQ(refused_field(c), field) << "accepted " << bad;
      Config d = base;
      EXPECT_NE(set_by_name(table, d, p.name, bad), "") << bad;
      EXPECT_EQ(param_value(p, d), param_value(p, base)) << "changed by a refused value";
    }
    if (!param_is_integer(p)) {
      Config c = base;
      assign(p, c, std::numeric_limits<double>::quiet_NaN());
      EXPECT_EQ(refused_field(c), field);
    } else {
      Config d = base;
      EXPECT_NE(set_by_name(table, d, p.name, lo_ok + 0.5), "");
    }
  }
}

}  // namespace fovea::test
