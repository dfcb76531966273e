// fovea: the control loop of a foveating laser scanner, its simulator and its evaluation.

#include <spdlog/spdlog.h>

#include <exception>
#include <iostream>

#include "commands.hpp"
#include "fovea/core/errors.hpp"
#include "fovea/runtime/memory.hpp"

int main(int argc, char** argv) {
  // Every command streams or loops over frames: reuse their buffers rather than fault them in
  // afresh each frame (fovea/runtime/memory.hpp).
  fovea::runtime::keep_freed_memory();
  CLI::App app{"fovea: makes a foveating 3D laser scanner look where it matters"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "fovea 0.1.0");
  fovea::app::add_scenes_command(app);
  fovea::app::add_export_command(app);
  fovea::app::add_info_command(app);
  fovea::app::add_import_command(app);
  fovea::app::add_preview_command(app);
  fovea::app::add_run_command(app);
  fovea::app::add_eval_command(app);
  fovea::app::add_demo_command(app);
  fovea::app::add_sensor_command(app);
  fovea::app::add_node_command(app);
  fovea::app::add_client_command(app);
  fovea::app::add_bench_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const fovea::ConfigError& e) {
    std::cerr << "fovea: bad configuration: " << e.what() << "\n";
    return 2;
  } catch (const fovea::FormatError& e) {
    std::cerr << "fovea: bad input: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "fovea: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
