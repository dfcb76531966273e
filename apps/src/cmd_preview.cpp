#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "fovea/loop/source.hpp"
#include "fovea/receiver/receiver.hpp"
#include "fovea/sensor/dense_render.hpp"
#include "fovea/viz/render.hpp"
#include "options.hpp"
#include "render.hpp"

namespace fovea::app {
namespace {

struct PreviewOptions {
  std::string source;
  std::string frames = "0";
  std::string out = "preview";
  int dense_width = 366;
  int dense_height = 254;
};

void run_preview(const PreviewOptions& o) {
  const std::vector<std::uint64_t> frames = parse_frame_list(o.frames);
  const loop::SourceSpec spec = loop::resolve_source(o.source);
  const auto& info = spec.world->info();
  std::filesystem::create_directories(o.out);
  auto source = loop::make_source(spec);
  const ScanGeometry& g = source->geometry();
  sensor::DenseGrid grid;
  grid.width = o.dense_width;
  grid.height = o.dense_height;
  grid.fov_h_deg = g.config().fov_h_deg;
  grid.fov_v_deg = g.config().fov_v_deg;
  grid.az_center_deg = g.config().az_center_deg;
  grid.el_center_deg = g.config().el_center_deg;
  grid.validate();

  for (std::uint64_t f : frames) {
    if (f >= info.frames) {
      throw CLI::ValidationError("--frames", "frame " + std::to_string(f) + " is beyond the " +
                                                 std::to_string(info.frames) + " frames of " +
                                                 spec.name);
    }
    // What the world is (dense, noise-free, one instant) and what the scanner sees of it (a
    // uniform frame, with noise, mirror timing and rolling shutter).
    const Frame dense = sensor::render_dense(*spec.world, static_cast<std::uint32_t>(f), grid);
    const std::uint64_t uniform = f - f % 2;
    const Frame scanned = receiver::assemble(g, source->scan(uniform, nullptr));
    const cv::Mat3b panel = viz::vconcat_padded(
        {frame_panel(dense, g.fov_h_rad(), g.fov_v_rad(),
                     viz::display_range_m(dense.range_m, dense.valid, info.max_range_m),
                     "dense " + std::to_string(grid.width) + "x" + std::to_string(grid.height) +
                         " frame " + std::to_string(f)),
         frame_panel(scanned, g.fov_h_rad(), g.fov_v_rad(),
                     viz::display_range_m(dense.range_m, dense.valid, info.max_range_m),
                     "scanned uniform frame " + std::to_string(uniform) + " (" +
                         std::to_string(g.lines_per_frame()) + " lines)")},
        8);
    char name[64];
    std::snprintf(name, sizeof name, "_%06llu.png", static_cast<unsigned long long>(f));
    const auto path = std::filesystem::path(o.out) / (spec.name + name);
    write_png(path, viz::label(panel, spec.name + ": " + info.description));
    std::cout << "wrote " << path.string() << "\n";
  }
}

}  // namespace

void add_preview_command(CLI::App& app) {
  auto options = std::make_shared<PreviewOptions>();
  auto* cmd = app.add_subcommand("preview", "write PNGs of a scene's or a sequence's frames");
  cmd->add_option("source", options->source, "built-in scene (name or number) or folder")
      ->required();
  cmd->add_option("--frames", options->frames, "comma-separated frame numbers")
      ->capture_default_str();
  cmd->add_option("--out", options->out, "output folder")->capture_default_str();
  cmd->add_option("--dense-width", options->dense_width, "columns of the dense view")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--dense-height", options->dense_height, "rows of the dense view")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->callback([options] { run_preview(*options); });
}

}  // namespace fovea::app
