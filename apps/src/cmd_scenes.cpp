#include <iostream>

#include "commands.hpp"
#include "fovea/sensor/scenes.hpp"

namespace fovea::app {

void add_scenes_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("scenes", "list the built-in scenes");
  cmd->callback([] {
    for (const auto& scene : sensor::builtin_scenes()) {
      const sensor::SceneSpec spec = sensor::make_builtin_scene(scene.name);
      const auto& info = spec.world->info();
      std::cout << (scene.paper_sequence >= 0 ? std::to_string(scene.paper_sequence) : "-")
                << "  " << scene.name << "  (" << info.frames << " frames at "
                << info.frame_rate_hz << " Hz, sensor " << (info.camera_moving ? "moving" : "static")
                << ")\n     " << scene.summary << "\n";
    }
  });
}

}  // namespace fovea::app
