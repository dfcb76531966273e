#pragma once
// Running the loop over a source and scoring it (paper Section 5.2; docs/evaluation.md).

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "fovea/eval/evaluation.hpp"
#include "fovea/loop/foveation_loop.hpp"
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

struct EvalOptions {
  int warmup_frames = 10;               ///< sensor frames left out of the scores at the start
  std::optional<std::uint64_t> frames;  ///< default: the world's frame count
  /// Called after every step (figures, live views); may be empty.
  std::function<void(const StepResult&)> observer;
};

/// Runs the loop once over the source and scores every frame after the warm-up.
eval::RunScores run_and_score(const SourceSpec& spec, const LoopConfig& config,
                              const EvalOptions& options);

/// Runs with the config's heuristics on and off (the paper's Table 2 columns). The observer,
/// if any, sees the with-heuristics run only.
eval::SourceEvaluation evaluate_source(const SourceSpec& spec, const LoopConfig& config,
                                       const EvalOptions& options);

}  // namespace fovea::loop
