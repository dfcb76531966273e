#pragma once
// The sources the loop runs on: a built-in scene or a range-sequence folder, and the simulated
// scanner that looks at it.

#include <memory>
#include <string>

#include "fovea/sensor/scanner.hpp"
#include "fovea/sensor/world.hpp"

namespace fovea::loop {

/// A world and the sensor that looks at it.
struct SourceSpec {
  std::string name;
  std::shared_ptr<const sensor::World> world;
  ScannerConfig scanner;
  sensor::NoiseConfig noise;
  sensor::OdometryConfig odometry;
};

/// A built-in scene (name or paper sequence number) or a range-sequence folder (replayed with
/// the recording's field of view and frame rate). Throws ConfigError for an unknown scene and
/// FormatError for a bad folder.
SourceSpec resolve_source(const std::string& scene_or_folder);

/// A new simulated scanner over the source.
std::unique_ptr<sensor::SampleSource> make_source(const SourceSpec& spec);

}  // namespace fovea::loop
