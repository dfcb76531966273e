// `fovea sensor`: the simulated scanner as a network device (docs/protocol.md).

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "options.hpp"
#include "stats_output.hpp"
#include "fovea/loop/source.hpp"
#include "fovea/runtime/run_control.hpp"
#include "fovea/runtime/sensor_server.hpp"

namespace fovea::app {
namespace {

struct SensorOptions {
  std::string listen = "127.0.0.1:0";
  std::string scene;
  std::string replay;
  double speed = 1.0;
  StopOptions stop;
  int rt_priority = 0;
  int scanner_nice = runtime::SensorServerConfig{}.scanner_nice;
  double flyback_ms = -1.0;  ///< < 0: the source's own
};

void run_sensor(const SensorOptions& o) {
  if (o.scene.empty() == o.replay.empty()) {
    throw CLI::ValidationError("--scene/--replay",
                               "give exactly one of --scene SCENE or --replay DIR");
  }
  runtime::SensorServerConfig config;
  config.listen = runtime::parse_endpoint(o.listen, "--listen");
  config.speed = o.speed;
  config.realtime_priority = o.rt_priority;
  config.scanner_nice = o.scanner_nice;
  if (o.stop.frames > 0) config.frames = o.stop.frames;
  loop::SourceSpec spec = loop::resolve_source(o.scene.empty() ? o.replay : o.scene);
  if (o.flyback_ms >= 0.0) {
    if (!o.replay.empty()) {
      throw CLI::ValidationError("--flyback-ms", "a replay keeps the scanner it was recorded with");
    }
    spec.scanner.flyback_s = 1e-3 * o.flyback_ms;
    spec.scanner.validate();
  }
  runtime::SensorServer server(loop::make_source(spec), config);
  server.start();
  std::printf(
      "fovea sensor: %s listening on %s:%u (%d lines x %d samples per frame, %.0f Hz, "
      "speed %.3g)\n",
      spec.name.c_str(), config.listen.host.c_str(), static_cast<unsigned>(server.port()),
      server.geometry().lines_per_frame(), server.geometry().active_samples_per_line(),
      server.geometry().config().frame_rate_hz, config.speed);
  std::fflush(stdout);
  const auto reason = runtime::run_until(
      run_limits(o.stop, false), [&] { return server.wait_finished(std::chrono::milliseconds(0)); },
      [&] { print_stats(server.stats()); });
  server.stop();
  report_stopped("sensor", runtime::to_string(reason), server.stats(), o.stop.stats_json);
}

}  // namespace

void add_sensor_command(CLI::App& app) {
  auto o = std::make_shared<SensorOptions>();
  auto* cmd = app.add_subcommand("sensor", "the simulated scanner as a network device (TCP)");
  cmd->add_option("--listen", o->listen, "HOST:PORT to listen on (port 0: any free port)")
      ->capture_default_str();
  cmd->add_option("--scene", o->scene,
                  "built-in scene (name or paper sequence number); give --scene or --replay");
  cmd->add_option("--flyback-ms", o->flyback_ms,
                  "vertical mirror flyback at each frame's start, ms: the window of the node's "
                  "immediate steering (default: the scene's, 0 for every built-in scene; not "
                  "with --replay)");
  cmd->add_option("--replay", o->replay, "range-sequence folder to replay, instead of --scene");
  cmd->add_option("--speed", o->speed, "sensor seconds per wall-clock second (pacing factor)")
      ->capture_default_str();
  add_stop_options(cmd, o->stop, "stop after this many frame slots (0: the source's length)");
  cmd->add_option("--rt-priority", o->rt_priority,
                  "SCHED_FIFO priority of the I/O thread (plans in, samples out; 0: ordinary "
                  "scheduling; needs root or CAP_SYS_NICE)")
      ->check(CLI::Range(0, runtime::kMaxRealtimePriority));
  cmd->add_option("--scanner-nice", o->scanner_nice,
                  "niceness added to the simulator's scanner thread, so that its ray casting "
                  "yields to the I/O threads (0: same priority as the rest)")
      ->check(CLI::Range(0, 19))
      ->capture_default_str();
  cmd->callback([o] { run_sensor(*o); });
}

}  // namespace fovea::app
