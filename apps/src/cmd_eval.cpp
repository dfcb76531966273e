#include <cstdint>
#include <fstream>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "evaluate.hpp"
#include "fovea/core/units.hpp"
#include "fovea/reports/reports.hpp"
#include "options.hpp"

namespace fovea::app {
namespace {

struct EvalCommandOptions {
  std::vector<std::string> sources;
  LoopOptions loop;
  ImprovementOptions improvements;
  int warmup = 10;
  std::uint64_t frames = 0;
  std::string json;
  std::string figures;
  std::int64_t figure_frame = -1;
};

// The label-free scores of every uniform frame after the warm-up (the JSON's means are over
// these): what a recording without labels shows frame by frame.
nlohmann::json unlabelled_frames_json(const eval::RunScores& run) {
  nlohmann::json frames = nlohmann::json::array();
  for (const eval::UnlabelledFrameScore& u : run.unlabelled) {
    nlohmann::json f = {{"frame", u.frame},
                        {"salient_share", u.salient_share ? nlohmann::json(*u.salient_share)
                                                          : nlohmann::json(nullptr)},
                        {"plan_salient", u.plan_salient}};
    if (u.band) {
      f["band_extent_deg"] = rad_to_deg(u.band->extent_rad);
      f["band_lines_per_deg"] = deg_to_rad(u.band->lines_per_rad);
      f["band_density_gain"] = u.band->density_gain;
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

void run_eval(const EvalCommandOptions& o) {
  EvaluateOptions options;
  options.config = loop_config(o.loop);
  apply_improvement_options(o.improvements, options.config);
  if (o.improvements.flyback_ms > 0.0) options.flyback_s = 1e-3 * o.improvements.flyback_ms;
  options.warmup_frames = o.warmup;
  if (o.frames > 0) options.frames = o.frames;
  if (!o.figures.empty()) options.figures = o.figures;
  if (o.figure_frame >= 0) options.figure_frame = static_cast<std::uint64_t>(o.figure_frame);

  std::vector<eval::SourceEvaluation> results;
  nlohmann::json json = nlohmann::json::array();
  for (const auto& source : o.sources) {
    EvaluatedSource evaluated = evaluate_one(source, options);
    json.push_back(reports::to_json(evaluated.evaluation));
    json.back()["with_heuristics"]["unlabelled_frames"] =
        unlabelled_frames_json(evaluated.evaluation.with_heuristics);
    json.back()["without_heuristics"]["unlabelled_frames"] =
        unlabelled_frames_json(evaluated.evaluation.without_heuristics);
    results.push_back(std::move(evaluated.evaluation));
  }
  // Table 2 and the recall by direction need labels: they list the sources with ground truth;
  // the others are named once and scored by the label-free table, which lists every source.
  const std::vector<eval::SourceEvaluation> labelled = with_truth(results);
  std::string unlabelled_names;
  for (const auto& e : results) {
    if (!e.has_truth) unlabelled_names += (unlabelled_names.empty() ? "" : ", ") + e.name;
  }
  if (!labelled.empty()) {
    std::cout << "\nTable 2 (attention " << options.config.attention.algorithm << ", planner "
              << options.config.planner.algorithm << ", warm-up " << o.warmup
              << " frames; mean (sd) over the sequence)\n\n"
              << reports::table2_markdown(labelled);
  }
  if (!unlabelled_names.empty()) {
    std::cout << "\nNo labels: " << unlabelled_names
              << " (scored only by the label-free table below; attention "
              << options.config.attention.algorithm << ", planner "
              << options.config.planner.algorithm << ", warm-up " << o.warmup << " frames)\n";
  }
  std::cout << "\nWithout labels\n\n" << reports::unlabelled_markdown(results);
  if (!labelled.empty()) {
    std::cout << "\nObject recall by direction along the line of sight (with heuristics)\n\n"
              << reports::direction_markdown(labelled);
  }
  std::cout << "\nStage times per frame\n\n" << reports::timing_markdown(results);
  if (!o.json.empty()) {
    write_text_file(o.json, json.dump(2));
    std::cout << "\nwrote " << o.json << "\n";
  }
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto options = std::make_shared<EvalCommandOptions>();
  auto* cmd = app.add_subcommand(
      "eval", "run sources with and without heuristics and score them (paper Section 5.2)");
  cmd->add_option("sources", options->sources, "built-in scenes (name or number) or folders")
      ->required();
  add_loop_options(cmd, options->loop);
  add_improvement_options(cmd, options->loop.config, options->improvements);
  cmd->add_option("--warmup", options->warmup, "sensor frames left out at the start")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000));
  cmd->add_option("--frames", options->frames, "sensor frames to run (0 = each source's length)");
  cmd->add_option("--json", options->json, "write the results as JSON");
  auto* figures =
      cmd->add_option("--figures", options->figures, "folder for Figure 4 and Figure 5 PNGs");
  cmd->add_option("--figure-frame", options->figure_frame,
                  "uniform frame Figure 4 shows (an odd number: the uniform frame before it; "
                  "default the middle of the sequence)")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{10000000}))
      ->needs(figures);  // without a folder there is no figure to choose a frame for
  cmd->callback([options] { run_eval(*options); });
}

}  // namespace fovea::app
