#pragma once
// A WebSocket server's plumbing on Boost.Beast, shared by the viewer and the Foxglove server:
// the Listener (bound acceptor and the one I/O thread that runs every handler, so a server's
// sessions need no locks among themselves), WebSocketSession (the handshake with an optional
// subprotocol, the read loop, one write at a time from the owner's queue, close) and the
// SessionList of those open. What to queue and what to drop when a client reads slowly is the
// owner's: it answers next_message().

#include <utility>  // first: Boost.Asio 1.74's awaitable.hpp uses std::exchange without it

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

namespace fovea::net {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

/// A request read up to its headers (8 KiB at most, no body), as the servers accept them.
using RequestParser = http::request_parser<http::empty_body>;
/// Starts reading one request on `stream` into a fresh `parser` (30 s to arrive).
template <class Handler>
void async_read_request(beast::tcp_stream& stream, beast::flat_buffer& buffer,
                        std::optional<RequestParser>& parser, Handler&& handler) {
  parser.emplace();
  parser->header_limit(8 * 1024);
  parser->body_limit(0);
  stream.expires_after(std::chrono::seconds(30));
  http::async_read(stream, buffer, *parser, std::forward<Handler>(handler));
}

class Listener {
 public:
  /// Binds address:port (std::runtime_error "<what>: cannot listen on ...").
  Listener(const std::string& what, const std::string& address, int port);
  ~Listener();  ///< stop()
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;

  int port() const noexcept { return port_; }
  asio::io_context& io() noexcept { return io_; }
  /// Starts the I/O thread, accepting: `on_accept` runs on it with every new connection.
  void start(std::function<void(tcp::socket)> on_accept);
  /// start() with a new `HttpSession(server, socket)` started for every connection.
  template <class HttpSession, class Server>
  void serve(Server& server) {
    start([&server](tcp::socket socket) {
      std::make_shared<HttpSession>(server, std::move(socket))->start();
    });
  }
  /// On the I/O thread: closes the acceptor, runs `before_stop` (to close the sessions), stops;
  /// then joins. Idempotent.
  void stop(std::function<void()> before_stop = {});

 private:
  void accept();

  asio::io_context io_{1};
  tcp::acceptor acceptor_{io_};
  int port_ = 0;
  std::function<void(tcp::socket)> on_accept_;
  std::thread thread_;
};

class WebSocketSession : public std::enable_shared_from_this<WebSocketSession> {
 public:
  struct Options {
    std::size_t max_message_bytes = 64 * 1024;  ///< a longer incoming message closes the session
    std::string subprotocol;  ///< answered in Sec-WebSocket-Protocol ("": none)
    std::string server;       ///< the handshake response's Server header ("": Beast's)
  };

  explicit WebSocketSession(tcp::socket socket) : ws_(std::move(socket)) {}
  virtual ~WebSocketSession() = default;
  WebSocketSession(const WebSocketSession&) = delete;
  WebSocketSession& operator=(const WebSocketSession&) = delete;

  /// Completes the handshake of `request` (an upgrade the owner accepted), then reads.
  void start(http::request<http::empty_body> request, const Options& options);
  bool is_open() const noexcept { return open_; }  ///< the handshake completed
  void close();

 protected:
  /// One message to write; the buffers must stay valid until on_written() (or the close).
  struct Message {
    bool text = false;
    std::vector<asio::const_buffer> buffers;
  };

  /// After the handshake, before the first read.
  virtual void on_open() {}
  virtual void on_message(bool text, std::span<const std::uint8_t> bytes) = 0;
  /// An incoming message over max_message_bytes (the session closes after).
  virtual void on_too_big() {}
  /// The next message to write, taken off the owner's queue; nullopt when it is empty.
  virtual std::optional<Message> next_message() = 0;
  /// The message last taken by next_message() is written.
  virtual void on_written() {}
  /// Writes the next queued message unless one is being written; call after queueing.
  void write_next();

 private:
  void read();

  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  bool open_ = false;
  bool writing_ = false;
};

/// The sessions a server has open, for the I/O thread only; held weakly, so that a session
/// whose connection ended goes away with its last handler.
template <class Session>
class SessionList {
 public:
  void add(const std::shared_ptr<Session>& session) { sessions_.push_back(session); }
  /// The sessions still alive.
  std::vector<std::shared_ptr<Session>> live() {
    std::erase_if(sessions_, [](const auto& w) { return w.expired(); });
    std::vector<std::shared_ptr<Session>> alive;
    for (const auto& w : sessions_) {
      if (auto s = w.lock()) alive.push_back(std::move(s));
    }
    return alive;
  }
  void close_all() {
    for (const auto& s : live()) s->close();
  }

 private:
  std::vector<std::weak_ptr<Session>> sessions_;
};

}  // namespace fovea::net
