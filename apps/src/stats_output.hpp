#pragma once
// How `fovea sensor`, `node` and `client` report their statistics: periodically while they run
// and once when they stop (console and --stats-json).

#include <cstdio>
#include <string>

#include "options.hpp"

namespace fovea::app {

/// Prints one statistics block and flushes (so a piped log shows it at once).
template <typename Stats>
void print_stats(const Stats& stats) {
  // format_stats and to_json are found by argument-dependent lookup in fovea::runtime.
  std::printf("%s\n", format_stats(stats).c_str());
  std::fflush(stdout);
}

/// The closing report: "fovea <program>: stopped (<why>)", the statistics, and the JSON file
/// when `json_path` is not empty (throws std::runtime_error naming it when it cannot be written).
template <typename Stats>
void report_stopped(const char* program, const std::string& why, const Stats& stats,
                    const std::string& json_path) {
  std::printf("fovea %s: stopped (%s)\n", program, why.c_str());
  print_stats(stats);
  if (!json_path.empty()) write_text_file(json_path, to_json(stats));
}

}  // namespace fovea::app
