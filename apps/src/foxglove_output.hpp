#pragma once
// `--foxglove HOST:PORT` of fovea run, node and demo: a Foxglove WebSocket server with the
// fovea topics (fovea/foxglove/publisher.hpp), and for `fovea run` the user input clients
// publish on /fovea/user_input, validated by runtime::decide_steering and applied to the loop.

#include <cstdint>
#include <map>
#include <memory>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "fovea/foxglove/publisher.hpp"
#include "fovea/foxglove/server.hpp"
#include "fovea/loop/foveation_loop.hpp"
#include "fovea/runtime/client.hpp"
#include "fovea/runtime/user_input.hpp"

namespace fovea::app {

class FoxgloveOutput {
 public:
  /// client_publish: accept user input on /fovea/user_input (the host polls and applies it).
  FoxgloveOutput(const std::string& listen, bool client_publish);
  ~FoxgloveOutput();
  int port() const { return server_.port(); }
  /// Prints "foxglove: ws://HOST:PORT" on stdout.
  void announce() const;
  /// Publishes one step; thread-safe. Records the time it took (publish_ms()).
  void publish(const ros::FrameEvent& event);
  /// For hosts on a real-time path (the node's observer): copies the event and returns; a
  /// worker thread encodes and publishes it. At most 4 wait; beyond, the oldest is dropped
  /// (counted in summary()).
  void publish_later(const ros::FrameEvent& event);
  void publish_stats(std::uint64_t frame, const std::map<std::string, double>& counters);
  foxglove::Server& server() { return server_; }
  std::vector<double> publish_ms() const;
  /// One summary line of the server's counters and the publish times.
  std::string summary() const;

 private:
  foxglove::ServerConfig config_;
  foxglove::Server server_;
  foxglove::Publisher publisher_;
  mutable std::mutex mutex_;
  std::vector<double> publish_ms_;

  struct Owned {  // a FrameEvent's data, copied
    Frame frame;
    ScanGeometry geometry;
    std::optional<SaliencyMap> saliency;
    std::optional<planner::PlanResult> plan;
    std::uint64_t plan_target = 0;
  };
  void work();
  mutable std::mutex work_mutex_;
  std::condition_variable work_cv_;
  std::deque<Owned> work_;
  bool stopping_ = false;
  std::uint64_t dropped_later_ = 0;
  std::thread worker_;  ///< started by the first publish_later()
};

/// `fovea run`'s steering from Foxglove: each user input is decided against the loop's
/// settings as they are now (a viewer may have changed them) and the start-up ones, applied
/// (attention and planner reconfigured; an ROI replaces the plans of the next uniform frames
/// with the band, as the node does) and answered with a status naming what was wrong or what
/// will happen.
class RunSteering {
 public:
  explicit RunSteering(loop::FoveationLoop& loop);
  void poll(foxglove::Server& server);

 private:
  loop::FoveationLoop& loop_;
  runtime::SteeringSettings startup_;
  runtime::SteeringSettings current_;
};

/// `fovea node`'s steering from Foxglove: each user input goes to the node as a robot
/// client's would (a RobotClient on the node's own port), so the node validates and applies
/// it; its reply is the status. An input without an algorithm names the start-up one.
class NodeSteering {
 public:
  NodeSteering(const runtime::Endpoint& node, std::string startup_algorithm);
  ~NodeSteering();
  void poll(foxglove::Server& server);

 private:
  std::string startup_algorithm_;
  runtime::ClientConfig config_;
  std::unique_ptr<runtime::RobotClient> client_;
  std::map<std::uint32_t, std::uint64_t> pending_;  ///< request id -> Foxglove client
  std::size_t replies_seen_ = 0;
};

}  // namespace fovea::app
