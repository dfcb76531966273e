#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <thread>

#include "commands.hpp"
#include "evaluate.hpp"
#include "fovea/eval/report.hpp"
#include "fovea/sensor/scenes.hpp"
#include "options.hpp"

namespace fovea::app {
namespace {

struct DemoOptions {
  LoopOptions loop;
  std::string out = "report";
  int warmup = 10;
  std::uint64_t frames = 0;
  bool all_scenes = false;
};

std::string machine_description() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line, model = "unknown CPU";
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  }
  return model + ", " + std::to_string(std::thread::hardware_concurrency()) + " cores";
}

void run_demo(const DemoOptions& o) {
  const auto started = std::chrono::steady_clock::now();
  const std::filesystem::path out = o.out;
  const std::filesystem::path figures = out / "figures";
  std::filesystem::create_directories(figures);

  EvaluateOptions options;
  options.config = loop_config(o.loop);
  options.warmup_frames = o.warmup;
  if (o.frames > 0) options.frames = o.frames;
  options.figures = figures;

  std::vector<eval::SourceEvaluation> results;
  std::vector<EvaluatedSource> evaluated;
  nlohmann::json json = nlohmann::json::array();
  for (const auto& scene : sensor::builtin_scenes()) {
    if (scene.paper_sequence < 0 && !o.all_scenes) continue;
    evaluated.push_back(evaluate_one(scene.name, options));
    json.push_back(eval::to_json(evaluated.back().evaluation));
    results.push_back(evaluated.back().evaluation);
  }
  const std::string table = eval::table2_markdown(results);
  const std::string timing = eval::timing_markdown(results);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  {
    std::ofstream json_out(out / "results.json");
    json_out << json.dump(2) << "\n";
  }
  std::ofstream md(out / "README.md");
  md << "# fovea demo report\n\n"
     << "The built-in scenes (after the paper's Table 1), each run through the closed loop "
        "(simulated scanner -> receiver -> attention on uniform frames -> winner-takes-all plan "
        "-> zoomed frame), with and without the camera-motion heuristics. Definitions: "
        "docs/evaluation.md in the fovea repository. Warm-up: "
     << o.warmup << " sensor frames. Attention `" << options.config.attention.algorithm
     << "`, planner `" << options.config.planner.algorithm << "`, pipeline depth "
     << options.config.pipeline_depth << ".\n\n"
     << "Measured on " << machine_description() << ", in " << seconds << " s.\n\n"
     << "## Table 2, fovea\n\n" << table << "\n## Table 2, the paper (Breivik et al.)\n\n"
     << paper_table2_markdown() << "\n## Stage times per frame (ms)\n\n" << timing
     << "\n## Figures\n\n";
  for (const auto& e : evaluated) {
    md << "### " << e.evaluation.name << "\n\n";
    for (const auto& f : e.figures) {
      md << "![" << f.filename().string() << "](figures/" << f.filename().string() << ")\n\n";
    }
  }
  md << "Raw numbers: [results.json](results.json).\n";

  std::cout << "\nTable 2, fovea (mean (sd) over each sequence)\n\n" << table
            << "\nTable 2, the paper\n\n" << paper_table2_markdown()
            << "\nStage times per frame (ms)\n\n" << timing << "\nreport: " << (out / "README.md").string()
            << " (" << seconds << " s on " << machine_description() << ")\n";
}

}  // namespace

void add_demo_command(CLI::App& app) {
  auto options = std::make_shared<DemoOptions>();
  auto* cmd = app.add_subcommand(
      "demo", "the main job: the five built-in scenes through the loop, Table 2 and a report");
  add_loop_options(cmd, options->loop);
  cmd->add_option("--out", options->out, "report folder")->capture_default_str();
  cmd->add_option("--warmup", options->warmup, "sensor frames left out at the start")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000));
  cmd->add_option("--frames", options->frames, "sensor frames per scene (0 = each scene's length)");
  cmd->add_flag("--all-scenes", options->all_scenes, "also the scenes beyond the paper's five");
  cmd->callback([options] { run_demo(*options); });
}

}  // namespace fovea::app
