#pragma once
// How `fovea sensor`, `node` and `client` report their statistics: periodically while they run
// and once when they stop (console and --stats-json).

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

#include "fovea/runtime/run_control.hpp"
#include "options.hpp"

namespace fovea::app {

/// When `fovea sensor`, `node` and `client` stop and how they report while they run.
struct StopOptions {
  std::uint64_t frames = 0;  ///< 0: no frame limit (the sensor: the source's length)
  double duration_s = 0.0;   ///< 0: no time limit
  bool stats = false;
  double stats_every_s = 5.0;
  std::string stats_json;
};

/// Registers --frames (`frames_help` says what it counts), --duration, --stats, --stats-every
/// and --stats-json, in that order.
inline void add_stop_options(CLI::App* cmd, StopOptions& o, const std::string& frames_help) {
  cmd->add_option("--frames", o.frames, frames_help);
  cmd->add_option("--duration", o.duration_s, "stop after this many seconds (0: no limit)");
  cmd->add_flag("--stats", o.stats, "print statistics every few seconds");
  cmd->add_option("--stats-every", o.stats_every_s, "seconds between statistics")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 3600.0));
  cmd->add_option("--stats-json", o.stats_json, "write the statistics as JSON at exit");
}

/// The limits of runtime::run_until: --duration, and a report every --stats-every when the
/// statistics are printed or `report` (a recording takes them too).
inline runtime::RunLimits run_limits(const StopOptions& o, bool report) {
  runtime::RunLimits limits;
  if (o.duration_s > 0) limits.duration = std::chrono::duration<double>(o.duration_s);
  if (o.stats || report) limits.report_every = std::chrono::duration<double>(o.stats_every_s);
  return limits;
}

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
