#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "fovea/core/units.hpp"
#include "fovea/eval/metrics.hpp"
#include "fovea/loop/evaluation.hpp"
#include "options.hpp"
#include "render.hpp"

namespace fovea::app {
namespace {

struct RunOptions {
  std::string source;
  LoopOptions loop;
  std::uint64_t frames = 0;
  std::string png;
  bool quiet = false;
};

void run_loop(const RunOptions& o) {
  const loop::LoopConfig config = loop_config(o.loop);
  const loop::SourceSpec spec = loop::resolve_source(o.source);
  loop::FoveationLoop fl(loop::make_source(spec), config);
  const ScanGeometry& g = fl.geometry();
  const std::uint64_t frames = o.frames > 0 ? o.frames : spec.world->info().frames;
  if (!o.png.empty()) std::filesystem::create_directories(o.png);

  std::vector<double> receiver_ms, attention_ms, planner_ms, share;
  std::printf("%s: %llu frames, %d lines x %d samples per frame, attention %s%s, planner %s, "
              "pipeline depth %d\n",
              spec.name.c_str(), static_cast<unsigned long long>(frames), g.lines_per_frame(),
              g.active_samples_per_line(), config.attention.algorithm.c_str(),
              config.attention.background.heuristics ? "" : " (no heuristics)",
              config.planner.algorithm.c_str(), config.pipeline_depth);
  for (std::uint64_t f = 0; f < frames; ++f) {
    loop::StepResult step = fl.step();
    const Frame& frame = step.frame;
    receiver_ms.push_back(step.times.receiver_ms);
    std::string line;
    if (frame.kind == FrameKind::uniform) {
      attention_ms.push_back(step.times.attention_ms);
      planner_ms.push_back(step.times.planner_ms);
      double max_s = 0;
      cv::minMaxLoc(step.saliency->saliency, nullptr, &max_s);
      char buf[256];
      if (step.plan->salient && !step.plan->regions.empty()) {
        std::snprintf(buf, sizeof buf, "region %+.1f..%+.1f deg -> frame %llu",
                      rad_to_deg(step.plan->regions.front().top_rad),
                      rad_to_deg(step.plan->regions.front().bottom_rad),
                      static_cast<unsigned long long>(*step.plan_target));
      } else {
        std::snprintf(buf, sizeof buf, "nothing salient -> uniform plan for frame %llu",
                      static_cast<unsigned long long>(*step.plan_target));
      }
      char head[160];
      std::snprintf(head, sizeof head, "max saliency %.2f, attention %.3f ms, ", max_s,
                    step.times.attention_ms);
      line = std::string(head) + buf;
    } else {
      const double mid = 0.5 * (frame.start_time_s + frame.end_time_s);
      const auto extent = spec.world->moving_extent(mid, static_cast<std::uint32_t>(f),
                                                    g.fov_h_rad(), g.fov_v_rad());
      char buf[200];
      if (frame.plan_fallback) {
        std::snprintf(buf, sizeof buf, "no plan in time: scanned uniform");
      } else {
        std::snprintf(buf, sizeof buf, "plan %llu from frame %lld",
                      static_cast<unsigned long long>(frame.plan.sequence),
                      static_cast<long long>(frame.plan.source_uniform_frame));
      }
      line = buf;
      if (extent && !extent->empty()) {
        if (const auto inc =
                eval::frame_rate_increase(frame.row_elevation_rad, *extent, g.fov_v_rad())) {
          char s[160];
          std::snprintf(s, sizeof s, ", increase %.2f of %.2f possible (%.0f%%)", inc->achieved,
                        inc->maximum, 100 * inc->share);
          line += s;
          share.push_back(inc->share);
        }
      }
    }
    if (!o.quiet) {
      std::printf("frame %4llu %-7s %s%s\n", static_cast<unsigned long long>(frame.number),
                  to_string(frame.kind), line.c_str(), frame.complete ? "" : " [incomplete]");
    }
    if (!o.png.empty()) write_step_png(o.png, spec, step, g);
    fl.recycle(std::move(step.frame));
  }
  const auto r = eval::summarize_times(receiver_ms);
  const auto a = eval::summarize_times(attention_ms);
  const auto p = eval::summarize_times(planner_ms);
  const auto s = eval::summarize(share);
  std::printf("median ms: receiver %.3f, attention %.3f, planner %.3f; zoomed frames with the "
              "object: %zu, mean share of potential %s; plan fallbacks %llu\n",
              r.median.value_or(0), a.median.value_or(0), p.median.value_or(0), s.count,
              s.mean ? (std::to_string(static_cast<int>(100 * *s.mean + 0.5)) + "%").c_str() : "-",
              static_cast<unsigned long long>(fl.source().fallbacks()));
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto options = std::make_shared<RunOptions>();
  auto* cmd = app.add_subcommand("run", "run the closed loop on a built-in scene or a folder");
  cmd->add_option("source", options->source, "built-in scene (name or number) or folder")
      ->required();
  add_loop_options(cmd, options->loop);
  cmd->add_option("--frames", options->frames, "sensor frames (0 = the source's length)");
  cmd->add_option("--png", options->png, "write a PNG panel per frame into this folder");
  cmd->add_flag("--quiet", options->quiet, "only the summary");
  cmd->callback([options] { run_loop(*options); });
}

}  // namespace fovea::app
