#pragma once
// The Foxglove WebSocket protocol's messages (foxglove/ws-protocol, docs/spec.md), as pure
// functions: client messages parsed into values or a reason, server messages encoded. No
// sockets; the server (server.hpp) and the fuzz target use these.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "fovea/ros/channel.hpp"

namespace fovea::foxglove {

/// The subprotocol names this server speaks, in order of preference (the spec's name and
/// its newer name; the messages are the same).
inline constexpr std::string_view kSubprotocolV1 = "foxglove.websocket.v1";
inline constexpr std::string_view kSubprotocolSdk = "foxglove.sdk.v1";

/// The subprotocol to answer for a Sec-WebSocket-Protocol request header (a comma-separated
/// list): the first offered name this server speaks; nullopt when none is.
std::optional<std::string> choose_subprotocol(std::string_view offered);

// ---- client -> server ------------------------------------------------------------------------

struct Subscription {
  std::uint32_t id = 0;          ///< chosen by the client, names the subscription in messageData
  std::uint32_t channel_id = 0;  ///< a channel the server advertised
};
struct Subscribe {
  std::vector<Subscription> subscriptions;
};
struct Unsubscribe {
  std::vector<std::uint32_t> subscription_ids;
};
/// A channel the client will publish on (capability clientPublish).
struct ClientChannel {
  std::uint32_t id = 0;
  std::string topic;
  std::string encoding;     ///< e.g. "json"
  std::string schema_name;  ///< may be empty
};
struct ClientAdvertise {
  std::vector<ClientChannel> channels;
};
struct ClientUnadvertise {
  std::vector<std::uint32_t> channel_ids;
};
using ClientMessage = std::variant<Subscribe, Unsubscribe, ClientAdvertise, ClientUnadvertise>;

/// Parses a client text message. On failure returns nullopt and sets `error` to what was
/// wrong, naming the op and the field (e.g. "subscribe: subscriptions[1].channelId must be an
/// unsigned 32-bit integer"); ops of capabilities this server lacks (parameters, services,
/// assets, connection graph) are refused by name. Never throws.
std::optional<ClientMessage> parse_client_text(std::string_view text, std::string* error);

/// Binary client message data (op 0x01): channel id u32 LE, then the payload.
struct ClientData {
  std::uint32_t channel_id = 0;
  std::span<const std::uint8_t> payload;  ///< a view into the parsed bytes
};
/// Parses a client binary message; nullopt with `error` set for an empty message, an unknown
/// op or a truncated header. Never throws.
std::optional<ClientData> parse_client_binary(std::span<const std::uint8_t> bytes,
                                              std::string* error);

// ---- server -> client ------------------------------------------------------------------------

enum class StatusLevel : int { info = 0, warning = 1, error = 2 };

struct ServerInfo {
  std::string name;
  std::vector<std::string> capabilities;         ///< e.g. "clientPublish"
  std::vector<std::string> supported_encodings;  ///< client publish encodings, e.g. "json"
  std::string session_id;
};

std::string server_info_json(const ServerInfo& info);
std::string status_json(StatusLevel level, std::string_view message);

struct AdvertisedChannel {
  ros::ChannelId id = 0;
  ros::Channel channel;
};
std::string advertise_json(std::span<const AdvertisedChannel> channels);
std::string unadvertise_json(std::span<const ros::ChannelId> ids);

/// The 13-byte header of a binary messageData: op 0x01, subscription id u32 LE, receive
/// timestamp u64 LE (nanoseconds); the payload follows it in the same WebSocket message.
inline constexpr std::size_t kMessageDataHeaderBytes = 13;
std::array<std::uint8_t, kMessageDataHeaderBytes> message_data_header(
    std::uint32_t subscription_id, std::uint64_t receive_time_ns);

}  // namespace fovea::foxglove
