#pragma once
// A fault-injecting TCP proxy for the runtime tests: it sits between a server (the
// sensor, or the node's client port) and the peer that connects to it (the node, or a robot
// client), on loopback, and tampers with the messages the server sends, one framed message at a
// time: corrupts, truncates, drops, duplicates, reorders (swaps with the next) or rewrites them
// (a test-given function decodes, edits and re-encodes, e.g. a NaN pose or a timestamp that
// jumps), delays them, cuts the connection in the middle of one, or stalls (stops reading the
// server for a while). What the peer sends back is relayed untouched, or judged by a second
// rule in the same way (plans on their way to the sensor, say).
//
// Each accepted connection opens its own connection to the server (so a peer that reconnects
// after a cut gets a fresh upstream session) and is served by two threads with blocking
// sockets; the threads are unblocked by shutting the sockets down. Every wait is bounded.
// A direction that ends (its source closed, or a cut) only half-closes: its receiver gets a FIN
// after everything forwarded, and whatever still arrives is read and discarded. Shutting a
// socket for reading instead would make the kernel answer the peer's next write with a reset,
// which throws away what the proxy had sent but the peer had not yet read (a slow reader lost
// the frame before a cut).
// The rule is called on the server-to-peer thread of each connection, in message order, with
// the message's index over the proxy's whole life; counters are atomics, readable any time.
// Thread safety: construct, port(), the counters and stop() from the test thread.

#include <sys/socket.h>

#include <utility>  // first: Boost.Asio 1.74's awaitable.hpp uses std::exchange without it

#include <boost/asio.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <list>
#include <mutex>
#include <optional>
#include <span>
#include <thread>
#include <vector>

#include "fovea/protocol/codec.hpp"

namespace fovea::runtime::test {

namespace asio = boost::asio;

/// What the proxy does with one message from the server.
struct FaultAction {
  enum class Kind {
    pass,       ///< forward unchanged
    drop,       ///< forward nothing
    corrupt,    ///< flip one payload byte (the payload CRC no longer matches)
    truncate,   ///< forward only the first half of the message
    duplicate,  ///< forward it twice
    swap,       ///< hold it and forward it after the next message (reordering)
    rewrite,    ///< forward `bytes` instead (a re-encoded, edited message)
    cut,        ///< forward the first half, then close both connections (mid-message)
  };
  Kind kind = Kind::pass;
  std::vector<std::uint8_t> bytes;     ///< for rewrite
  std::chrono::milliseconds delay{0};  ///< wait before forwarding (holds back what follows)
  std::chrono::milliseconds stall{0};  ///< then read nothing from the server for this long
};

/// index: the message's number (0-based, over every connection); message: decoded (nullopt if
/// it does not decode, which a conforming server never sends); bytes: the framed message.
using FaultRule =
    std::function<FaultAction(std::uint64_t index, const std::optional<protocol::Message>& message,
                              std::span<const std::uint8_t> bytes)>;

/// The message re-encoded, for FaultAction::rewrite (the encoder does not validate values, so a
/// NaN or a timestamp out of order goes on the wire as the test wants it).
inline FaultAction rewrite(const protocol::Message& message) {
  FaultAction a;
  a.kind = FaultAction::Kind::rewrite;
  a.bytes = protocol::encode(message);
  return a;
}

class FaultProxy {
 public:
  /// `rule` judges what the server sends; `upstream_rule`, when given, what the peer sends
  /// (otherwise that direction is relayed untouched). Both see one shared message index.
  FaultProxy(std::uint16_t server_port, FaultRule rule, FaultRule upstream_rule = nullptr)
      : server_port_(server_port),
        rule_(std::move(rule)),
        upstream_rule_(std::move(upstream_rule)) {
    acceptor_.open(asio::ip::tcp::v4());
    acceptor_.bind({asio::ip::make_address("127.0.0.1"), 0});
    acceptor_.listen();
    port_ = acceptor_.local_endpoint().port();
    accept_thread_ = std::thread([this] { accept_loop(); });
  }
  ~FaultProxy() { stop(); }
  FaultProxy(const FaultProxy&) = delete;
  FaultProxy& operator=(const FaultProxy&) = delete;

  std::uint16_t port() const noexcept { return port_; }

  /// Closes every connection and joins the threads. Idempotent.
  void stop() {
    if (stopping_.exchange(true)) return;
    ::shutdown(acceptor_.native_handle(), SHUT_RDWR);
    if (accept_thread_.joinable()) accept_thread_.join();
    std::list<Session> sessions;
    {
      std::lock_guard lock(mutex_);
      sessions.swap(sessions_);
    }
    for (Session& s : sessions) s.shutdown();
    for (Session& s : sessions) s.join();
    boost::system::error_code ec;
    acceptor_.close(ec);
  }

  // What the proxy did (both directions together).
  std::atomic<std::uint64_t> messages{0};  ///< complete messages read and judged
  std::atomic<std::uint64_t> dropped{0}, corrupted{0}, truncated{0}, duplicated{0}, swapped{0},
      rewritten{0}, cuts{0}, delayed{0}, stalls{0};
  std::atomic<std::uint64_t> connections{0};  ///< peers accepted

 private:
  // Blocking socket operations do not run the io_context, so every socket shares accept_io_.
  struct Session {
    explicit Session(asio::io_context& io) : peer(io), server(io) {}
    asio::ip::tcp::socket peer, server;
    std::thread down, up;
    std::atomic<bool> cut{false};  ///< a cut: neither direction forwards any more
    void shutdown() {
      ::shutdown(peer.native_handle(), SHUT_RDWR);
      ::shutdown(server.native_handle(), SHUT_RDWR);
    }
    void join() {
      if (down.joinable()) down.join();
      if (up.joinable()) up.join();
    }
  };

  void accept_loop() {
    while (!stopping_) {
      asio::ip::tcp::socket peer(accept_io_);
      boost::system::error_code ec;
      acceptor_.accept(peer, ec);
      if (ec || stopping_) return;
      std::lock_guard lock(mutex_);
      Session& s = sessions_.emplace_back(accept_io_);
      s.peer = std::move(peer);
      s.server.connect({asio::ip::make_address("127.0.0.1"), server_port_}, ec);
      if (ec) {
        s.shutdown();
        continue;
      }
      s.peer.set_option(asio::ip::tcp::no_delay(true), ec);
      s.server.set_option(asio::ip::tcp::no_delay(true), ec);
      ++connections;
      s.down = std::thread([this, &s] { pump(s, s.server, s.peer, rule_); });
      if (upstream_rule_) {
        s.up = std::thread([this, &s] { pump(s, s.peer, s.server, upstream_rule_); });
      } else {
        s.up = std::thread([&s] { relay(s, s.peer, s.server); });
      }
    }
  }

  static void relay(Session& s, asio::ip::tcp::socket& from, asio::ip::tcp::socket& to) {
    std::vector<std::uint8_t> buffer(1 << 16);
    boost::system::error_code ec;
    bool forwarding = true;
    for (;;) {
      const std::size_t n = from.read_some(asio::buffer(buffer), ec);
      if (ec) break;
      if (!forwarding || s.cut) continue;  // read and discarded: see the header
      asio::write(to, asio::buffer(buffer.data(), n), ec);
      if (ec) forwarding = false;
    }
    ::shutdown(to.native_handle(), SHUT_WR);
  }

  // Splits one direction's stream into framed messages (the sender is conforming: its headers
  // are trusted for their length) and applies the rule to each.
  void pump(Session& s, asio::ip::tcp::socket& from, asio::ip::tcp::socket& to,
            const FaultRule& rule) {
    std::vector<std::uint8_t> pending, chunk(1 << 16);
    std::optional<std::vector<std::uint8_t>> held;  // a message swapped behind the next one
    boost::system::error_code ec;
    bool open = true;  // still forwarding (not cut, and `to` takes what is written)
    auto send = [&](std::span<const std::uint8_t> bytes) {
      boost::system::error_code write_ec;
      if (open) asio::write(to, asio::buffer(bytes.data(), bytes.size()), write_ec);
      if (write_ec) open = false;
    };
    while (!stopping_) {
      const std::size_t n = from.read_some(asio::buffer(chunk), ec);
      if (ec) break;
      if (s.cut) open = false;  // cut in the other direction
      if (!open) continue;      // read and discarded: see the header
      pending.insert(pending.end(), chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(n));
      std::size_t at = 0;
      while (open && pending.size() - at >= protocol::kHeaderBytes) {
        const std::uint32_t length = static_cast<std::uint32_t>(pending[at + 8]) |
                                     static_cast<std::uint32_t>(pending[at + 9]) << 8 |
                                     static_cast<std::uint32_t>(pending[at + 10]) << 16 |
                                     static_cast<std::uint32_t>(pending[at + 11]) << 24;
        const std::size_t size = protocol::kHeaderBytes + length;
        if (pending.size() - at < size) break;
        const std::span<const std::uint8_t> bytes(pending.data() + at, size);
        at += size;
        const std::uint64_t index = messages++;
        const protocol::DecodeResult decoded = protocol::decode(bytes);
        const FaultAction action = rule(index, decoded.message, bytes);
        if (action.delay.count() > 0) {
          ++delayed;
          std::this_thread::sleep_for(action.delay);
        }
        std::vector<std::uint8_t> out(bytes.begin(), bytes.end());
        using K = FaultAction::Kind;
        switch (action.kind) {
          case K::pass:
            break;
          case K::drop:
            ++dropped;
            out.clear();
            break;
          case K::corrupt:
            ++corrupted;
            if (out.size() > protocol::kHeaderBytes) out[out.size() / 2 + 10] ^= 0x5a;
            break;
          case K::truncate:
            ++truncated;
            out.resize(out.size() / 2);
            break;
          case K::duplicate:
            ++duplicated;
            out.insert(out.end(), bytes.begin(), bytes.end());
            break;
          case K::swap:
            ++swapped;
            if (!held) {
              held = std::move(out);
              out.clear();
            }
            break;
          case K::rewrite:
            ++rewritten;
            out = action.bytes;
            break;
          case K::cut:
            ++cuts;
            out.resize(out.size() / 2);
            send(out);
            open = false;
            s.cut = true;
            // Both ends get a FIN after what was forwarded, at once: the receiver here, and
            // this direction's source (the other direction's receiver).
            ::shutdown(to.native_handle(), SHUT_WR);
            ::shutdown(from.native_handle(), SHUT_WR);
            break;
        }
        if (!open) break;
        send(out);
        if (held && action.kind != K::swap) {
          send(*held);
          held.reset();
        }
        if (action.stall.count() > 0) {
          ++stalls;
          std::this_thread::sleep_for(action.stall);
        }
      }
      pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(at));
    }
    ::shutdown(to.native_handle(), SHUT_WR);
  }

  std::uint16_t server_port_;
  FaultRule rule_, upstream_rule_;
  asio::io_context accept_io_;
  asio::ip::tcp::acceptor acceptor_{accept_io_};
  std::uint16_t port_ = 0;
  std::atomic<bool> stopping_{false};
  std::thread accept_thread_;
  std::mutex mutex_;
  std::list<Session> sessions_;
};

}  // namespace fovea::runtime::test
