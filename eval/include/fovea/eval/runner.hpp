#pragma once
// Running the loop over a source and scoring it (paper Section 5.2; docs/evaluation.md).

#include <functional>
#include <optional>

#include "fovea/eval/evaluation.hpp"
#include "fovea/loop/foveation_loop.hpp"
#include "fovea/loop/source.hpp"

namespace fovea::eval {

struct EvalOptions {
  int warmup_frames = 10;               ///< sensor frames left out of the scores at the start
  std::optional<std::uint64_t> frames;  ///< default: the world's frame count
  /// Called after every step (figures, live views); may be empty.
  std::function<void(const loop::StepResult&)> observer;
};

/// Runs the loop once over the source and scores every frame after the warm-up.
RunScores run_and_score(const loop::SourceSpec& spec, const loop::LoopConfig& config,
                        const EvalOptions& options);

/// Runs with the config's heuristics on and off (the paper's Table 2 columns). The observer,
/// if any, sees the with-heuristics run only.
SourceEvaluation evaluate_source(const loop::SourceSpec& spec, const loop::LoopConfig& config,
                                 const EvalOptions& options);

}  // namespace fovea::eval
