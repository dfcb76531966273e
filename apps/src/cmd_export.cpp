#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>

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
  // Unset: the scene's scanner's field, at the default grid's spacing (degrees per pixel).
  std::optional<int> width, height;
  std::optional<double> fov_h_deg, fov_v_deg, az_center_deg, el_center_deg;
  std::uint32_t frames = 0;  // 0 = all
  bool overwrite = false;
};

// The grid: the field of the scene's own scanner (an off-centre mount stays off-centre) unless
// told otherwise, with as many pixels as keep the default grid's angular spacing.
sensor::DenseGrid export_grid(const ExportOptions& o, const ScannerConfig& scanner) {
  const sensor::DenseGrid defaults;
  sensor::DenseGrid g;
  g.fov_h_deg = o.fov_h_deg.value_or(scanner.fov_h_deg);
  g.fov_v_deg = o.fov_v_deg.value_or(scanner.fov_v_deg);
  g.az_center_deg = o.az_center_deg.value_or(scanner.az_center_deg);
  g.el_center_deg = o.el_center_deg.value_or(scanner.el_center_deg);
  const auto pixels = [](double fov, double default_fov, int default_pixels) {
    return std::max(1, static_cast<int>(std::lround(default_pixels * fov / default_fov)));
  };
  g.width = o.width.value_or(pixels(g.fov_h_deg, defaults.fov_h_deg, defaults.width));
  g.height = o.height.value_or(pixels(g.fov_v_deg, defaults.fov_v_deg, defaults.height));
  g.validate();
  return g;
}

void run_export(const ExportOptions& o) {
  const sensor::SceneSpec spec = sensor::make_builtin_scene(o.scene);
  const sensor::DenseGrid grid = export_grid(o, spec.scanner);
  const sensor::WorldInfo& info = spec.world->info();
  const std::uint32_t frames = o.frames == 0 ? info.frames : std::min(o.frames, info.frames);

  io::SequenceMeta meta;
  meta.name = info.name;
  meta.frames = frames;
  meta.width = grid.width;
  meta.height = grid.height;
  meta.frame_rate_hz = info.frame_rate_hz;
  meta.range_unit_m = 0.001;
  meta.max_range_m = info.max_range_m;
  meta.projection = io::Projection::spherical;
  meta.fov_h_deg = grid.fov_h_deg;
  meta.fov_v_deg = grid.fov_v_deg;
  meta.az_center_deg = grid.az_center_deg;
  meta.el_center_deg = grid.el_center_deg;
  meta.camera_motion = info.camera_moving ? "moving" : "static";
  meta.description = info.description + " (exported by fovea from its built-in scene, noise-free)";

  io::RangeSequenceWriter writer(o.folder, meta, o.overwrite);
  for (std::uint32_t f = 0; f < frames; ++f) {
    const Frame dense = sensor::render_dense(*spec.world, f, grid);
    io::SequenceFrame out;
    out.range_m = dense.range_m;
    out.intensity = dense.intensity;
    out.truth = dense.truth;
    out.pose = dense.odometry;
    writer.write(out);
  }
  writer.finish();
  std::cout << "wrote " << frames << " frames of " << info.name << " (" << grid.width << " x "
            << grid.height << ", " << grid.fov_h_deg << " x " << grid.fov_v_deg
            << " deg centred at az " << grid.az_center_deg << " el " << grid.el_center_deg
            << " deg) to " << o.folder << "\n";
}

}  // namespace

void add_export_command(CLI::App& app) {
  auto options = std::make_shared<ExportOptions>();
  auto* cmd = app.add_subcommand("export", "render a built-in scene densely as a range sequence");
  cmd->add_option("scene", options->scene, "built-in scene name or number")->required();
  cmd->add_option("folder", options->folder, "output folder")->required();
  cmd->add_option("--fov-h", options->fov_h_deg, "horizontal field, deg (default: the scene's scanner's)");
  cmd->add_option("--fov-v", options->fov_v_deg, "vertical field, deg (default: the scene's scanner's)");
  cmd->add_option("--az-center", options->az_center_deg,
                  "azimuth of the field's centre, deg (0 = forward, + = left; default: the scene's scanner's)");
  cmd->add_option("--el-center", options->el_center_deg,
                  "elevation of the field's centre, deg (default: the scene's scanner's)");
  cmd->add_option("--width", options->width,
                  "columns (default: the field at 366 columns per 90 deg)");
  cmd->add_option("--height", options->height, "rows (default: the field at 254 rows per 62.5 deg)");
  cmd->add_option("--frames", options->frames, "frames to write (0 = all)")->capture_default_str();
  cmd->add_flag("--overwrite", options->overwrite, "replace a sequence already in the folder");
  cmd->callback([options] { run_export(*options); });
}

}  // namespace fovea::app
