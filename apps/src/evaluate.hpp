#pragma once
// Shared by `eval` and `demo`: evaluate sources with and without heuristics, draw their figures.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "fovea/eval/evaluation.hpp"
#include "fovea/loop/evaluation.hpp"

namespace fovea::app {

struct EvaluateOptions {
  loop::LoopConfig config;
  int warmup_frames = 10;
  std::optional<std::uint64_t> frames;           ///< default: each source's length
  std::optional<std::filesystem::path> figures;  ///< folder for Figure 4 and 5 PNGs
  std::optional<std::uint64_t> figure_frame;     ///< uniform frame of Figure 4; default middle
};

struct EvaluatedSource {
  eval::SourceEvaluation evaluation;
  std::vector<std::filesystem::path> figures;  ///< written for this source
};

EvaluatedSource evaluate_one(const std::string& source, const EvaluateOptions& options);

/// The paper's Table 2, for the report and the console.
std::string paper_table2_markdown();

}  // namespace fovea::app
