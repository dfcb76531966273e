#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <thread>

#include "commands.hpp"
#include "evaluate.hpp"
#include "fovea/core/machine.hpp"
#include "fovea/reports/reports.hpp"
#include "fovea/sensor/scenes.hpp"
#include "fovea/viewer/loop_view.hpp"
#include "fovea/viewer/server.hpp"
#include "foxglove_output.hpp"
#include "options.hpp"

namespace fovea::app {
namespace {

struct DemoOptions {
  std::vector<std::string> sources;  ///< empty: the built-in scenes
  LoopOptions loop;
  ImprovementOptions improvements;
  std::string out = "report";
  int warmup = 10;
  std::uint64_t frames = 0;
  bool all_scenes = false;
  bool ablation = true;
  double ablation_flyback_ms = 2.0;
  unsigned threads = 0;  ///< 0: hardware_concurrency
  std::string http;      ///< live viewer address, empty: none
  std::string foxglove;  ///< Foxglove WebSocket server address, empty: none
};

std::string machine_description() {
  return cpu_model() + ", " + std::to_string(std::thread::hardware_concurrency()) + " cores";
}

void run_demo(const DemoOptions& o) {
  const auto started = std::chrono::steady_clock::now();
  const std::filesystem::path out = o.out;
  const std::filesystem::path figures = out / "figures";
  std::filesystem::create_directories(figures);

  EvaluateOptions options;
  options.config = loop_config(o.loop);
  apply_improvement_options(o.improvements, options.config);
  if (o.improvements.flyback_ms > 0.0) options.flyback_s = 1e-3 * o.improvements.flyback_ms;
  options.warmup_frames = o.warmup;
  if (o.frames > 0) options.frames = o.frames;
  options.figures = figures;
  // --http: the live viewer shows Table 2's runs as they go (with heuristics; read-only: the
  // runs are fixed by the demo; `fovea run --http` has the controls).
  std::unique_ptr<viewer::ViewerServer> live;
  std::optional<viewer::SnapshotBuilder> builder;
  std::string builder_source;
  if (!o.http.empty()) {
    live = std::make_unique<viewer::ViewerServer>(viewer::parse_listen(o.http));
    std::printf("viewer: http://%s:%u/\n", viewer::parse_listen(o.http).address.c_str(),
                static_cast<unsigned>(live->port()));
    std::fflush(stdout);
    options.live = [&](const std::string& source, const ScanGeometry& geometry, double max_range_m,
                       const loop::StepResult& step) {
      if (!builder || builder_source != source) {
        builder.emplace(source, geometry, max_range_m);
        builder_source = source;
      }
      builder->add(step);
      live->publish(builder->snapshot());
      while (auto control = live->poll_control()) {
        live->acknowledge(control->id, false, step.frame.number,
                          "the demo's runs are fixed: use fovea run --http for the controls");
      }
    };
  }

  // --foxglove: the same runs in Foxglove (read-only, as the viewer: no clientPublish).
  std::unique_ptr<FoxgloveOutput> fox;
  if (!o.foxglove.empty()) {
    fox = std::make_unique<FoxgloveOutput>(o.foxglove, false);
    fox->announce();
    options.live = [&fox, viewer_live = std::move(options.live)](
                       const std::string& source, const ScanGeometry& geometry,
                       double max_range_m, const loop::StepResult& step) {
      if (viewer_live) viewer_live(source, geometry, max_range_m, step);
      fox->publish({&step.frame, &geometry, step.saliency ? &*step.saliency : nullptr,
                    step.plan ? &*step.plan : nullptr, step.plan_target.value_or(0)});
    };
  }

  // The sources: the ones given, else the built-in scenes (the paper's five, or all).
  const bool builtin = o.sources.empty();
  std::vector<std::string> sources = o.sources;
  if (builtin) {
    for (const auto& scene : sensor::builtin_scenes()) {
      if (scene.paper_sequence >= 0 || o.all_scenes) sources.push_back(scene.name);
    }
  }
  std::vector<eval::SourceEvaluation> results;
  std::vector<EvaluatedSource> evaluated;
  nlohmann::json json = nlohmann::json::array();
  for (const auto& source : sources) {
    evaluated.push_back(evaluate_one(source, options));
    json.push_back(reports::to_json(evaluated.back().evaluation));
    results.push_back(evaluated.back().evaluation);
  }
  // Table 2 needs labels: the sources with ground truth are in it; when any source has none,
  // the label-free table (salient share, band, line density) shows every source.
  const bool any_unlabelled =
      std::any_of(results.begin(), results.end(), [](const auto& e) { return !e.has_truth; });
  const std::vector<eval::SourceEvaluation> labelled = with_truth(results);
  const std::string table = labelled.empty() ? "" : reports::table2_markdown(labelled);
  const std::string label_free = any_unlabelled ? reports::unlabelled_markdown(results) : "";
  const std::string timing = reports::timing_markdown(results);
  // The paper's method beside the chosen one (unless that is the paper's), no figures.
  std::string paper_table, paper_label_free;
  if (o.loop.method != "paper") {
    EvaluateOptions paper = options;
    paper.config = apply_method("paper", options.config);
    paper.figures.reset();
    paper.live = nullptr;
    std::vector<eval::SourceEvaluation> paper_results;
    for (const auto& source : sources) paper_results.push_back(evaluate_one(source, paper).evaluation);
    const std::vector<eval::SourceEvaluation> paper_with_truth = with_truth(paper_results);
    if (!paper_with_truth.empty()) paper_table = reports::table2_markdown(paper_with_truth);
    if (any_unlabelled) paper_label_free = reports::unlabelled_markdown(paper_results);
  }
  const std::string method_title = "## Table 2, fovea, method `" + o.loop.method + "`";

  // The ablation: the paper's method, each improvement alone, all together, on the
  // five paper scenes and two-robots (or the given sources with ground truth: its scores need
  // labels), with a flyback on every row's scanner (the window that immediate steering needs;
  // the same scanner for every row).
  std::vector<std::string> ablation_sources;
  if (builtin) {
    for (const auto& scene : sensor::builtin_scenes()) {
      if (scene.paper_sequence >= 0 || scene.name == "two-robots") {
        ablation_sources.push_back(scene.name);
      }
    }
  } else {
    for (std::size_t i = 0; i < sources.size(); ++i) {
      if (results[i].has_truth) ablation_sources.push_back(sources[i]);
    }
  }
  const bool run_ablation_table = o.ablation && !ablation_sources.empty();
  const std::string no_ablation =
      "No ablation: its scores need ground truth and none of the sources has it.\n";
  std::string ablation;
  nlohmann::json ablation_json_value;
  double ablation_seconds = 0.0;
  if (run_ablation_table) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto variants = ablation_variants(options.config);
    const unsigned threads =
        o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
    const auto cells = run_ablation(ablation_sources, variants, o.warmup, options.frames,
                                    1e-3 * o.ablation_flyback_ms, threads);
    ablation = ablation_markdown(cells, variants);
    ablation_json_value = ablation_json(cells, variants, 1e-3 * o.ablation_flyback_ms);
    ablation_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::string legend;
    for (const auto& v : variants) legend += "- `" + v.name + "`: " + v.description + "\n";
    ablation = legend + "\n" + ablation;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  {
    std::ofstream json_out(out / "results.json");
    const nlohmann::json all = {{"sources", json},
                                {"ablation", run_ablation_table ? ablation_json_value : nullptr}};
    json_out << all.dump(2) << "\n";
  }
  std::ofstream md(out / "README.md");
  std::string what = "The built-in scenes (after the paper's Table 1)";
  if (!builtin) {
    what = sources.size() == 1 ? "The source" : "The sources";
    for (std::size_t i = 0; i < sources.size(); ++i) {
      what += (i == 0 ? " " : ", ") + ("`" + results[i].name + "`");
    }
  }
  md << "# fovea demo report\n\n"
     << what
     << ", each run through the closed loop "
        "(simulated scanner -> receiver -> attention on uniform frames -> winner-takes-all plan "
        "-> zoomed frame), with and without the camera-motion heuristics. Definitions: "
        "docs/evaluation.md in the fovea repository.";
  if (any_unlabelled) {
    md << " Sources without ground truth are scored without labels: the salient share of the "
          "valid pixels, the plans that found a region, the band and its line density.";
  }
  md << " Warm-up: "
     << o.warmup << " sensor frames. Method `" << o.loop.method << "`: attention `"
     << options.config.attention.algorithm
     << "`, planner `" << options.config.planner.algorithm << "`, pipeline depth "
     << options.config.pipeline_depth << ", steering " << loop::to_string(options.config.steering)
     << (options.config.refine.enabled ? ", zoom refinement" : "") << ".\n\n"
     << "Measured on " << machine_description() << ", in " << seconds << " s.\n\n";
  if (!table.empty()) md << method_title << "\n\n" << table;
  if (!paper_table.empty()) md << "\n## Table 2, fovea, method `paper`\n\n" << paper_table;
  if (!table.empty()) md << "\n## Table 2, the paper (Breivik et al.)\n\n" << paper_table2_markdown();
  if (any_unlabelled) {
    md << (table.empty() ? "" : "\n") << "## Without labels, method `" << o.loop.method << "`\n\n"
       << label_free;
    if (!paper_label_free.empty()) {
      md << "\n## Without labels, method `paper`\n\n" << paper_label_free;
    }
  }
  md << "\n## Stage times per frame (ms)\n\n" << timing;
  if (o.ablation && !run_ablation_table) md << "\n## Ablation\n\n" << no_ablation;
  if (run_ablation_table) {
    md << "\n## Ablation: the paper's method and fovea's improvements\n\n"
       << "Each row one run with heuristics, warm-up " << o.warmup << " frames; every row's "
       << "scanner has a vertical flyback of " << o.ablation_flyback_ms
       << " ms (hence fewer lines per frame than Table 2's), the window immediate steering must "
          "fit in. Compute = attention + planner per uniform frame. Min obj.: the smallest over "
          "the objects in view of each object's achieved / guaranteed increase (scenes with "
          "several moving objects). Ran in "
       << ablation_seconds << " s.\n\n" << ablation;
  }
  md << "\n## Figures\n\n";
  for (const auto& e : evaluated) {
    md << "### " << e.evaluation.name << "\n\n";
    for (const auto& f : e.figures) {
      md << "![" << f.filename().string() << "](figures/" << f.filename().string() << ")\n\n";
    }
  }
  md << "Raw numbers: [results.json](results.json).\n";

  if (!table.empty()) {
    std::cout << "\nTable 2, fovea, method " << o.loop.method
              << " (mean (sd) over each sequence)\n\n" << table;
  }
  if (!paper_table.empty()) std::cout << "\nTable 2, fovea, method paper\n\n" << paper_table;
  if (!table.empty()) std::cout << "\nTable 2, the paper\n\n" << paper_table2_markdown();
  if (any_unlabelled) {
    std::cout << "\nWithout labels, method " << o.loop.method << " (mean (sd) over each sequence)\n\n"
              << label_free;
    if (!paper_label_free.empty()) {
      std::cout << "\nWithout labels, method paper\n\n" << paper_label_free;
    }
  }
  std::cout << "\nStage times per frame (ms)\n\n" << timing;
  if (o.ablation && !run_ablation_table) std::cout << "\n" << no_ablation;
  if (run_ablation_table) std::cout << "\nAblation (" << ablation_seconds << " s)\n\n" << ablation;
  if (fox) std::cout << "\n" << fox->summary() << "\n";
  std::cout << "\nreport: " << (out / "README.md").string()
            << " (" << seconds << " s on " << machine_description() << ")\n";
}

}  // namespace

void add_demo_command(CLI::App& app) {
  auto options = std::make_shared<DemoOptions>();
  auto* cmd = app.add_subcommand(
      "demo",
      "the main job: the paper's five built-in scenes (or the sources given) through the loop, "
      "Table 2 (label-free scores for sources without ground truth), the ablation and a report");
  auto* sources = cmd->add_option(
      "sources", options->sources,
      "built-in scenes (name or number) or range-sequence folders (default: the paper's five "
      "scenes)");
  add_loop_options(cmd, options->loop);
  add_improvement_options(cmd, options->loop.config, options->improvements);
  cmd->add_option("--out", options->out, "report folder")->capture_default_str();
  cmd->add_option("--http", options->http,
                  "serve the live viewer of Table 2's runs on HOST:PORT (port 0: any free port)");
  cmd->add_option("--foxglove", options->foxglove,
                  "serve Table 2's runs to Foxglove on HOST:PORT (port 0: any free port)");
  cmd->add_option("--warmup", options->warmup, "sensor frames left out at the start")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000));
  cmd->add_option("--frames", options->frames, "sensor frames per scene (0 = each scene's length)");
  cmd->add_flag("--all-scenes", options->all_scenes, "also the scenes beyond the paper's five")
      ->excludes(sources);
  cmd->add_flag("--ablation,!--no-ablation", options->ablation,
                "the ablation table (paper's method, each improvement, all together; on unless "
                "--no-ablation): on the paper's five scenes and two-robots, or on the sources "
                "given that have ground truth")
      ->capture_default_str();
  cmd->add_option("--ablation-flyback-ms", options->ablation_flyback_ms,
                  "vertical flyback of the ablation's scanner, ms (the window its immediate "
                  "steering needs)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 39.0));
  cmd->add_option("--threads", options->threads, "ablation threads (0 = all cores)")
      ->capture_default_str();
  cmd->callback([options] { run_demo(*options); });
}

}  // namespace fovea::app
