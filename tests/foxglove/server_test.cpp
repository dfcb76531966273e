#include "fovea/foxglove/server.hpp"

#include <gtest/gtest.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <chrono>
#include <thread>

#include <nlohmann/json.hpp>

#include "fovea/core/errors.hpp"

namespace fovea::foxglove {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using nlohmann::json;
using namespace std::chrono_literals;

ServerConfig ephemeral() {
  ServerConfig c;
  c.port = 0;
  c.client_topics = {"/fovea/user_input"};
  return c;
}

/// A synchronous WebSocket client of the server (5 s timeouts).
class Client {
 public:
  Client(int port, const std::string& subprotocol) : ws_(ioc_) {
    beast::get_lowest_layer(ws_).expires_after(5s);
    beast::get_lowest_layer(ws_).connect(
        tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
    ws_.set_option(websocket::stream_base::decorator([subprotocol](websocket::request_type& req) {
      req.set(http::field::sec_websocket_protocol, subprotocol);
    }));
    websocket::response_type res;
    ws_.handshake(res, "127.0.0.1:" + std::to_string(port), "/");
    subprotocol_ = std::string(res[http::field::sec_websocket_protocol]);
  }
  const std::string& subprotocol() const { return subprotocol_; }
  /// The next message; binary ones as raw bytes.
  std::string read(bool* binary = nullptr) {
    beast::get_lowest_layer(ws_).expires_after(5s);
    beast::flat_buffer b;
    ws_.read(b);
    if (binary) *binary = ws_.got_binary();
    return beast::buffers_to_string(b.data());
  }
  json read_json() {
    bool binary = true;
    const std::string m = read(&binary);
    EXPECT_FALSE(binary);
    return json::parse(m);
  }
  /// The next text message with op `op`, skipping others (bounded).
  json read_op(const std::string& op) {
    for (int i = 0; i < 50; ++i) {
      bool binary = false;
      const std::string m = read(&binary);
      if (binary) continue;
      json j = json::parse(m);
      if (j["op"] == op) return j;
    }
    ADD_FAILURE() << "no " << op;
    return {};
  }
  void send(const std::string& text) {
    ws_.text(true);
    ws_.write(asio::buffer(text));
  }
  void send_binary(const std::vector<std::uint8_t>& bytes) {
    ws_.binary(true);
    ws_.write(asio::buffer(bytes));
  }

 private:
  asio::io_context ioc_;
  websocket::stream<beast::tcp_stream> ws_;
  std::string subprotocol_;
};

template <typename F>
bool eventually(F&& f) {
  for (int i = 0; i < 500; ++i) {
    if (f()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

TEST(FoxgloveServer, ConfigIsValidated) {
  ServerConfig c;
  c.address = "not-an-address";
  EXPECT_THROW(c.validate(), ConfigError);
  EXPECT_THROW(parse_listen("8765"), ConfigError);
  EXPECT_THROW(parse_listen("127.0.0.1:x"), ConfigError);
  EXPECT_EQ(parse_listen("localhost:0").address, "127.0.0.1");
  EXPECT_EQ(parse_listen("[::1]:9").port, 9);
  EXPECT_EQ(ServerConfig{}.address, "127.0.0.1");
}

TEST(FoxgloveServer, HandshakeServerInfoAdvertiseSubscribeMessageData) {
  Server server(ephemeral());
  const ros::ChannelId id = server.advertise({"/t", "json", "fovea.T", "jsonschema", "{}"});
  for (const char* name : {"foxglove.websocket.v1", "foxglove.sdk.v1"}) {
    Client c(server.port(), name);
    EXPECT_EQ(c.subprotocol(), name);
    const json info = c.read_json();
    EXPECT_EQ(info["op"], "serverInfo");
    EXPECT_EQ(info["capabilities"], json::array({"clientPublish"}));
    const json adv = c.read_json();
    ASSERT_EQ(adv["op"], "advertise");
    EXPECT_EQ(adv["channels"][0]["id"], id);
    EXPECT_EQ(adv["channels"][0]["topic"], "/t");
    c.send(json{{"op", "subscribe"}, {"subscriptions", {{{"id", 42}, {"channelId", id}}}}}.dump());
    ASSERT_TRUE(eventually([&] { return server.has_subscribers(id); }));
    const std::uint8_t payload[] = {'{', '}'};
    server.publish(id, 0x0102030405060708ull, 5, payload);
    bool binary = false;
    const std::string m = c.read(&binary);
    ASSERT_TRUE(binary);
    ASSERT_EQ(m.size(), kMessageDataHeaderBytes + 2);
    EXPECT_EQ(static_cast<std::uint8_t>(m[0]), 0x01);
    EXPECT_EQ(static_cast<std::uint8_t>(m[1]), 42);
    EXPECT_EQ(static_cast<std::uint8_t>(m[5]), 0x08);
    EXPECT_EQ(m.substr(13), "{}");
    c.send(json{{"op", "unsubscribe"}, {"subscriptionIds", {42}}}.dump());
    ASSERT_TRUE(eventually([&] { return !server.has_subscribers(id); }));
  }
  // A channel advertised while a client is connected reaches it.
  Client c(server.port(), "foxglove.websocket.v1");
  c.read_op("advertise");
  server.advertise({"/u", "json", "fovea.U", "jsonschema", "{}"});
  EXPECT_EQ(c.read_op("advertise")["channels"][0]["topic"], "/u");
}

TEST(FoxgloveServer, RefusesAnUnknownSubprotocol) {
  Server server(ephemeral());
  EXPECT_THROW(Client(server.port(), "some.other.v1"), boost::system::system_error);
  EXPECT_TRUE(eventually([&] { return server.stats().refused_handshakes == 1; }));
}

TEST(FoxgloveServer, BadClientMessagesGetAStatusNamingThem) {
  Server server(ephemeral());
  Client c(server.port(), "foxglove.websocket.v1");
  c.read_op("serverInfo");
  c.send(R"({"op":"frobnicate"})");
  json s = c.read_op("status");
  EXPECT_EQ(s["level"], 2);
  EXPECT_EQ(s["message"], "unknown op 'frobnicate'");
  c.send(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":99}]})");
  EXPECT_EQ(c.read_op("status")["message"], "subscribe: channel 99 is not advertised");
  c.send(R"({"op":"unsubscribe","subscriptionIds":[5]})");
  EXPECT_EQ(c.read_op("status")["message"], "unsubscribe: no subscription 5");
  c.send(R"({"op":"advertise","channels":[{"id":1,"topic":"/other","encoding":"json"}]})");
  EXPECT_NE(c.read_op("status")["message"].get<std::string>().find("'/other' is not one"),
            std::string::npos);
  c.send(R"({"op":"advertise","channels":[{"id":1,"topic":"/fovea/user_input","encoding":"cdr"}]})");
  EXPECT_NE(c.read_op("status")["message"].get<std::string>().find("encoding 'cdr'"),
            std::string::npos);
  c.send_binary({0x01, 9, 0, 0, 0, 'x'});
  EXPECT_EQ(c.read_op("status")["message"],
            "message data: channel 9 was not advertised by this client");
  c.send_binary({0x07});
  EXPECT_EQ(c.read_op("status")["message"], "unknown binary op 0x07");
  EXPECT_EQ(server.stats().client_errors, 7u);
}

TEST(FoxgloveServer, ClientPublicationsReachTheHostAndStatusAnswers) {
  Server server(ephemeral());
  Client c(server.port(), "foxglove.sdk.v1");
  c.read_op("serverInfo");
  c.send(R"({"op":"advertise","channels":[{"id":3,"topic":"/fovea/user_input","encoding":"json","schemaName":"fovea.UserInput"}]})");
  c.send_binary({0x01, 3, 0, 0, 0, '{', '}'});
  std::optional<ClientPublication> p;
  ASSERT_TRUE(eventually([&] { return (p = server.poll_publication()).has_value(); }));
  EXPECT_EQ(p->topic, "/fovea/user_input");
  EXPECT_EQ(p->encoding, "json");
  EXPECT_EQ(std::string(p->payload.begin(), p->payload.end()), "{}");
  server.status(p->client, StatusLevel::info, "accepted");
  const json s = c.read_op("status");
  EXPECT_EQ(s["level"], 0);
  EXPECT_EQ(s["message"], "accepted");
}

TEST(FoxgloveServer, UnsubscribedChannelsAreNotCopied) {
  Server server(ephemeral());
  const ros::ChannelId id = server.advertise({"/t", "json", "fovea.T", "jsonschema", "{}"});
  const std::uint8_t payload[] = {1};
  server.publish(id, 1, 1, payload);
  server.publish(999, 1, 1, payload);  // unknown channel: ignored
  const ServerStats s = server.stats();
  EXPECT_EQ(s.published, 2u);
  EXPECT_EQ(s.sent, 0u);
}

}  // namespace
}  // namespace fovea::foxglove
