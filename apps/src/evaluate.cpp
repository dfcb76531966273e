#include "evaluate.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <iomanip>
#include <mutex>
#include <sstream>
#include <thread>

#include "fovea/attention/attention.hpp"
#include "fovea/core/errors.hpp"
#include "fovea/eval/runner.hpp"
#include "fovea/sensor/scenes.hpp"

#include "fovea/reports/reports.hpp"
#include "fovea/viz/render.hpp"
#include "options.hpp"
#include "render.hpp"

namespace fovea::app {

EvaluatedSource evaluate_one(const std::string& source, const EvaluateOptions& options) {
  loop::SourceSpec spec = loop::resolve_source(source);
  warn_if_motion_unknown(spec, options.config);
  if (options.flyback_s) {
    spec.scanner.flyback_s = *options.flyback_s;
    spec.scanner.validate();
  }
  EvaluatedSource out;

  eval::EvalOptions eo;
  eo.warmup_frames = options.warmup_frames;
  eo.frames = options.frames;
  const std::uint64_t frames = options.frames.value_or(spec.world->info().frames);
  if (options.figures && options.figure_frame && *options.figure_frame >= frames) {
    throw ConfigError("--figure-frame", std::to_string(*options.figure_frame) + " is beyond " +
                                            spec.name + "'s " + std::to_string(frames) + " frames");
  }
  std::uint64_t figure_uniform = options.figure_frame.value_or(frames / 2);
  figure_uniform -= figure_uniform % 2;
  const std::uint64_t figure_zoomed =
      loop::plan_target_frame(figure_uniform, options.config.pipeline_depth);

  std::optional<reports::Figure4Input> fig4;
  bool have_zoomed = false;
  if (options.figures) {
    eo.observer = [&](const loop::StepResult& step) {
      if (step.frame.number == figure_uniform && step.saliency && step.plan) {
        fig4.emplace();
        fig4->uniform = deep_copy(step.frame);
        fig4->saliency = *step.saliency;
        fig4->saliency.saliency = step.saliency->saliency.clone();
        fig4->density_per_deg = step.plan->density_per_deg;
        fig4->regions = step.plan->regions;
        fig4->max_range_m = viz::display_range_m(step.frame.range_m, step.frame.valid,
                                                 spec.world->info().max_range_m);
      }
      if (step.frame.number == figure_zoomed && fig4) {
        fig4->zoomed = deep_copy(step.frame);
        have_zoomed = true;
      }
    };
  }
  if (options.live) {
    const ScanGeometry live_geometry(spec.scanner);
    const double max_range_m = spec.world->info().max_range_m;
    eo.observer = [&options, &spec, live_geometry, max_range_m,
                   figures = std::move(eo.observer)](const loop::StepResult& step) {
      if (figures) figures(step);
      options.live(spec.name, live_geometry, max_range_m, step);
    };
  }
  spdlog::info("evaluating {} ({} frames, with and without heuristics)", spec.name, frames);
  out.evaluation = eval::evaluate_source(spec, options.config, eo);

  if (options.figures) {
    std::filesystem::create_directories(*options.figures);
    const auto fig5 = *options.figures / ("fig5_" + spec.name + ".png");
    reports::write_figure5(fig5, out.evaluation.with_heuristics,
                           spec.name + ": maximum possible vs achieved frame-rate increase");
    out.figures.push_back(fig5);
    if (fig4 && have_zoomed) {
      const auto path = *options.figures / ("fig4_" + spec.name + ".png");
      const ScanGeometry geometry(spec.scanner);
      reports::write_figure4(path, *fig4, geometry,
                             spec.name + ": uniform frame " + std::to_string(figure_uniform) +
                                 " -> zoomed frame " + std::to_string(figure_zoomed));
      out.figures.push_back(path);
    } else {
      spdlog::warn("{}: frames {} / {} were not reached, no Figure 4", spec.name, figure_uniform,
                   figure_zoomed);
    }
  }
  return out;
}

std::vector<eval::SourceEvaluation> with_truth(const std::vector<eval::SourceEvaluation>& all) {
  std::vector<eval::SourceEvaluation> out;
  for (const auto& e : all) {
    if (e.has_truth) out.push_back(e);
  }
  return out;
}

std::string paper_table2_markdown() {
  return "| Seq. | Obj.sal | Bckgr.sal | Fr.r.incr | Max | %w | %wo |\n"
         "|---|---|---|---|---|---|---|\n"
         "| 0 | .6 (.2) | .03 (.02) | 8.2 (0.5) | 9.2 | 89 | 91 |\n"
         "| 1 | .5 (.2) | .04 (.02) | 6.4 (2.3) | 6.4 | 99 | 98 |\n"
         "| 2 | .3 (.2) | .05 (.02) | 2.7 (1.3) | 5.4 | 50 | 36 |\n"
         "| 3 | .6 (.2) | .04 (.02) | 2.0 (2.2) | 6.7 | 30 | 16 |\n"
         "| 4 | .5 (.3) | .04 (.02) | 5.3 (4.2) | 5.4 | 97 | 17 |\n";
}

namespace {

bool attention_registered(const std::string& name) {
  for (const auto& info : attention::attention_algorithms()) {
    if (info.name == name) return true;
  }
  return false;
}

std::string fmt(std::optional<double> v, int digits) {
  if (!v) return "-";
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << *v;
  return out.str();
}

std::string pct(const eval::Summary& s) {
  return s.mean ? fmt(100.0 * *s.mean, 0) : std::string("-");
}

nlohmann::json opt_json(std::optional<double> v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

// Attention + planner median per uniform frame, ms: the loop's compute time.
std::optional<double> compute_median_ms(const eval::RunScores& run) {
  std::vector<double> total;
  const auto& a = run.times.attention_ms;
  const auto& p = run.times.planner_ms;
  for (std::size_t i = 0; i < a.size() && i < p.size(); ++i) total.push_back(a[i] + p[i]);
  return eval::summarize_times(total).median;
}

}  // namespace

void add_improvement_options(CLI::App* command, loop::LoopConfig& config,
                             ImprovementOptions& options) {
  command->add_flag("--predict", options.predict,
                    "track the regions and plan for where they will be (fovea)");
  command
      ->add_option("--transport-latency-ms", config.transport_latency_ms,
                   "immediate steering: plan transport time added to the compute time")
      ->capture_default_str();
  command
      ->add_option("--flyback-ms", options.flyback_ms,
                   "vertical mirror flyback of the scanner, ms: the window immediate steering "
                   "needs (0: the source's own, none for the built-in scenes, so every plan "
                   "falls back to pipelined)")
      ->capture_default_str();
  command
      ->add_option("--min-outside-share", config.planner.multi.min_outside_share,
                   "multi planner: share of lines kept outside the regions")
      ->capture_default_str();
  command
      ->add_option("--max-regions", config.planner.multi.max_regions,
                   "multi planner: regions served at most")
      ->capture_default_str();
  command
      ->add_option("--widen-sigmas", config.planner.predict.widen_sigmas,
                   "prediction: band widened by this many sigmas of its growth")
      ->capture_default_str();
  command
      ->add_option("--accel-sigma-deg-s2", config.planner.predict.accel_sigma_deg_s2,
                   "prediction: process noise (deg/s^2)")
      ->capture_default_str();
}

void apply_improvement_options(const ImprovementOptions& options, loop::LoopConfig& config) {
  config.planner.predict.enabled = options.predict;
  config.validate();
}

std::vector<AblationVariant> ablation_variants(const loop::LoopConfig& base) {
  loop::LoopConfig paper = base;
  paper.attention.algorithm = "background";
  paper.attention.background.heuristics = true;
  paper.attention.completion.enabled = false;
  paper.planner.algorithm = "wta";
  paper.planner.wta.merge_runs = false;
  paper.planner.predict.enabled = false;
  paper.pipeline_depth = 1;
  paper.steering = loop::Steering::pipelined;
  paper.refine.enabled = false;

  std::vector<AblationVariant> v;
  v.push_back({"paper", "background model + winner-takes-all, pipelined (depth 1)", paper});
  const bool mc = attention_registered("background-mc");
  if (mc) {
    AblationVariant a{"+background-mc", "motion-compensated background model", paper};
    a.config.attention.algorithm = "background-mc";
    v.push_back(a);
  }
  {
    AblationVariant a{"+prediction", "regions tracked and predicted to the zoomed frame", paper};
    a.config.planner.predict.enabled = true;
    v.push_back(a);
  }
  {
    AblationVariant a{"+immediate", "immediate steering when the plan fits the flyback window",
                      paper};
    a.config.steering = loop::Steering::immediate;
    v.push_back(a);
  }
  {
    AblationVariant a{"+refine",
                      "band ends where the last zoomed frame saw the edges; a short band widened "
                      "along the object",
                      paper};
    a.config.refine.enabled = true;
    v.push_back(a);
  }
  {
    AblationVariant a{"+multi", "multi-region planner", paper};
    a.config.planner.algorithm = "multi";
    v.push_back(a);
  }
  {
    AblationVariant a{"+completion",
                      "salient regions grown over the smooth surface they are on (the parts of "
                      "a moving object whose range did not change)",
                      paper};
    a.config.attention.completion.enabled = true;
    v.push_back(a);
  }
  {
    AblationVariant a{"all", "", paper};
    a.description = std::string(mc ? "background-mc, " : "") +
                    "completion, prediction, immediate steering, zoom refinement, multi-region";
    if (mc) a.config.attention.algorithm = "background-mc";
    a.config.attention.completion.enabled = true;
    a.config.planner.predict.enabled = true;
    a.config.steering = loop::Steering::immediate;
    a.config.refine.enabled = true;
    a.config.planner.algorithm = "multi";
    v.push_back(a);
  }
  {
    // The improvements that each raise the share of potential for the motion task, together:
    // prediction trades share for guaranteed increase (it widens the band), multi keeps lines
    // outside the region.
    AblationVariant a{"motion", "", paper};
    a.description = std::string(mc ? "background-mc, " : "") +
                    "immediate steering, zoom refinement, nearby runs in one band: all but "
                    "prediction and multi-region (for avoiding moving obstacles)";
    if (mc) a.config.attention.algorithm = "background-mc";
    a.config.steering = loop::Steering::immediate;
    a.config.refine.enabled = true;
    a.config.planner.wta.merge_runs = true;
    v.push_back(a);
    // The same with completion: the whole object in the band, not only its moving part
    // (guaranteed increase and object saliency up, share of potential down: the band now
    // reaches the object's ends, and its margins lie outside it).
    AblationVariant c{"motion+completion", a.description + ", with completion", a.config};
    c.config.attention.completion.enabled = true;
    v.push_back(c);
  }
  for (auto& variant : v) variant.config.validate();
  return v;
}

std::vector<AblationCell> run_ablation(const std::vector<std::string>& sources,
                                       const std::vector<AblationVariant>& variants,
                                       int warmup_frames, std::optional<std::uint64_t> frames,
                                       double flyback_s, unsigned threads) {
  std::vector<loop::SourceSpec> specs;
  for (const auto& source : sources) {
    specs.push_back(loop::resolve_source(source));
    specs.back().scanner.flyback_s = flyback_s;
    specs.back().scanner.validate();
  }
  std::vector<AblationCell> cells(specs.size() * variants.size());
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  const auto worker = [&] {
    for (std::size_t i = next++; i < cells.size(); i = next++) {
      const loop::SourceSpec& spec = specs[i / variants.size()];
      const AblationVariant& variant = variants[i % variants.size()];
      try {
        eval::EvalOptions eo;
        eo.warmup_frames = warmup_frames;
        eo.frames = frames;
        cells[i].source = spec.name;
        cells[i].variant = variant.name;
        cells[i].has_truth = spec.world->info().has_truth;
        cells[i].camera_moving = spec.world->info().camera_moving;
        cells[i].run = eval::run_and_score(spec, variant.config, eo);
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  const unsigned n = std::max(1u, std::min<unsigned>(threads, static_cast<unsigned>(cells.size())));
  for (unsigned t = 0; t < n; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  return cells;
}

std::string ablation_markdown(const std::vector<AblationCell>& cells,
                              const std::vector<AblationVariant>& variants) {
  std::ostringstream out;
  out << "| Scene | Method | Obj.sal | Bckgr.sal | IoU | Fr.r.incr | Guar.incr | % of potential "
         "| Min obj. incr / guar. | Immediate on time | Compute ms (med) |\n"
      << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const AblationCell& c : cells) {
    const eval::RunSummary s = eval::summarize_run(c.run);
    std::string min_obj = "-";
    if (s.objects.size() > 1) {
      min_obj = fmt(s.min_object_increase.mean, 1) + " / " + fmt(s.min_object_guaranteed.mean, 1);
    }
    const std::uint64_t judged = c.run.immediate_plans + c.run.late_plans;
    const std::string immediate =
        judged > 0 ? fmt(100.0 * static_cast<double>(c.run.immediate_plans) / judged, 0) + "%"
                   : std::string("-");
    out << "| " << c.source << " | " << c.variant << " | " << fmt(s.object_saliency.mean, 2)
        << " | " << fmt(s.background_saliency.mean, 3) << " | " << fmt(s.iou.mean, 2) << " | "
        << fmt(s.increase.mean, 1) << " | " << fmt(s.guaranteed_increase.mean, 1) << " | "
        << pct(s.share_of_potential) << " | " << min_obj << " | " << immediate << " | "
        << fmt(compute_median_ms(c.run), 3) << " |\n";
  }
  // Means over the static-sensor and moving-sensor scenes of the per-scene mean share.
  out << "\nMean share of potential over scenes (targets: static sensor >= 97%, moving sensor "
         ">= 80%), and mean object / background saliency (targets >= 0.8, <= 0.02):\n\n"
      << "| Method | static sensor | moving sensor | Obj.sal | Bckgr.sal "
         "|\n|---|---|---|---|---|\n";
  for (const AblationVariant& v : variants) {
    double st = 0, mv = 0, os = 0, bs = 0;
    int nst = 0, nmv = 0, nos = 0, nbs = 0;
    for (const AblationCell& c : cells) {
      if (c.variant != v.name) continue;
      const eval::RunSummary s = eval::summarize_run(c.run);
      const bool moving = c.camera_moving;
      if (s.share_of_potential.mean) {
        (moving ? mv : st) += *s.share_of_potential.mean;
        ++(moving ? nmv : nst);
      }
      if (s.object_saliency.mean) {
        os += *s.object_saliency.mean;
        ++nos;
      }
      if (s.background_saliency.mean) {
        bs += *s.background_saliency.mean;
        ++nbs;
      }
    }
    const auto mean = [](double sum, int n) {
      return n > 0 ? std::optional<double>(sum / n) : std::nullopt;
    };
    const auto as_pct = [](std::optional<double> x) {
      return x ? fmt(100.0 * *x, 1) + "%" : std::string("-");
    };
    out << "| " << v.name << " | " << as_pct(mean(st, nst)) << " | " << as_pct(mean(mv, nmv))
        << " | " << fmt(mean(os, nos), 2) << " | " << fmt(mean(bs, nbs), 3) << " |\n";
  }
  return out.str();
}

nlohmann::json ablation_json(const std::vector<AblationCell>& cells,
                             const std::vector<AblationVariant>& variants, double flyback_s) {
  nlohmann::json j;
  j["flyback_s"] = flyback_s;
  nlohmann::json vs = nlohmann::json::array();
  for (const auto& v : variants) {
    vs.push_back({{"name", v.name},
                  {"description", v.description},
                  {"attention", v.config.attention.algorithm},
                  {"planner", v.config.planner.algorithm},
                  {"prediction", v.config.planner.predict.enabled},
                  {"refine", v.config.refine.enabled},
                  {"steering", loop::to_string(v.config.steering)},
                  {"pipeline_depth", v.config.pipeline_depth},
                  {"transport_latency_ms", v.config.transport_latency_ms}});
  }
  j["variants"] = vs;
  nlohmann::json rows = nlohmann::json::array();
  for (const AblationCell& c : cells) {
    const eval::RunSummary s = eval::summarize_run(c.run);
    nlohmann::json objects = nlohmann::json::array();
    for (const auto& o : s.objects) {
      objects.push_back({{"name", o.name},
                         {"increase", opt_json(o.increase.mean)},
                         {"share_of_potential", opt_json(o.share_of_potential.mean)},
                         {"guaranteed_increase", opt_json(o.guaranteed_increase.mean)}});
    }
    rows.push_back({{"source", c.source},
                    {"variant", c.variant},
                    {"object_saliency", opt_json(s.object_saliency.mean)},
                    {"background_saliency", opt_json(s.background_saliency.mean)},
                    {"iou", opt_json(s.iou.mean)},
                    {"increase", opt_json(s.increase.mean)},
                    {"guaranteed_increase", opt_json(s.guaranteed_increase.mean)},
                    {"share_of_potential", opt_json(s.share_of_potential.mean)},
                    {"min_object_increase", opt_json(s.min_object_increase.mean)},
                    {"min_object_share", opt_json(s.min_object_share.mean)},
                    {"min_object_guaranteed", opt_json(s.min_object_guaranteed.mean)},
                    {"objects", objects},
                    {"immediate_plans", c.run.immediate_plans},
                    {"late_plans", c.run.late_plans},
                    {"plan_fallbacks", c.run.fallbacks},
                    {"compute_ms_median", opt_json(compute_median_ms(c.run))}});
  }
  j["rows"] = rows;
  return j;
}

}  // namespace fovea::app
