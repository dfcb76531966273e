#pragma once
// Command-line options shared by `run`, `eval` and `demo`, turned into a validated LoopConfig.

#include <string>

#include <CLI/CLI.hpp>

#include "fovea/loop/foveation_loop.hpp"

namespace fovea::app {

struct LoopOptions {
  loop::LoopConfig config;
  bool no_heuristics = false;
};

/// Registers --attention, --planner, --no-heuristics, --pipeline-depth, --outside-share,
/// --margin-deg, --threshold on `command`, writing into `options`.
void add_loop_options(CLI::App* command, LoopOptions& options);

/// The validated config (throws ConfigError naming the bad field).
loop::LoopConfig loop_config(const LoopOptions& options);

/// Parses "0,30,60" into frame numbers; throws CLI::ValidationError naming the bad item.
std::vector<std::uint64_t> parse_frame_list(const std::string& text);

}  // namespace fovea::app
