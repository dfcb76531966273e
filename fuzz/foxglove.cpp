// libFuzzer target: the Foxglove server's client-message parsers (fovea/foxglove/protocol.hpp
// and messages.hpp's parse_user_input), what a WebSocket client controls.
//
// Input: one mode byte, then the message: mode % 3 == 0 a text message (parse_client_text),
// 1 a binary message (parse_client_binary), 2 a user input (parse_user_input).
// Properties (a violation aborts): the parsers never throw; a refusal always says why; an
// accepted binary message's payload is exactly the bytes after its 5-byte header; an
// accepted subscribe / advertise re-encodes to JSON the parser accepts again.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <string>
#include <variant>

#include <nlohmann/json.hpp>

#include "fovea/foxglove/messages.hpp"
#include "fovea/foxglove/protocol.hpp"

namespace {

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "fuzz_foxglove: property violated: %s\n", what);
  std::abort();
}

using fovea::foxglove::ClientAdvertise;
using fovea::foxglove::Subscribe;

void text(std::string_view message) {
  std::string error;
  const auto parsed = fovea::foxglove::parse_client_text(message, &error);
  if (!parsed) {
    if (error.empty()) fail("a refused text message without a reason");
    return;
  }
  nlohmann::json again;
  if (const auto* s = std::get_if<Subscribe>(&*parsed)) {
    again = {{"op", "subscribe"}, {"subscriptions", nlohmann::json::array()}};
    for (const auto& sub : s->subscriptions) {
      again["subscriptions"].push_back({{"id", sub.id}, {"channelId", sub.channel_id}});
    }
  } else if (const auto* a = std::get_if<ClientAdvertise>(&*parsed)) {
    again = {{"op", "advertise"}, {"channels", nlohmann::json::array()}};
    for (const auto& c : a->channels) {
      again["channels"].push_back(
          {{"id", c.id}, {"topic", c.topic}, {"encoding", c.encoding}, {"schemaName", c.schema_name}});
    }
  } else {
    return;
  }
  const auto reparsed = fovea::foxglove::parse_client_text(
      again.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), &error);
  if (!reparsed || reparsed->index() != parsed->index()) fail("a re-encoded message is refused");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t mode = data[0] % 3;
  const std::span<const std::uint8_t> body(data + 1, size - 1);
  const std::string_view as_text(reinterpret_cast<const char*>(body.data()), body.size());
  std::string error;
  if (mode == 0) {
    text(as_text);
  } else if (mode == 1) {
    const auto d = fovea::foxglove::parse_client_binary(body, &error);
    if (!d && error.empty()) fail("a refused binary message without a reason");
    if (d && (body.size() < 5 || d->payload.data() != body.data() + 5 ||
              d->payload.size() != body.size() - 5)) {
      fail("the payload is not the bytes after the header");
    }
  } else {
    const auto input = fovea::foxglove::parse_user_input(as_text, &error);
    if (!input && error.empty()) fail("a refused user input without a reason");
  }
  return 0;
}
