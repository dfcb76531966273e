#pragma once
// `--foxglove HOST:PORT` of fovea run, node and demo: a Foxglove WebSocket server with the
// fovea topics (fovea/foxglove/publisher.hpp), and for `fovea run` the user input clients
// publish on /fovea/user_input, validated by runtime::decide_steering and applied to the loop.

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "fovea/foxglove/publisher.hpp"
#include "fovea/foxglove/server.hpp"
#include "fovea/loop/foveation_loop.hpp"
#include "fovea/runtime/user_input.hpp"

namespace fovea::app {

class FoxgloveOutput {
 public:
  /// client_publish: accept user input on /fovea/user_input (the host polls and applies it).
  FoxgloveOutput(const std::string& listen, bool client_publish);
  int port() const { return server_.port(); }
  /// Prints "foxglove: ws://HOST:PORT" on stdout.
  void announce() const;
  /// Publishes one step; thread-safe. Records the time it took (publish_ms()).
  void publish(const ros::FrameEvent& event);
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
  std::uint64_t last_roi_frame_ = ~0ull;
  std::uint32_t roi_left_ = 0;  ///< uniform frames the ROI still lasts (roi_frames > 0)
};

}  // namespace fovea::app
