#pragma once
// The `fovea` command's subcommands. Each registers its options on a CLI11 app and runs when
// chosen. Parsing of options happens here only; the libraries take validated config structs.

#include <CLI/CLI.hpp>

namespace fovea::app {

void add_scenes_command(CLI::App& app);
void add_export_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_import_command(CLI::App& app);
void add_preview_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_demo_command(CLI::App& app);
void add_sensor_command(CLI::App& app);
void add_node_command(CLI::App& app);
void add_client_command(CLI::App& app);
void add_bench_command(CLI::App& app);

}  // namespace fovea::app
