#pragma once
// JSON rendering of a DurationSummary: {"count", "median", "p99", "max", "mean"} in ms, null
// when there is no value.

#include <nlohmann/json.hpp>

#include "fovea/runtime/stats.hpp"

namespace fovea::runtime::detail {

inline nlohmann::json summary_json(const DurationSummary& s) {
  auto value = [](const std::optional<double>& v) -> nlohmann::json {
    return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
  };
  return {{"count", s.count},
          {"median", value(s.median_ms)},
          {"p99", value(s.p99_ms)},
          {"max", value(s.max_ms)},
          {"mean", value(s.mean_ms)}};
}

}  // namespace fovea::runtime::detail
