#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <thread>

#include "commands.hpp"
#include "fovea/core/units.hpp"
#include "fovea/eval/metrics.hpp"
#include "fovea/loop/foveation_loop.hpp"
#include "fovea/loop/source.hpp"
#include "fovea/viewer/loop_view.hpp"
#include "fovea/viewer/server.hpp"
#include "fovea/runtime/run_control.hpp"
#include "foxglove_output.hpp"
#include "options.hpp"
#include "recording.hpp"
#include "render.hpp"

namespace fovea::app {
namespace {

struct RunOptions {
  std::string source;
  LoopOptions loop;
  std::uint64_t frames = 0;
  std::string png;
  bool quiet = false;
  std::string http;       ///< HOST:PORT of the live viewer; empty: none
  double hold_s = 0.0;    ///< keep the viewer up this long after the last frame
  bool realtime = false;  ///< pace the loop at the sensor's frame rate
  bool paused = false;    ///< with --http: start paused (the page's resume or step runs it)
  RecordOptions record;   ///< --record FILE.mcap
  std::string foxglove;   ///< HOST:PORT of the Foxglove WebSocket server; empty: none
};

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// The live viewer of `fovea run --http`: server, snapshot builder and the pages' controls.
struct LiveView {
  viewer::ViewerServer server;
  viewer::SnapshotBuilder builder;
  viewer::LoopControls controls;
  std::vector<double> publish_ms;  ///< per published frame: fold in + copy + publish
  bool published_paused = false;

  LiveView(const std::string& listen, const loop::SourceSpec& spec, const ScanGeometry& g,
           bool start_paused)
      : server(viewer::parse_listen(listen)),
        builder(spec.name, g, spec.world->info().max_range_m),
        controls(start_paused) {}

  void publish(const loop::FoveationLoop& fl) {
    const viewer::ViewerStats st = server.stats();
    builder.set_extra_counters(
        {{"plan fallbacks (zoomed scanned uniform)", fl.source().fallbacks()},
         {"viewer: snapshots published", st.published},
         {"viewer: dropped before sending", st.dropped_unsent},
         {"viewer: dropped for a slow page", st.dropped_slow_page},
         {"viewer: controls refused", st.refused}});
    builder.set_control(controls.state(fl));
    published_paused = controls.paused();
    server.publish(builder.snapshot());
  }
  /// Applies the pages' requests; republishes when pause state changed (the page shows it).
  void poll(loop::FoveationLoop& fl) {
    controls.poll(server, fl);
    if (controls.paused() != published_paused) publish(fl);
  }
};

void run_loop(const RunOptions& o) {
  const loop::LoopConfig config = loop_config(o.loop);
  const loop::SourceSpec spec = loop::resolve_source(o.source);
  warn_if_motion_unknown(spec, config);
  loop::FoveationLoop fl(loop::make_source(spec), config);
  const ScanGeometry& g = fl.geometry();
  const std::uint64_t frames = o.frames > 0 ? o.frames : spec.world->info().frames;
  if (!o.png.empty()) std::filesystem::create_directories(o.png);
  std::unique_ptr<LiveView> live;
  if (!o.http.empty()) {
    live = std::make_unique<LiveView>(o.http, spec, g, o.paused);
    const viewer::ViewerConfig listen = viewer::parse_listen(o.http);
    const bool v6 = listen.address.find(':') != std::string::npos;
    std::printf("viewer: http://%s%s%s:%d/\n", v6 ? "[" : "", listen.address.c_str(), v6 ? "]" : "",
                live->server.port());
    std::fflush(stdout);
  }
  const std::unique_ptr<Recording> recording = open_recording(o.record);
  if (recording) runtime::install_stop_handlers();  // Ctrl-C ends the loop; the file is closed
  std::unique_ptr<FoxgloveOutput> fox;
  std::unique_ptr<RunSteering> fox_steering;
  if (!o.foxglove.empty()) {
    fox = std::make_unique<FoxgloveOutput>(o.foxglove, true);
    fox_steering = std::make_unique<RunSteering>(fl);
    fox->announce();
  }
  const auto run_start = Clock::now();
  auto frame_time = [&](std::uint64_t f) {  // --realtime: frame f's start after the origin
    return std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(static_cast<double>(f) * g.frame_period_s()));
  };
  auto pace_origin = run_start;

  std::vector<double> receiver_ms, attention_ms, planner_ms, share;
  std::printf(
      "%s: %llu frames, %d lines x %d samples per frame, attention %s%s, planner %s, "
      "pipeline depth %d\n",
      spec.name.c_str(), static_cast<unsigned long long>(frames), g.lines_per_frame(),
      g.active_samples_per_line(), config.attention.algorithm.c_str(),
      config.attention.background.heuristics ? "" : " (no heuristics)",
      config.planner.algorithm.c_str(), config.pipeline_depth);
  for (std::uint64_t f = 0; f < frames; ++f) {
    if (recording && runtime::stop_requested()) break;
    if (live) {
      live->poll(fl);
      if (!live->controls.may_step()) {  // paused: the server keeps serving on its own thread
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        pace_origin = Clock::now() - frame_time(f);  // --realtime resumes at the frame rate
        --f;
        continue;
      }
      live->controls.stepped();
    }
    if (fox) fox_steering->poll(fox->server());
    if (o.realtime) std::this_thread::sleep_until(pace_origin + frame_time(f));
    loop::StepResult step = fl.step();
    std::optional<eval::IncreaseScores> increase;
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
                                                    g.field());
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
                eval::frame_rate_increase(frame.row_elevation_rad, *extent, g.field_band())) {
          char s[160];
          std::snprintf(s, sizeof s, ", increase %.2f of %.2f possible (%.0f%%)", inc->achieved,
                        inc->maximum, 100 * inc->share);
          line += s;
          share.push_back(inc->share);
          increase = inc;
        }
      }
    }
    if (!o.quiet) {
      std::printf("frame %4llu %-7s %s%s\n", static_cast<unsigned long long>(frame.number),
                  to_string(frame.kind), line.c_str(), frame.complete ? "" : " [incomplete]");
    }
    if (!o.png.empty()) write_step_png(o.png, spec, step, g);
    if (recording) {
      recording->observe({&step.frame, &g, step.saliency ? &*step.saliency : nullptr,
                          step.plan ? &*step.plan : nullptr, step.plan_target.value_or(0)});
    }
    if (live) {
      const auto t0 = Clock::now();
      live->builder.add(step, increase);
      live->publish(fl);
      live->publish_ms.push_back(ms_since(t0));
    }
    if (fox) {
      fox->publish({&step.frame, &g, step.saliency ? &*step.saliency : nullptr,
                    step.plan ? &*step.plan : nullptr, step.plan_target.value_or(0)});
      fox->publish_stats(frame.number, {{"frames", static_cast<double>(f + 1)},
                                        {"receiver_ms", step.times.receiver_ms},
                                        {"attention_ms", step.times.attention_ms},
                                        {"planner_ms", step.times.planner_ms},
                                        {"plan_fallbacks",
                                         static_cast<double>(fl.source().fallbacks())}});
    }
    fl.recycle(std::move(step.frame));
  }
  const double loop_s = ms_since(run_start) / 1000.0;
  if (recording) {
    recording->close();
    if (runtime::stop_requested()) {
      std::printf("stopped by a signal after %zu frames\n", receiver_ms.size());
    }
  }
  const auto r = eval::summarize_times(receiver_ms);
  const auto a = eval::summarize_times(attention_ms);
  const auto p = eval::summarize_times(planner_ms);
  const auto s = eval::summarize(share);
  std::printf(
      "median ms: receiver %.3f, attention %.3f, planner %.3f; zoomed frames with the "
      "object: %zu, mean share of potential %s; plan fallbacks %llu\n",
      r.median.value_or(0), a.median.value_or(0), p.median.value_or(0), s.count,
      s.mean ? (std::to_string(static_cast<int>(100 * *s.mean + 0.5)) + "%").c_str() : "-",
      static_cast<unsigned long long>(fl.source().fallbacks()));
  std::printf("loop: %.1f frames/s over %.2f s\n", loop_s > 0 ? receiver_ms.size() / loop_s : 0.0, loop_s);
  if (fox) std::printf("%s\n", fox->summary().c_str());
  if (live) {
    const auto pub = eval::summarize_times(live->publish_ms);
    const viewer::ViewerStats st = live->server.stats();
    std::printf(
        "viewer: publish median %.3f ms, p99 %.3f ms per frame; %llu published, %llu "
        "sent, %llu dropped before sending, %llu for slow pages\n",
        pub.median.value_or(0), pub.p99.value_or(0), static_cast<unsigned long long>(st.published),
        static_cast<unsigned long long>(st.sent),
        static_cast<unsigned long long>(st.dropped_unsent),
        static_cast<unsigned long long>(st.dropped_slow_page));
    // A short recording runs through in well under a second: say how to watch it.
    if (st.sent == 0 && !o.realtime && !o.paused && o.hold_s == 0.0) {
      std::fprintf(stderr,
                   "fovea run: no page was connected while the %llu frames ran (%.2f s); to watch "
                   "them add --paused (the page starts the loop), --realtime (%.3g frames/s) or "
                   "--hold-s S\n",
                   static_cast<unsigned long long>(receiver_ms.size()), loop_s,
                   1.0 / g.frame_period_s());
    }
  }
  std::fflush(stdout);
  // Keep serving (and answering controls and user input) until --hold-s has passed.
  const auto hold_end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(o.hold_s));
  while ((live || fox) && Clock::now() < hold_end) {
    if (live) live->poll(fl);
    if (fox) fox_steering->poll(fox->server());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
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
  cmd->add_option("--http", options->http,
                  "serve the live viewer on HOST:PORT (e.g. 127.0.0.1:8080; port 0: any free "
                  "port, printed on stdout)");
  cmd->add_option("--hold-s", options->hold_s,
                  "with --http or --foxglove: keep serving this many seconds after the last frame")
      ->check(CLI::Range(0.0, 86400.0));
  cmd->add_option("--foxglove", options->foxglove,
                  "serve the Foxglove WebSocket protocol on HOST:PORT (e.g. 127.0.0.1:8765; port "
                  "0: any free port, printed on stdout)");
  cmd->add_flag("--realtime", options->realtime, "pace the loop at the sensor's frame rate");
  cmd->add_flag("--paused", options->paused,
                "with --http: start paused; the page's resume or step runs the loop");
  add_record_options(cmd, options->record);
  cmd->callback([options] { run_loop(*options); });
}

}  // namespace fovea::app
