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
#include "options.hpp"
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
  std::uint64_t frames = 0;
  double duration_s = 0.0;
  double connect_timeout_s = 5.0;
  bool stats = false;
  double stats_every_s = 5.0;
  std::string stats_json;
  int rt_priority = 0;
  std::string http;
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
  // The node's attention worker has no ego-motion hook yet: refuse rather than ignore it.
  if (config.loop.ego_motion.mode != odometry::EgoMotionMode::off) {
    throw CLI::ValidationError("--ego-motion",
                               "node supports only 'off' for now (use run or eval)");
  }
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
  runtime::FoveationNode node(config);
  node.start();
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
  runtime::RunLimits limits;
  if (o.duration_s > 0) limits.duration = std::chrono::duration<double>(o.duration_s);
  if (o.stats) limits.report_every = std::chrono::duration<double>(o.stats_every_s);
  const auto reason = runtime::run_until(
      limits,
      [&] {
        if (o.frames > 0 && node.stats().frames >= o.frames) return true;
        // Without reconnection, the run ends with the sensor link.
        return !config.reconnect && !node.sensor_status().connected;
      },
      [&] { print_stats(node.stats()); });
  node.stop();
  report_stopped("node", runtime::to_string(reason), node.stats(), o.stats_json);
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
  cmd->add_option("--frames", o->frames, "stop after this many frames (0: no limit)");
  cmd->add_option("--duration", o->duration_s, "stop after this many seconds (0: no limit)");
  cmd->add_flag("--stats", o->stats, "print statistics every few seconds");
  cmd->add_option("--stats-every", o->stats_every_s, "seconds between statistics")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 3600.0));
  cmd->add_option("--stats-json", o->stats_json, "write the statistics as JSON at exit");
  cmd->add_option("--rt-priority", o->rt_priority,
                  "SCHED_FIFO priority of the receiver and attention threads (client thread one "
                  "below; 0: ordinary scheduling; needs root or CAP_SYS_NICE)")
      ->check(CLI::Range(0, runtime::kMaxRealtimePriority));
  cmd->add_option("--http", o->http, "serve the live viewer on HOST:PORT (port 0: any free port)");
  cmd->callback([o] { run_node(*o); });
}

}  // namespace fovea::app
