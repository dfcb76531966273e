#include <iostream>
#include <memory>

#include "commands.hpp"
#include "fovea/core/units.hpp"
#include "fovea/io/range_sequence.hpp"
#include "fovea/sensor/dense_render.hpp"
#include "fovea/sensor/scenes.hpp"

namespace fovea::app {
namespace {

struct ExportOptions {
  std::string scene;
  std::string folder;
  sensor::DenseGrid grid;
  std::uint32_t frames = 0;  // 0 = all
  bool overwrite = false;
};

void run_export(const ExportOptions& o) {
  o.grid.validate();
  const sensor::SceneSpec spec = sensor::make_builtin_scene(o.scene);
  const sensor::WorldInfo& info = spec.world->info();
  const std::uint32_t frames = o.frames == 0 ? info.frames : std::min(o.frames, info.frames);

  io::SequenceMeta meta;
  meta.name = info.name;
  meta.frames = frames;
  meta.width = o.grid.width;
  meta.height = o.grid.height;
  meta.frame_rate_hz = info.frame_rate_hz;
  meta.range_unit_m = 0.001;
  meta.max_range_m = info.max_range_m;
  meta.projection = io::Projection::spherical;
  meta.fov_h_deg = o.grid.fov_h_deg;
  meta.fov_v_deg = o.grid.fov_v_deg;
  meta.camera_motion = info.camera_moving ? "moving" : "static";
  meta.description = info.description + " (exported by fovea from its built-in scene, noise-free)";

  io::RangeSequenceWriter writer(o.folder, meta, o.overwrite);
  for (std::uint32_t f = 0; f < frames; ++f) {
    const Frame dense = sensor::render_dense(*spec.world, f, o.grid);
    io::SequenceFrame out;
    out.range_m = dense.range_m;
    out.intensity = dense.intensity;
    out.truth = dense.truth;
    out.pose = dense.odometry;
    writer.write(out);
  }
  writer.finish();
  std::cout << "wrote " << frames << " frames of " << info.name << " (" << o.grid.width << " x "
            << o.grid.height << ") to " << o.folder << "\n";
}

}  // namespace

void add_export_command(CLI::App& app) {
  auto options = std::make_shared<ExportOptions>();
  auto* cmd = app.add_subcommand("export", "render a built-in scene densely as a range sequence");
  cmd->add_option("scene", options->scene, "built-in scene name or number")->required();
  cmd->add_option("folder", options->folder, "output folder")->required();
  cmd->add_option("--width", options->grid.width, "columns")->capture_default_str();
  cmd->add_option("--height", options->grid.height, "rows")->capture_default_str();
  cmd->add_option("--frames", options->frames, "frames to write (0 = all)")->capture_default_str();
  cmd->add_flag("--overwrite", options->overwrite, "replace a sequence already in the folder");
  cmd->callback([options] { run_export(*options); });
}

}  // namespace fovea::app
