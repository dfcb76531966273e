#pragma once
// A Foxglove WebSocket protocol server (foxglove/ws-protocol, subprotocols
// foxglove.websocket.v1 and foxglove.sdk.v1) on Boost.Beast, as a ros::ChannelSink: the loop
// advertises channels and publishes messages; each connected client gets serverInfo first,
// then the channels, and messageData for what it subscribed to.
//
// The loop's side never waits on the network: publish() copies the payload once (shared by
// every client) and hands it to the server's one I/O thread; each client has a bounded
// SendQueue (send_queue.hpp) that drops its oldest data when the client reads too slowly and
// tells it with a status warning; drops are counted in stats(). When the I/O thread itself
// falls behind, publish() drops (counted) instead of queueing without bound.
//
// clientPublish: a client may advertise channels on the topics the host allows
// (ServerConfig::client_topics, json encoding) and publish on them; each message is queued
// for the host (poll_publication(), bounded) which answers with status(). Anything else a
// client sends that is not a valid message (unknown op or channel, bad field, oversized) gets
// a status error naming what was wrong; the connection stays open.
//
// Thread safety: every public function may be called from any thread. Construction throws
// std::runtime_error when the address cannot be bound, ConfigError for a bad config.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fovea/foxglove/protocol.hpp"
#include "fovea/foxglove/send_queue.hpp"
#include "fovea/ros/channel.hpp"

namespace fovea::foxglove {

struct ServerConfig {
  std::string address = "127.0.0.1";  ///< IPv4/IPv6 literal to listen on
  int port = 8765;                    ///< [0, 65535]; 0 = an ephemeral port (see port())
  std::string name = "fovea";         ///< serverInfo's name
  int max_clients = 16;               ///< [1, 256]
  QueueLimits queue;                  ///< per client
  std::size_t max_client_message_bytes = 65536;  ///< larger ones close the socket, [64, 16 MiB]
  std::size_t pending_messages = 1024;  ///< published, not yet taken by the I/O thread, [1, 1e6]
  std::vector<std::string> client_topics;  ///< topics clients may publish on (json); empty: none
  std::size_t publication_queue = 64;      ///< client publications waiting, [1, 4096]
  void validate() const;                   ///< throws ConfigError("foxglove.<field>", ...)
};

/// Parses "HOST:PORT" (e.g. "127.0.0.1:8765", "[::1]:0"). Throws ConfigError
/// ("foxglove.listen", ...) when malformed.
ServerConfig parse_listen(const std::string& host_port);

/// A message a client published on one of ServerConfig::client_topics.
struct ClientPublication {
  std::uint64_t client = 0;  ///< the connection, for status()
  std::string topic;
  std::string encoding;
  std::vector<std::uint8_t> payload;
};

struct ServerStats {
  std::uint64_t published = 0;        ///< publish() calls
  std::uint64_t dropped_pending = 0;  ///< publish() calls dropped: the I/O thread was behind
  std::uint64_t sent = 0;             ///< messageData written (all clients)
  std::uint64_t dropped_slow_client = 0;  ///< messageData dropped from a slow client's queue
  std::uint64_t slow_warnings = 0;        ///< status warnings sent for it
  std::uint64_t client_errors = 0;        ///< bad client messages answered with a status error
  std::uint64_t publications = 0;         ///< client publications queued for the host
  std::uint64_t refused_handshakes = 0;   ///< no known subprotocol, too many clients, not /
  int clients = 0;                        ///< connected now
};

class Server : public ros::ChannelSink {
 public:
  explicit Server(const ServerConfig& config);
  ~Server() override;
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const noexcept;

  ros::ChannelId advertise(const ros::Channel& channel) override;
  void unadvertise(ros::ChannelId channel);
  void publish(ros::ChannelId channel, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
               std::span<const std::uint8_t> data) override;
  /// True when some client subscribes to `channel` (a host may skip encoding otherwise).
  bool has_subscribers(ros::ChannelId channel) const;

  /// The next client publication, if any. Never blocks.
  std::optional<ClientPublication> poll_publication();
  /// A status message to one client (0: every client).
  void status(std::uint64_t client, StatusLevel level, const std::string& message);

  ServerStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fovea::foxglove
