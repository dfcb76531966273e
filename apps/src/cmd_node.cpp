// `fovea node`: the foveation system between a sensor and robot clients (docs/protocol.md).

#include <cstdio>
#include <fstream>
#include <memory>

#include <mutex>
#include <optional>

#include "commands.hpp"
#include "fovea/runtime/node.hpp"
#include "fovea/runtime/scheduling.hpp"
#include "fovea/viewer/loop_view.hpp"
#include "fovea/viewer/server.hpp"
#include "fovea/runtime/run_control.hpp"
#include "foxglove_output.hpp"
#include "options.hpp"
#include "recording.hpp"
#include "stats_output.hpp"

namespace fovea::app {
namespace {

struct NodeOptions {
  std::string sensor;
  std::string listen = "127.0.0.1:0";
  LoopOptions loop;
  double plan_margin_ms = 1.0;
  std::size_t client_queue = 4;
  bool no_reconnect = false;
  double connect_timeout_s = 5.0;
  StopOptions stop;
  int rt_priority = 0;
  std::string http;
  RecordOptions record;
  std::string foxglove;  ///< HOST:PORT of the Foxglove WebSocket server; empty: none
};

/// The live viewer of `fovea node --http`: what the node's threads observe, folded into
/// snapshots (one mutex: the attention and receiver threads both call it) and published
/// latest-wins. The page's controls are refused: a node is steered by its clients' user input
/// (`fovea client --attention/--param/--heuristics/--roi`), which it validates and reports.
class NodeViewer {
 public:
  explicit NodeViewer(const std::string& listen) : server_(viewer::parse_listen(listen)) {}
  std::uint16_t port() const { return server_.port(); }
  void observe(const runtime::NodeObservation& seen) {
    std::lock_guard lock(mutex_);
    if (!builder_) builder_.emplace("fovea node", *seen.geometry);
    if (seen.saliency != nullptr && seen.plan != nullptr) {
      builder_->add_uniform(*seen.frame, *seen.saliency, *seen.plan, seen.plan_target);
      loop::StageTimes times;
      times.attention_ms = seen.attention_ms;
      times.planner_ms = seen.planner_ms;
      builder_->add_times(seen.frame->number, times);
    } else {
      builder_->add_zoomed(*seen.frame, std::nullopt);
    }
    server_.publish(builder_->snapshot());
    while (auto control = server_.poll_control()) {
      server_.acknowledge(control->id, false, seen.frame->number,
                          "a node is steered by its clients' user input (fovea client "
                          "--attention, --param, --heuristics, --roi)");
    }
  }

 private:
  viewer::ViewerServer server_;
  std::mutex mutex_;
  std::optional<viewer::SnapshotBuilder> builder_;
};

void run_node(const NodeOptions& o) {
  runtime::NodeConfig config;
  config.sensor = runtime::parse_endpoint(o.sensor, "--sensor", false);
  config.listen = runtime::parse_endpoint(o.listen, "--listen");
  config.loop = loop_config(o.loop);
  config.plan_margin_ms = o.plan_margin_ms;
  config.client_queue_frames = o.client_queue;
  config.reconnect = !o.no_reconnect;
  config.realtime_priority = o.rt_priority;
  std::unique_ptr<NodeViewer> live;
  if (!o.http.empty()) {
    live = std::make_unique<NodeViewer>(o.http);
    config.observer = [v = live.get()](const runtime::NodeObservation& seen) { v->observe(seen); };
    std::printf("fovea node: viewer on http://%s:%u/\n",
                viewer::parse_listen(o.http).address.c_str(), static_cast<unsigned>(live->port()));
  }
  const std::unique_ptr<Recording> recording = open_recording(o.record);
  if (recording) {
    config.observer = [viewer = std::move(config.observer),
                       r = recording.get()](const runtime::NodeObservation& seen) {
      if (viewer) viewer(seen);
      r->observe({seen.frame, seen.geometry, seen.saliency, seen.plan, seen.plan_target});
    };
  }
  std::unique_ptr<FoxgloveOutput> fox;
  if (!o.foxglove.empty()) {
    fox = std::make_unique<FoxgloveOutput>(o.foxglove, true);
    auto viewer_observer = std::move(config.observer);
    config.observer = [fox = fox.get(), viewer_observer](const runtime::NodeObservation& seen) {
      if (viewer_observer) viewer_observer(seen);
      fox->publish_later({seen.frame, seen.geometry, seen.saliency, seen.plan, seen.plan_target});
    };
    fox->announce();
  }
  runtime::FoveationNode node(config);
  node.start();
  std::unique_ptr<NodeSteering> fox_steering;
  if (fox) {
    fox_steering = std::make_unique<NodeSteering>(
        runtime::Endpoint{config.listen.host, static_cast<std::uint16_t>(node.port())},
        config.loop.attention.algorithm);
  }
  auto last_stats = std::chrono::steady_clock::now();
  std::printf("fovea node: listening for clients on %s:%u, sensor %s\n", config.listen.host.c_str(),
              static_cast<unsigned>(node.port()), runtime::to_string(config.sensor).c_str());
  std::fflush(stdout);
  if (!node.wait_connected(
          std::chrono::milliseconds(static_cast<int>(o.connect_timeout_s * 1000)))) {
    const auto status = node.sensor_status();
    node.stop();
    throw std::runtime_error(status.last_error.empty()
                                 ? "no sensor at " + runtime::to_string(config.sensor)
                                 : status.last_error);
  }
  if (const auto s = node.stats(); !s.realtime_error.empty()) {
    std::fprintf(stderr, "fovea node: warning: runs with ordinary scheduling: %s\n",
                 s.realtime_error.c_str());
  }
  const auto reason = runtime::run_until(
      run_limits(o.stop, recording != nullptr),
      [&] {
        if (fox) {
          fox_steering->poll(fox->server());
          if (std::chrono::steady_clock::now() - last_stats > std::chrono::seconds(1)) {
            last_stats = std::chrono::steady_clock::now();
            const runtime::NodeStats s = node.stats();
            fox->publish_stats(s.frames, {{"frames", static_cast<double>(s.frames)},
                                          {"plans_sent", static_cast<double>(s.plans_sent)},
                                          {"deadline_misses", static_cast<double>(s.deadline_misses)},
                                          {"clients", static_cast<double>(s.clients_connected)}});
          }
        }
        if (o.stop.frames > 0 && node.stats().frames >= o.stop.frames) return true;
        // Without reconnection, the run ends with the sensor link.
        return !config.reconnect && !node.sensor_status().connected;
      },
      [&] {
        if (o.stop.stats) print_stats(node.stats());
        if (recording) recording->record_stats("node", to_json(node.stats()));
      });
  fox_steering.reset();
  node.stop();
  if (fox) std::printf("%s\n", fox->summary().c_str());
  if (recording) {
    recording->record_stats("node", to_json(node.stats()));
    recording->close();
  }
  report_stopped("node", runtime::to_string(reason), node.stats(), o.stop.stats_json);
}

}  // namespace

void add_node_command(CLI::App& app) {
  auto o = std::make_shared<NodeOptions>();
  auto* cmd = app.add_subcommand("node", "the foveation system: sensor link, attention, clients");
  cmd->add_option("--sensor", o->sensor, "HOST:PORT of the sensor")->required();
  cmd->add_option("--listen", o->listen, "HOST:PORT for robot clients (port 0: any free port)")
      ->capture_default_str();
  add_loop_options(cmd, o->loop);
  cmd->add_option("--plan-margin-ms", o->plan_margin_ms,
                  "a plan with less wall time left before its slot is not sent")
      ->capture_default_str();
  cmd->add_option("--client-queue", o->client_queue, "frames queued per client (latest wins)")
      ->capture_default_str();
  cmd->add_flag("--no-reconnect", o->no_reconnect, "stop when the sensor goes away");
  cmd->add_option("--connect-timeout", o->connect_timeout_s, "seconds to reach the sensor at start")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 600.0));
  add_stop_options(cmd, o->stop, "stop after this many frames (0: no limit)");
  cmd->add_option("--rt-priority", o->rt_priority,
                  "SCHED_FIFO priority of the receiver and attention threads (client thread one "
                  "below; 0: ordinary scheduling; needs root or CAP_SYS_NICE)")
      ->check(CLI::Range(0, runtime::kMaxRealtimePriority));
  cmd->add_option("--http", o->http, "serve the live viewer on HOST:PORT (port 0: any free port)");
  add_record_options(cmd, o->record);
  cmd->add_option("--foxglove", o->foxglove,
                  "serve the Foxglove WebSocket protocol on HOST:PORT (port 0: any free port); "
                  "user input published on /fovea/user_input goes to the node as a client's");
  cmd->callback([o] { run_node(*o); });
}

}  // namespace fovea::app
