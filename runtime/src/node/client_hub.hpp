#pragma once
// The node's client hub: the robot clients. It owns the client listener and the client thread
// (an Asio I/O thread): it accepts clients (node_hello), keeps their subscriptions, writes to
// each from its own bounded latest-wins queue of client_queue_frames frames (a slow client has
// its oldest frames dropped and counted, and delays nobody else), answers their user input
// (decide_steering; the attention worker applies it) and counts all of it in NodeStats.
// The post_* members may be called from any thread; everything else runs on the client thread.

#include <cstdint>
#include <future>
#include <map>
#include <memory>
#include <string>

#include "link/connection.hpp"
#include "link/io_thread.hpp"
#include "node/node_state.hpp"

namespace fovea::runtime::detail {

class ClientHub {
 public:
  /// Binds the client listener (std::runtime_error naming the address).
  explicit ClientHub(NodeShared& shared);

  std::uint16_t port() const noexcept;
  /// Starts accepting, on a client thread at `priority` (0: ordinary scheduling).
  void start(int priority);
  /// Closes the listener and every client on the client thread; the future is ready after.
  std::future<void> shut_down();
  /// Stops and joins the client thread.
  void stop();

  /// A frame for the clients that subscribed to frames.
  void post_frame(std::shared_ptr<const FrameItem> item);
  /// The region of interest of a plan (sent or not) for the clients that subscribed to it.
  void post_roi(std::shared_ptr<const protocol::RegionOfInterest> roi);
  /// After attention on uniform frame `frame`: the input in force when it changed (null
  /// otherwise) to every subscribed client, then the saliency map (empty when it could not be
  /// encoded) to those that subscribed to it.
  void post_attention(std::shared_ptr<const Bytes> saliency, std::shared_ptr<const Bytes> input,
                      std::uint64_t frame);

 private:
  struct ClientSession {
    std::shared_ptr<Connection> conn;
    std::string name;
    bool subscribed = false;
    std::uint8_t streams = 0;
    std::uint64_t dropped = 0;
  };

  void accept();
  void on_client_closed(Connection* key);
  void on_client_message(Connection* key, protocol::Message&& message);
  /// Sends to every subscribed client with `stream` (0: every subscribed client).
  void broadcast(std::uint8_t stream, const std::shared_ptr<const Bytes>& bytes, bool droppable,
                 std::uint64_t tag);
  /// Latest wins: drops the oldest queued droppable messages until one more fits.
  void make_room(ClientSession& session);
  void deliver_frame(const FrameItem& item);

  NodeShared& shared_;
  IoThread io_;
  asio::ip::tcp::acceptor acceptor_;
  std::map<Connection*, ClientSession> clients_;  ///< client thread only
};

}  // namespace fovea::runtime::detail
