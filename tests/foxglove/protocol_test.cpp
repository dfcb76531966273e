#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "fovea/foxglove/protocol.hpp"

namespace fovea::foxglove {
namespace {

using nlohmann::json;

std::string error_of(const std::string& text) {
  std::string error;
  EXPECT_FALSE(parse_client_text(text, &error).has_value()) << text;
  return error;
}

TEST(FoxgloveProtocol, ChoosesAKnownSubprotocol) {
  EXPECT_EQ(choose_subprotocol("foxglove.websocket.v1"), "foxglove.websocket.v1");
  EXPECT_EQ(choose_subprotocol("foxglove.sdk.v1"), "foxglove.sdk.v1");
  EXPECT_EQ(choose_subprotocol("x.y, foxglove.sdk.v1 ,z"), "foxglove.sdk.v1");
  EXPECT_FALSE(choose_subprotocol("").has_value());
  EXPECT_FALSE(choose_subprotocol("foxglove.websocket.v2").has_value());
}

TEST(FoxgloveProtocol, ParsesSubscribeAndUnsubscribe) {
  std::string error;
  const auto m = parse_client_text(
      R"({"op":"subscribe","subscriptions":[{"id":3,"channelId":7},{"id":4,"channelId":1}]})",
      &error);
  ASSERT_TRUE(m) << error;
  const auto& s = std::get<Subscribe>(*m);
  ASSERT_EQ(s.subscriptions.size(), 2u);
  EXPECT_EQ(s.subscriptions[0].id, 3u);
  EXPECT_EQ(s.subscriptions[0].channel_id, 7u);
  const auto u = parse_client_text(R"({"op":"unsubscribe","subscriptionIds":[3,4]})", &error);
  ASSERT_TRUE(u) << error;
  EXPECT_EQ(std::get<Unsubscribe>(*u).subscription_ids, (std::vector<std::uint32_t>{3, 4}));
}

TEST(FoxgloveProtocol, ParsesClientAdvertise) {
  std::string error;
  const auto m = parse_client_text(
      R"({"op":"advertise","channels":[{"id":1,"topic":"/fovea/user_input","encoding":"json",)"
      R"("schemaName":"fovea.UserInput"}]})",
      &error);
  ASSERT_TRUE(m) << error;
  const auto& a = std::get<ClientAdvertise>(*m);
  ASSERT_EQ(a.channels.size(), 1u);
  EXPECT_EQ(a.channels[0].topic, "/fovea/user_input");
  EXPECT_EQ(a.channels[0].encoding, "json");
  const auto u = parse_client_text(R"({"op":"unadvertise","channelIds":[1]})", &error);
  ASSERT_TRUE(u) << error;
  EXPECT_EQ(std::get<ClientUnadvertise>(*u).channel_ids, (std::vector<std::uint32_t>{1}));
}

TEST(FoxgloveProtocol, NamesWhatIsWrong) {
  EXPECT_EQ(error_of("[1,2]"), "not a JSON object");
  EXPECT_EQ(error_of("{\"op\""), "not a JSON object");
  EXPECT_EQ(error_of(R"({"subscriptions":[]})"), "'op' must be a string");
  EXPECT_EQ(error_of(R"({"op":"frobnicate"})"), "unknown op 'frobnicate'");
  EXPECT_NE(error_of(R"({"op":"getParameters","parameterNames":[]})").find("capability 'parameters'"),
            std::string::npos);
  EXPECT_EQ(error_of(R"({"op":"subscribe"})"), "subscribe: 'subscriptions' must be an array");
  EXPECT_EQ(error_of(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":2},{"id":2,"channelId":"3"}]})"),
            "subscribe: subscriptions[1].channelId must be an unsigned 32-bit integer");
  EXPECT_EQ(error_of(R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":2}]})"),
            "subscribe: subscriptions[0].id must be an unsigned 32-bit integer");
  EXPECT_EQ(error_of(R"({"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":2}]})"),
            "subscribe: subscriptions[0].id must be an unsigned 32-bit integer");
  EXPECT_EQ(error_of(R"({"op":"subscribe","subscriptions":[{"channelId":2}]})"),
            "subscribe: subscriptions[0].id is missing");
  EXPECT_EQ(error_of(R"({"op":"unsubscribe","subscriptionIds":[1,1.5]})"),
            "unsubscribe: subscriptionIds[1] must be an unsigned 32-bit integer");
  EXPECT_EQ(error_of(R"({"op":"advertise","channels":[{"id":1,"encoding":"json"}]})"),
            "advertise: channels[0].topic is missing");
  EXPECT_EQ(error_of(R"({"op":"advertise","channels":[7]})"),
            "advertise: channels[0] must be an object");
}

TEST(FoxgloveProtocol, ParsesClientBinary) {
  std::string error;
  const std::uint8_t ok[] = {0x01, 0x04, 0x03, 0x02, 0x01, 'h', 'i'};
  const auto d = parse_client_binary(ok, &error);
  ASSERT_TRUE(d) << error;
  EXPECT_EQ(d->channel_id, 0x01020304u);
  EXPECT_EQ(d->payload.size(), 2u);
  EXPECT_EQ(d->payload[0], 'h');
  EXPECT_FALSE(parse_client_binary({}, &error));
  EXPECT_EQ(error, "empty binary message");
  const std::uint8_t unknown[] = {0x09, 0, 0, 0, 0};
  EXPECT_FALSE(parse_client_binary(unknown, &error));
  EXPECT_EQ(error, "unknown binary op 0x09");
  const std::uint8_t short_header[] = {0x01, 0, 0};
  EXPECT_FALSE(parse_client_binary(short_header, &error));
  EXPECT_NE(error.find("needs 5"), std::string::npos);
}

TEST(FoxgloveProtocol, EncodesServerMessages) {
  const json info = json::parse(server_info_json({"fovea", {"clientPublish"}, {"json"}, "7"}));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["capabilities"], json::array({"clientPublish"}));
  EXPECT_EQ(info["supportedEncodings"], json::array({"json"}));
  const json status = json::parse(status_json(StatusLevel::warning, "slow"));
  EXPECT_EQ(status["op"], "status");
  EXPECT_EQ(status["level"], 1);
  EXPECT_EQ(status["message"], "slow");
  const AdvertisedChannel channels[] = {{5, {"/t", "json", "foxglove.Log", "jsonschema", "{}"}}};
  const json adv = json::parse(advertise_json(channels));
  EXPECT_EQ(adv["channels"][0]["id"], 5);
  EXPECT_EQ(adv["channels"][0]["topic"], "/t");
  EXPECT_EQ(adv["channels"][0]["encoding"], "json");
  EXPECT_EQ(adv["channels"][0]["schemaName"], "foxglove.Log");
  EXPECT_EQ(adv["channels"][0]["schemaEncoding"], "jsonschema");
  const auto h = message_data_header(0x0a0b0c0d, 0x0102030405060708ull);
  const std::array<std::uint8_t, 13> expected = {0x01, 0x0d, 0x0c, 0x0b, 0x0a, 0x08, 0x07,
                                                 0x06, 0x05, 0x04, 0x03, 0x02, 0x01};
  EXPECT_EQ(h, expected);
}

}  // namespace
}  // namespace fovea::foxglove
