#pragma once
// Command-line options shared by `run`, `eval`, `demo` and `node`, turned into a validated
// LoopConfig.

#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "fovea/loop/foveation_loop.hpp"
#include "fovea/loop/methods.hpp"
#include "fovea/loop/source.hpp"

namespace fovea::app {

/// The default of --method (the methods: fovea/loop/methods.hpp).
inline constexpr const char* kDefaultMethod = "motion";
using loop::apply_method;
using loop::method_names;

struct LoopOptions {
  loop::LoopConfig config;
  std::string method = kDefaultMethod;
  std::string steering = "pipelined";
  bool no_heuristics = false;
  std::vector<std::string> set;  ///< --set NAME=VALUE, in order
  /// The options that override the method's choices when given.
  CLI::Option* attention = nullptr;
  CLI::Option* planner = nullptr;
  CLI::Option* depth = nullptr;
  CLI::Option* steering_option = nullptr;
  CLI::Option* refine = nullptr;
  CLI::Option* ego_motion_option = nullptr;
  std::string ego_motion = "off";  ///< --ego-motion off|auto|scan|refine (when given)
};

/// Registers --method, --attention, --planner, --steering, --no-heuristics, --pipeline-depth,
/// --outside-share, --margin-deg, --threshold, --refine/--no-refine (zoom refinement;
/// --refine-margin-deg, --refine-tolerance-m), --ego-motion off|auto|scan|refine and --set NAME=VALUE (any steering parameter,
/// e.g. attention.background.min_component_cols=4; repeatable) on `command`, writing into
/// `options`.
void add_loop_options(CLI::App* command, LoopOptions& options);

/// The validated config: the method's choices, each overridden by its option when given, then
/// --set applied in order, then --no-heuristics (throws ConfigError naming the bad field,
/// CLI::ValidationError for a --set that is not NAME=VALUE or names no parameter).
loop::LoopConfig loop_config(const LoopOptions& options);

/// A source whose camera moves but that reports no pose, run with --ego-motion off: the model
/// then takes the sensor as still, which a new user would not guess. Warns (stderr, once per
/// source and process) and names --ego-motion auto; returns whether it warned.
bool warn_if_motion_unknown(const loop::SourceSpec& spec, const loop::LoopConfig& config);

/// Writes `value` (anything with operator<<, e.g. nlohmann::json) and a newline to `path`;
/// throws std::runtime_error naming the file when it cannot be written.
template <typename T>
void write_text_file(const std::string& path, const T& value) {
  std::ofstream out(path);
  out << value << "\n";
  if (!out) throw std::runtime_error("cannot write " + path);
}

/// Parses "0,30,60" into frame numbers; throws CLI::ValidationError naming the bad item.
std::vector<std::uint64_t> parse_frame_list(const std::string& text);

}  // namespace fovea::app
