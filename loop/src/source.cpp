#include "fovea/loop/source.hpp"

#include <algorithm>
#include <filesystem>

#include "fovea/core/errors.hpp"
#include "fovea/replay/replay.hpp"
#include "fovea/sensor/scenes.hpp"

namespace fovea::loop {

SourceSpec resolve_source(const std::string& scene_or_folder) {
  SourceSpec spec;
  if (std::filesystem::is_directory(scene_or_folder)) {
    spec.world = replay::make_replay_world(scene_or_folder);
    spec.scanner = replay::scanner_for_world(spec.world->info());
    spec.name = spec.world->info().name.empty()
                    ? std::filesystem::path(scene_or_folder).filename().string()
                    : spec.world->info().name;
    // A recording is already noisy: replay adds no range noise of its own, and its odometry is
    // what the recording says (poses.txt), reported as is.
    spec.noise.range_sigma_m = 0.0;
    spec.noise.dropout_probability = 0.0;
    spec.noise.mixed_pixels = false;
    // The recording's own range limit, as its field and frame rate: the simulated scanner's
    // 20 m would cut a street at 20 m, and the static structure crossing that limit as the
    // sensor drives on came out salient.
    spec.noise.max_range_m = std::min(spec.world->info().max_range_m, 1000.0);  // its valid range
    spec.odometry.translation_sigma_m = 0.0;
    spec.odometry.rotation_sigma_deg = 0.0;
    return spec;
  }
  if (scene_or_folder.find('/') != std::string::npos || std::filesystem::exists(scene_or_folder)) {
    throw FormatError(scene_or_folder, "is not a range-sequence folder (nor a built-in scene)");
  }
  sensor::SceneSpec scene = sensor::make_builtin_scene(scene_or_folder);
  spec.world = scene.world;
  spec.noise = scene.noise;
  spec.odometry = scene.odometry;
  spec.scanner = scene.scanner;
  spec.name = spec.world->info().name;
  return spec;
}

std::unique_ptr<sensor::SampleSource> make_source(const SourceSpec& spec) {
  return std::make_unique<sensor::SimulatedScanner>(spec.world, spec.scanner, spec.noise,
                                                    spec.odometry);
}

}  // namespace fovea::loop
