#include "fovea/viewer/server.hpp"

#include <gtest/gtest.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <algorithm>
#include <chrono>
#include <thread>

#include "fovea/core/errors.hpp"

namespace fovea::viewer {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using namespace std::chrono_literals;

ViewerConfig ephemeral() {
  ViewerConfig c;
  c.port = 0;
  return c;
}

struct Reply {
  unsigned status = 0;
  std::string content_type;
  std::string body;
};

Reply request(int port, http::verb verb, const std::string& target, std::string body = {},
              std::string host = {}) {
  asio::io_context ioc;
  beast::tcp_stream stream(ioc);
  stream.expires_after(5s);
  stream.connect(
      tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
  http::request<http::string_body> req(verb, target, 11);
  req.set(http::field::host, host.empty() ? "127.0.0.1:" + std::to_string(port) : host);
  if (!body.empty()) {
    req.body() = body;
    req.prepare_payload();
  }
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  beast::error_code ec;
  http::read(stream, buffer, res, ec);
  Reply r;
  if (ec) return r;
  r.status = res.result_int();
  r.content_type = std::string(res[http::field::content_type]);
  r.body = res.body();
  return r;
}

/// A WebSocket page of the server (synchronous client, 5 s timeouts).
class Page {
 public:
  explicit Page(int port, const std::string& origin = {}) : ws_(ioc_) {
    beast::get_lowest_layer(ws_).expires_after(5s);
    beast::get_lowest_layer(ws_).connect(
        tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
    const std::string host = "127.0.0.1:" + std::to_string(port);
    ws_.set_option(websocket::stream_base::decorator([origin](websocket::request_type& req) {
      if (!origin.empty()) req.set(http::field::origin, origin);
    }));
    ws_.handshake(host, "/ws");
  }
  /// The next message: binary (snapshot) or text (acknowledgement).
  std::string read(bool* binary = nullptr) {
    beast::get_lowest_layer(ws_).expires_after(5s);
    beast::flat_buffer b;
    ws_.read(b);
    if (binary) *binary = ws_.got_binary();
    return beast::buffers_to_string(b.data());
  }
  /// The next text message, skipping snapshots.
  std::string read_text() {
    for (int i = 0; i < 1000; ++i) {
      bool binary = false;
      std::string m = read(&binary);
      if (!binary) return m;
    }
    return {};
  }
  void send(const std::string& text) {
    beast::get_lowest_layer(ws_).expires_after(5s);
    ws_.text(true);
    ws_.write(asio::buffer(text));
  }
  websocket::stream<beast::tcp_stream>& ws() { return ws_; }

 private:
  asio::io_context ioc_;
  websocket::stream<beast::tcp_stream> ws_;
};

template <typename Pred>
bool eventually(Pred pred) {
  for (int i = 0; i < 500; ++i) {
    if (pred()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return pred();
}

Snapshot small_snapshot(std::uint64_t frame) {
  Snapshot s;
  s.source = "test";
  s.latest_frame = frame;
  s.saliency = Plane8{4, 2, std::vector<std::uint8_t>(8, static_cast<std::uint8_t>(frame))};
  return s;
}

TEST(ViewerConfig, ValidatesEveryField) {
  ViewerConfig c;
  c.port = 70000;
  try {
    c.validate();
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "viewer.port");
  }
  c = {};
  c.address = "not-an-address";
  EXPECT_THROW(c.validate(), ConfigError);
  c = {};
  c.max_control_bytes = 10;
  EXPECT_THROW(c.validate(), ConfigError);
  c = {};
  c.max_clients = 0;
  EXPECT_THROW(c.validate(), ConfigError);
}

TEST(ParseListen, HostAndPort) {
  const ViewerConfig a = parse_listen("127.0.0.1:8080");
  EXPECT_EQ(a.address, "127.0.0.1");
  EXPECT_EQ(a.port, 8080);
  EXPECT_EQ(parse_listen("[::1]:0").address, "::1");
  EXPECT_EQ(parse_listen("localhost:9").address, "127.0.0.1");
  EXPECT_THROW(parse_listen("127.0.0.1"), ConfigError);
  EXPECT_THROW(parse_listen("127.0.0.1:http"), ConfigError);
  EXPECT_THROW(parse_listen("127.0.0.1:99999"), ConfigError);
  EXPECT_THROW(parse_listen(":80"), ConfigError);
}

TEST(ParseControl, AcceptsTheDocumentedMessages) {
  std::string error;
  auto c = parse_control(R"({"id":7,"type":"set","heuristics":false,"threshold":0.45})", &error);
  ASSERT_TRUE(c) << error;
  EXPECT_EQ(c->id, 7u);
  EXPECT_EQ(c->kind, Control::Kind::set);
  EXPECT_EQ(c->heuristics, false);
  EXPECT_DOUBLE_EQ(*c->threshold, 0.45);
  EXPECT_FALSE(c->planner);
  EXPECT_EQ(parse_control(R"({"id":1,"type":"step"})", &error)->kind, Control::Kind::step);
}

TEST(ParseControl, NamesWhatIsWrong) {
  std::string error;
  EXPECT_FALSE(parse_control("[1,2]", &error));
  EXPECT_EQ(error, "not a JSON object");
  EXPECT_FALSE(parse_control(R"({"type":"pause"})", &error));
  EXPECT_NE(error.find("'id'"), std::string::npos);
  EXPECT_FALSE(parse_control(R"({"id":1,"type":"jump"})", &error));
  EXPECT_NE(error.find("unknown type 'jump'"), std::string::npos);
  EXPECT_FALSE(parse_control(R"({"id":1,"type":"set","threshold":"high"})", &error));
  EXPECT_NE(error.find("'threshold' must be a number"), std::string::npos);
  EXPECT_FALSE(parse_control(R"({"id":1,"type":"set","colour":1})", &error));
  EXPECT_NE(error.find("unknown field 'colour'"), std::string::npos);
  EXPECT_FALSE(parse_control(R"({"id":1,"type":"pause","threshold":1})", &error));
}

TEST(ViewerServer, ServesThePageAndNothingElse) {
  ViewerServer server(ephemeral());
  ASSERT_GT(server.port(), 0);
  const Reply index = request(server.port(), http::verb::get, "/");
  EXPECT_EQ(index.status, 200u);
  EXPECT_EQ(index.content_type, "text/html; charset=utf-8");
  EXPECT_NE(index.body.find("app.js"), std::string::npos);
  const Reply js = request(server.port(), http::verb::get, "/app.js");
  EXPECT_EQ(js.status, 200u);
  EXPECT_EQ(js.content_type, "text/javascript; charset=utf-8");
  EXPECT_EQ(request(server.port(), http::verb::get, "/style.css").status, 200u);
  for (const char* bad : {"/etc/passwd", "/../CMakeLists.txt", "/index.html/..", "/web/app.js",
                          "/%2e%2e/secret", "//app.js", "/app.js/"}) {
    EXPECT_EQ(request(server.port(), http::verb::get, bad).status, 404u) << bad;
  }
  EXPECT_EQ(request(server.port(), http::verb::post, "/").status, 405u);
  EXPECT_EQ(request(server.port(), http::verb::get, "/", "a body").status, 413u);
  EXPECT_EQ(request(server.port(), http::verb::get, "/ws").status, 400u);  // not an upgrade
  // A page reached through another host name (DNS rebinding) is refused.
  EXPECT_EQ(request(server.port(), http::verb::get, "/", {}, "evil.example:80").status, 403u);
  const ViewerStats st = server.stats();
  EXPECT_EQ(st.not_found, 7u);
}

TEST(ViewerServer, HeadersBeyondTheLimitAreRefused) {
  ViewerServer server(ephemeral());
  asio::io_context ioc;
  beast::tcp_stream stream(ioc);
  stream.expires_after(5s);
  stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"),
                               static_cast<unsigned short>(server.port())));
  http::request<http::empty_body> req(http::verb::get, "/", 11);
  req.set(http::field::host, "127.0.0.1:" + std::to_string(server.port()));
  req.set("X-Padding", std::string(20000, 'a'));
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(stream, buffer, res);
  EXPECT_EQ(res.result_int(), 431u);
}

TEST(ViewerServer, SendsTheLatestSnapshotToAPage) {
  ViewerServer server(ephemeral());
  Page page(server.port());
  ASSERT_TRUE(eventually([&] { return server.stats().clients == 1; }));
  server.publish(small_snapshot(5));
  bool binary = false;
  const std::string m = page.read(&binary);
  EXPECT_TRUE(binary);
  const auto s =
      decode_snapshot(std::span(reinterpret_cast<const std::uint8_t*>(m.data()), m.size()));
  ASSERT_TRUE(s);
  EXPECT_EQ(s->sequence, 1u);
  EXPECT_EQ(s->latest_frame, 5u);
  EXPECT_EQ(s->saliency.data, std::vector<std::uint8_t>(8, 5));
}

TEST(ViewerServer, LatestWinsAndEveryPublishIsAccountedFor) {
  ViewerServer server(ephemeral());
  Page page(server.port());
  ASSERT_TRUE(eventually([&] { return server.stats().clients == 1; }));
  constexpr int kPublishes = 2000;
  for (int i = 1; i <= kPublishes; ++i)
    server.publish(small_snapshot(static_cast<std::uint64_t>(i)));
  // The page ends up with the last one, whatever was skipped on the way.
  std::uint64_t last = 0;
  for (int i = 0; i < kPublishes && last != kPublishes; ++i) {
    const std::string m = page.read();
    last = decode_snapshot(std::span(reinterpret_cast<const std::uint8_t*>(m.data()), m.size()))
               ->sequence;
  }
  EXPECT_EQ(last, static_cast<std::uint64_t>(kPublishes));
  // Once the server is idle, every publish was either dropped before encoding or encoded, and
  // every encoded one either written to the page or replaced while the page was busy.
  ASSERT_TRUE(eventually([&] {
    const ViewerStats st = server.stats();
    return st.encoded + st.dropped_unsent == kPublishes &&
           st.sent + st.dropped_slow_page == st.encoded;
  }));
  EXPECT_EQ(server.stats().published, static_cast<std::uint64_t>(kPublishes));
}

TEST(ViewerServer, ASlowPageNeverBlocksPublishAndIsCountedAsDropping) {
  ViewerServer server(ephemeral());
  Page page(server.port());  // never reads
  ASSERT_TRUE(eventually([&] { return server.stats().clients == 1; }));
  Snapshot big = small_snapshot(1);
  big.saliency = Plane8{2000, 1000, std::vector<std::uint8_t>(2000 * 1000, 1)};  // 2 MB
  std::vector<double> ms;
  for (int i = 0; i < 60; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    server.publish(big);  // the copy of 2 MB is made here, by the caller
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    std::this_thread::sleep_for(2ms);
  }
  // 120 MB cannot all sit in loopback buffers: most are dropped for this page.
  ASSERT_TRUE(eventually([&] { return server.stats().dropped_slow_page > 0; }));
  ASSERT_TRUE(eventually([&] {
    const ViewerStats st = server.stats();
    return st.encoded + st.dropped_unsent == 60;
  }));
  EXPECT_LT(server.stats().sent, 60u);
  // Reaching here proves publish never waited for the page (it never reads). Its typical cost
  // is the caller's 2 MB copy: the median is far below a frame period (preemption on a busy
  // machine can stretch single calls, so no bound on the worst one).
  std::nth_element(ms.begin(), ms.begin() + 30, ms.end());
  EXPECT_LT(ms[30], 20.0);
}

TEST(ViewerServer, ControlsAreQueuedAndAcknowledged) {
  ViewerServer server(ephemeral());
  Page page(server.port());
  page.send(R"({"id":3,"type":"set","threshold":0.5})");
  std::optional<Control> c;
  ASSERT_TRUE(eventually([&] { return (c = server.poll_control()).has_value(); }));
  EXPECT_EQ(c->id, 3u);
  EXPECT_DOUBLE_EQ(*c->threshold, 0.5);
  EXPECT_FALSE(server.poll_control());
  server.acknowledge(3, true, 17, "in effect from frame 17");
  EXPECT_EQ(page.read_text(),
            R"({"ack":3,"frame":17,"message":"in effect from frame 17","ok":true})");
}

TEST(ViewerServer, MalformedControlsAreRefusedWithTheReason) {
  ViewerServer server(ephemeral());
  Page page(server.port());
  page.send(R"({"id":4,"type":"set","threshold":"x"})");
  EXPECT_EQ(page.read_text(), R"({"ack":4,"message":"'threshold' must be a number","ok":false})");
  EXPECT_FALSE(server.poll_control());
  EXPECT_EQ(server.stats().refused, 1u);
}

TEST(ViewerServer, OversizedMessagesCloseTheSocket) {
  ViewerConfig config = ephemeral();
  config.max_control_bytes = 256;
  ViewerServer server(config);
  Page page(server.port());
  page.send(R"({"id":1,"type":"set","attention":")" + std::string(1000, 'a') + R"("})");
  beast::error_code ec;
  beast::flat_buffer b;
  beast::get_lowest_layer(page.ws()).expires_after(5s);
  page.ws().read(b, ec);
  EXPECT_TRUE(ec == websocket::error::closed || ec == asio::error::eof ||
              ec == asio::error::connection_reset)
      << ec.message();
  EXPECT_FALSE(server.poll_control());
  ASSERT_TRUE(eventually([&] { return server.stats().refused == 1; }));
  EXPECT_TRUE(eventually([&] { return server.stats().clients == 0; }));
}

TEST(ViewerServer, CrossOriginPagesAreRefused) {
  ViewerServer server(ephemeral());
  EXPECT_THROW(Page(server.port(), "http://evil.example"), boost::system::system_error);
  // The page's own origin is fine.
  Page ok(server.port(), "http://127.0.0.1:" + std::to_string(server.port()));
  EXPECT_TRUE(eventually([&] { return server.stats().clients == 1; }));
}

TEST(ViewerServer, BindsLoopbackByDefaultAndReportsAnUnbindableAddress) {
  EXPECT_EQ(ViewerConfig{}.address, "127.0.0.1");
  ViewerServer a(ephemeral());
  ViewerConfig same = ephemeral();
  same.port = a.port();
  try {
    ViewerServer b(same);
    FAIL() << "bound twice";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot listen on 127.0.0.1:" + std::to_string(a.port())),
              std::string::npos);
  }
}

}  // namespace
}  // namespace fovea::viewer
