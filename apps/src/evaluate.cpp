#include "evaluate.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "fovea/eval/report.hpp"
#include "render.hpp"

namespace fovea::app {

EvaluatedSource evaluate_one(const std::string& source, const EvaluateOptions& options) {
  const loop::SourceSpec spec = loop::resolve_source(source);
  EvaluatedSource out;

  loop::EvalOptions eo;
  eo.warmup_frames = options.warmup_frames;
  eo.frames = options.frames;
  const std::uint64_t frames = options.frames.value_or(spec.world->info().frames);
  std::uint64_t figure_uniform = options.figure_frame.value_or(frames / 2);
  figure_uniform -= figure_uniform % 2;
  const std::uint64_t figure_zoomed =
      loop::plan_target_frame(figure_uniform, options.config.pipeline_depth);

  std::optional<eval::Figure4Input> fig4;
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
        fig4->max_range_m = display_range_m(step.frame, spec.world->info().max_range_m);
      }
      if (step.frame.number == figure_zoomed && fig4) {
        fig4->zoomed = deep_copy(step.frame);
        have_zoomed = true;
      }
    };
  }
  spdlog::info("evaluating {} ({} frames, with and without heuristics)", spec.name, frames);
  out.evaluation = loop::evaluate_source(spec, options.config, eo);

  if (options.figures) {
    std::filesystem::create_directories(*options.figures);
    const auto fig5 = *options.figures / ("fig5_" + spec.name + ".png");
    eval::write_figure5(fig5, out.evaluation.with_heuristics,
                        spec.name + ": maximum possible vs achieved frame-rate increase");
    out.figures.push_back(fig5);
    if (fig4 && have_zoomed) {
      const auto path = *options.figures / ("fig4_" + spec.name + ".png");
      const ScanGeometry geometry(spec.scanner);
      eval::write_figure4(path, *fig4, geometry,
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

std::string paper_table2_markdown() {
  return "| Seq. | Obj.sal | Bckgr.sal | Fr.r.incr | Max | %w | %wo |\n"
         "|---|---|---|---|---|---|---|\n"
         "| 0 | .6 (.2) | .03 (.02) | 8.2 (0.5) | 9.2 | 89 | 91 |\n"
         "| 1 | .5 (.2) | .04 (.02) | 6.4 (2.3) | 6.4 | 99 | 98 |\n"
         "| 2 | .3 (.2) | .05 (.02) | 2.7 (1.3) | 5.4 | 50 | 36 |\n"
         "| 3 | .6 (.2) | .04 (.02) | 2.0 (2.2) | 6.7 | 30 | 16 |\n"
         "| 4 | .5 (.3) | .04 (.02) | 5.3 (4.2) | 5.4 | 97 | 17 |\n";
}

}  // namespace fovea::app
