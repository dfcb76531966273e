#pragma once
// `fovea client`: the robot (paper Figure 1, the end user). Subscribes to a node, measures what
// arrives, optionally saves it (a range sequence: uniform and zoomed frames, zoomed ones with
// their row elevations in lines/; and one PLY point cloud per frame), and steers the node with
// user input.
//
// One Asio thread receives, decodes, measures and saves; a slow disk therefore slows only this
// client (the node drops frames for it and says so in every frame: dropped_for_client).
// Latency is measured as this host's steady clock minus the node's ready_ns, which is meaningful
// only when node and client run on the same host (the default: loopback).
// Thread safety: all public functions may be called from any thread.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fovea/protocol/messages.hpp"
#include "fovea/runtime/endpoint.hpp"
#include "fovea/runtime/stats.hpp"

namespace fovea::runtime {

struct ClientConfig {
  Endpoint node{"127.0.0.1", 0};
  std::string name = "fovea-client";
  std::uint8_t streams = protocol::kStreamAll;
  std::optional<std::filesystem::path> save_dir;  ///< range sequence written here
  bool save_ply = false;                          ///< also <save_dir>/ply/NNNNNN.ply per frame
  bool overwrite = false;                         ///< replace a sequence already in save_dir
  /// Sent in order right after subscribing (request ids are assigned 1, 2, ...).
  std::vector<protocol::UserInput> inputs;
  /// Testing aid: read nothing after the first this-many bytes (a stalled robot). 0 = off.
  std::size_t stall_after_bytes = 0;
  /// Called on the client's thread for every frame received (may be empty). Must not block.
  std::function<void(const protocol::RangeFrame&)> on_frame;
  /// Called on the client's thread with the node's hello (before its frames; may be empty).
  std::function<void(const protocol::NodeHello&)> on_hello;
  /// Called on the client's thread for every region of interest received (may be empty): which
  /// plan the node made from which uniform frame, for which zoomed frame, and whether it was
  /// sent. Must not block.
  std::function<void(const protocol::RegionOfInterest&)> on_region;
  void validate() const;  ///< throws ConfigError naming "client.<field>"
};

struct ClientStats {
  std::uint64_t frames = 0;
  std::uint64_t uniform_frames = 0;
  std::uint64_t zoomed_frames = 0;
  std::uint64_t zoomed_with_plan = 0;
  std::uint64_t incomplete_frames = 0;
  std::uint64_t saliency_maps = 0;
  std::uint64_t regions = 0;
  /// Regions whose plan was sent for the very next zoomed frame (the node's immediate steering).
  std::uint64_t regions_immediate = 0;
  std::uint64_t dropped_by_node = 0;    ///< the node's dropped_for_client in the last frame
  std::uint64_t frame_number_gaps = 0;  ///< frames missing between consecutive numbers
  std::uint64_t rejected_messages = 0;  ///< undecodable messages from the node
  std::uint64_t saved_frames = 0;
  std::uint64_t save_errors = 0;
  double frame_rate_hz = 0.0;  ///< frames / time between the first and last frame
  DurationSummary latency_ms;  ///< node ready -> decoded here (same host only)
  protocol::InputState input;  ///< in force per the newest frame
  std::vector<protocol::UserInputReply> replies;
  bool connected = false;
  std::string last_error;
};

class RobotClient {
 public:
  /// Validates the config (ConfigError); opens the save folder (FormatError/ConfigError from
  /// io when it holds a sequence and overwrite is false).
  explicit RobotClient(const ClientConfig& config);
  ~RobotClient();  ///< stops (and finishes the saved sequence)
  RobotClient(const RobotClient&) = delete;
  RobotClient& operator=(const RobotClient&) = delete;

  /// Connects, subscribes, sends the inputs and starts receiving. Throws std::runtime_error
  /// naming the endpoint when the connection is refused or the name does not resolve.
  void start();
  /// Sends one more input (its request id is assigned and returned).
  std::uint32_t send_input(protocol::UserInput input);
  /// Closes the connection, joins the thread, finishes the saved sequence. Idempotent.
  void stop();
  /// Waits until `frames` frames have been received or the connection ended (false on timeout).
  bool wait_frames(std::uint64_t frames, std::chrono::milliseconds timeout);
  ClientStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::string format_stats(const ClientStats& stats);
std::string to_json(const ClientStats& stats);

}  // namespace fovea::runtime
