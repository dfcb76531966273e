#pragma once
// Shared by `eval` and `demo`: evaluate sources with and without heuristics, draw their figures.

#include <functional>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "fovea/eval/evaluation.hpp"
#include "fovea/loop/foveation_loop.hpp"
#include "fovea/loop/source.hpp"

namespace fovea::app {

struct EvaluateOptions {
  loop::LoopConfig config;
  int warmup_frames = 10;
  std::optional<std::uint64_t> frames;           ///< default: each source's length
  std::optional<std::filesystem::path> figures;  ///< folder for Figure 4 and 5 PNGs
  std::optional<std::uint64_t> figure_frame;     ///< uniform frame of Figure 4; default middle
  std::optional<double> flyback_s;               ///< overrides the scanner's flyback_s
  /// Called after every step of the with-heuristics run (fovea demo --http's live viewer),
  /// with the source's name, scan geometry and maximum range; may be empty.
  std::function<void(const std::string&, const ScanGeometry&, double, const loop::StepResult&)>
      live;
};

struct EvaluatedSource {
  eval::SourceEvaluation evaluation;
  std::vector<std::filesystem::path> figures;  ///< written for this source
};

EvaluatedSource evaluate_one(const std::string& source, const EvaluateOptions& options);

/// The sources that have ground truth, in order: Table 2 and the recall by direction need it.
std::vector<eval::SourceEvaluation> with_truth(const std::vector<eval::SourceEvaluation>& all);

/// The paper's Table 2, for the report and the console.
std::string paper_table2_markdown();

/// Registers the options of fovea's improvements on `command` (eval and demo): --predict,
/// --transport-latency-ms, --flyback-ms, --min-outside-share, --max-regions,
/// --widen-sigmas, --accel-sigma-deg-s2. Values are validated by LoopConfig::validate().
struct ImprovementOptions {
  bool predict = false;
  double flyback_ms = 0.0;
};
void add_improvement_options(CLI::App* command, loop::LoopConfig& config,
                             ImprovementOptions& options);
/// Applies the options to `config` and validates it (ConfigError).
void apply_improvement_options(const ImprovementOptions& options, loop::LoopConfig& config);

/// One row of the ablation: a named loop configuration.
struct AblationVariant {
  std::string name;         ///< e.g. "paper", "+prediction", "all"
  std::string description;  ///< what differs from the paper's method
  loop::LoopConfig config;
};

/// The ablation's rows for the attention algorithms registered now (attention_algorithms()):
/// the paper's method (base's attention "background" with heuristics, "wta", pipelined depth
/// 1), each improvement alone ("background-mc" if registered, prediction, immediate steering,
/// zoom refinement, multi-region, completion), all of them together, then "motion" (the
/// default method) and "motion+completion". Other settings are base's.
std::vector<AblationVariant> ablation_variants(const loop::LoopConfig& base);

struct AblationCell {
  std::string source;
  std::string variant;
  bool has_truth = false;
  bool camera_moving = false;
  eval::RunScores run;
};

/// Runs every variant on every source (once each, with the config's heuristics), on up to
/// `threads` threads (each run is independent). flyback_s is set on every source's scanner.
/// Cells in the order source-major, variant-minor.
std::vector<AblationCell> run_ablation(const std::vector<std::string>& sources,
                                       const std::vector<AblationVariant>& variants,
                                       int warmup_frames, std::optional<std::uint64_t> frames,
                                       double flyback_s, unsigned threads);

/// The ablation as Markdown: one row per source and variant, then the mean share of potential
/// over static-sensor and moving-sensor sources against the targets.
std::string ablation_markdown(const std::vector<AblationCell>& cells,
                              const std::vector<AblationVariant>& variants);
nlohmann::json ablation_json(const std::vector<AblationCell>& cells,
                             const std::vector<AblationVariant>& variants, double flyback_s);

}  // namespace fovea::app
