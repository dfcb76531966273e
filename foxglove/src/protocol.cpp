// Client messages parsed with nlohmann-json (never throwing: every field's type is checked
// before it is read), server messages built with it.

#include "fovea/foxglove/protocol.hpp"

#include <nlohmann/json.hpp>

namespace fovea::foxglove {
namespace {

using nlohmann::json;

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return std::string(s.substr(b, e - b + 1));
}

bool is_u32(const json& v) {
  return v.is_number_unsigned() && v.get<std::uint64_t>() <= 0xffffffffull;
}

/// Field `key` of `object` as a u32, or the reason it is not one ("" when it is).
std::string read_u32(const json& object, const char* key, const std::string& where,
                     std::uint32_t* out) {
  const auto it = object.find(key);
  if (it == object.end()) return where + "." + key + " is missing";
  if (!is_u32(*it)) return where + "." + key + " must be an unsigned 32-bit integer";
  *out = it->get<std::uint32_t>();
  return {};
}

std::string read_string(const json& object, const char* key, const std::string& where,
                        bool required, std::string* out) {
  const auto it = object.find(key);
  if (it == object.end()) return required ? where + "." + key + " is missing" : std::string{};
  if (!it->is_string()) return where + "." + key + " must be a string";
  *out = it->get<std::string>();
  return {};
}

/// The array field `key` of the message, or the reason it is not one.
const json* array_field(const json& message, const char* op, const char* key, std::string* error) {
  const auto it = message.find(key);
  if (it == message.end() || !it->is_array()) {
    *error = std::string(op) + ": '" + key + "' must be an array";
    return nullptr;
  }
  return &*it;
}

std::optional<std::vector<std::uint32_t>> u32_array(const json& message, const char* op,
                                                    const char* key, std::string* error) {
  const json* array = array_field(message, op, key, error);
  if (!array) return std::nullopt;
  std::vector<std::uint32_t> ids;
  for (std::size_t i = 0; i < array->size(); ++i) {
    if (!is_u32((*array)[i])) {
      *error = std::string(op) + ": " + key + "[" + std::to_string(i) +
               "] must be an unsigned 32-bit integer";
      return std::nullopt;
    }
    ids.push_back((*array)[i].get<std::uint32_t>());
  }
  return ids;
}

}  // namespace

std::optional<std::string> choose_subprotocol(std::string_view offered) {
  std::vector<std::string> names;
  std::size_t start = 0;
  while (start <= offered.size()) {
    const auto comma = offered.find(',', start);
    const auto end = comma == std::string_view::npos ? offered.size() : comma;
    names.push_back(trim(offered.substr(start, end - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  for (const auto& name : names) {
    if (name == kSubprotocolV1 || name == kSubprotocolSdk) return name;
  }
  return std::nullopt;
}

std::optional<ClientMessage> parse_client_text(std::string_view text, std::string* error) {
  std::string scratch;
  std::string& why = error ? *error : scratch;
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    why = "not a JSON object";
    return std::nullopt;
  }
  const auto op_it = j.find("op");
  if (op_it == j.end() || !op_it->is_string()) {
    why = "'op' must be a string";
    return std::nullopt;
  }
  const std::string op = op_it->get<std::string>();
  if (op == "subscribe") {
    const json* array = array_field(j, "subscribe", "subscriptions", &why);
    if (!array) return std::nullopt;
    Subscribe s;
    for (std::size_t i = 0; i < array->size(); ++i) {
      const json& item = (*array)[i];
      const std::string where = "subscribe: subscriptions[" + std::to_string(i) + "]";
      if (!item.is_object()) {
        why = where + " must be an object";
        return std::nullopt;
      }
      Subscription sub;
      why = read_u32(item, "id", where, &sub.id);
      if (why.empty()) why = read_u32(item, "channelId", where, &sub.channel_id);
      if (!why.empty()) return std::nullopt;
      s.subscriptions.push_back(sub);
    }
    return s;
  }
  if (op == "unsubscribe") {
    auto ids = u32_array(j, "unsubscribe", "subscriptionIds", &why);
    if (!ids) return std::nullopt;
    return Unsubscribe{std::move(*ids)};
  }
  if (op == "advertise") {
    const json* array = array_field(j, "advertise", "channels", &why);
    if (!array) return std::nullopt;
    ClientAdvertise a;
    for (std::size_t i = 0; i < array->size(); ++i) {
      const json& item = (*array)[i];
      const std::string where = "advertise: channels[" + std::to_string(i) + "]";
      if (!item.is_object()) {
        why = where + " must be an object";
        return std::nullopt;
      }
      ClientChannel c;
      why = read_u32(item, "id", where, &c.id);
      if (why.empty()) why = read_string(item, "topic", where, true, &c.topic);
      if (why.empty()) why = read_string(item, "encoding", where, true, &c.encoding);
      if (why.empty()) why = read_string(item, "schemaName", where, false, &c.schema_name);
      if (!why.empty()) return std::nullopt;
      a.channels.push_back(std::move(c));
    }
    return a;
  }
  if (op == "unadvertise") {
    auto ids = u32_array(j, "unadvertise", "channelIds", &why);
    if (!ids) return std::nullopt;
    return ClientUnadvertise{std::move(*ids)};
  }
  static const std::pair<const char*, const char*> kUnsupported[] = {
      {"getParameters", "parameters"},
      {"setParameters", "parameters"},
      {"subscribeParameterUpdates", "parametersSubscribe"},
      {"unsubscribeParameterUpdates", "parametersSubscribe"},
      {"subscribeConnectionGraph", "connectionGraph"},
      {"unsubscribeConnectionGraph", "connectionGraph"},
      {"fetchAsset", "assets"},
  };
  for (const auto& [name, capability] : kUnsupported) {
    if (op == name) {
      why = "op '" + op + "' needs capability '" + capability + "', which this server lacks";
      return std::nullopt;
    }
  }
  why = "unknown op '" + op + "'";
  return std::nullopt;
}

std::optional<ClientData> parse_client_binary(std::span<const std::uint8_t> bytes,
                                              std::string* error) {
  std::string scratch;
  std::string& why = error ? *error : scratch;
  if (bytes.empty()) {
    why = "empty binary message";
    return std::nullopt;
  }
  if (bytes[0] == 0x02) {
    why = "binary op 0x02 (service call request) needs capability 'services', which this "
          "server lacks";
    return std::nullopt;
  }
  if (bytes[0] != 0x01) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "unknown binary op 0x%02x", bytes[0]);
    why = buf;
    return std::nullopt;
  }
  if (bytes.size() < 5) {
    why = "message data: " + std::to_string(bytes.size()) +
          " bytes, the header needs 5 (op, channel id u32)";
    return std::nullopt;
  }
  ClientData d;
  d.channel_id = static_cast<std::uint32_t>(bytes[1]) | static_cast<std::uint32_t>(bytes[2]) << 8 |
                 static_cast<std::uint32_t>(bytes[3]) << 16 |
                 static_cast<std::uint32_t>(bytes[4]) << 24;
  d.payload = bytes.subspan(5);
  return d;
}

std::string server_info_json(const ServerInfo& info) {
  return json{{"op", "serverInfo"},
              {"name", info.name},
              {"capabilities", info.capabilities},
              {"supportedEncodings", info.supported_encodings},
              {"metadata", json::object()},
              {"sessionId", info.session_id}}
      .dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string status_json(StatusLevel level, std::string_view message) {
  return json{{"op", "status"}, {"level", static_cast<int>(level)}, {"message", message}}.dump(
      -1, ' ', false, json::error_handler_t::replace);
}

std::string advertise_json(std::span<const AdvertisedChannel> channels) {
  json list = json::array();
  for (const auto& c : channels) {
    list.push_back({{"id", c.id},
                    {"topic", c.channel.topic},
                    {"encoding", c.channel.message_encoding},
                    {"schemaName", c.channel.schema_name},
                    {"schema", c.channel.schema},
                    {"schemaEncoding", c.channel.schema_encoding}});
  }
  return json{{"op", "advertise"}, {"channels", std::move(list)}}.dump(
      -1, ' ', false, json::error_handler_t::replace);
}

std::string unadvertise_json(std::span<const ros::ChannelId> ids) {
  return json{{"op", "unadvertise"}, {"channelIds", std::vector<ros::ChannelId>(ids.begin(), ids.end())}}
      .dump();
}

std::array<std::uint8_t, kMessageDataHeaderBytes> message_data_header(
    std::uint32_t subscription_id, std::uint64_t receive_time_ns) {
  std::array<std::uint8_t, kMessageDataHeaderBytes> h{};
  h[0] = 0x01;
  for (int i = 0; i < 4; ++i) h[1 + i] = static_cast<std::uint8_t>(subscription_id >> (8 * i));
  for (int i = 0; i < 8; ++i) h[5 + i] = static_cast<std::uint8_t>(receive_time_ns >> (8 * i));
  return h;
}

}  // namespace fovea::foxglove
