#pragma once
// A TCP connection of the runtime: reads into a protocol::StreamDecoder, writes from a queue of
// framed messages. Lives on one Asio I/O thread; every member function must be called from it
// (post to the connection's executor otherwise). Queue policy (how much to hold, what to drop)
// belongs to the owner, which inspects the queue before sending.

#include <utility>  // first: Boost.Asio 1.74's awaitable.hpp uses std::exchange without it

#include <boost/asio.hpp>

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "fovea/protocol/codec.hpp"

namespace fovea::runtime {
// The runtime's one Asio flavour is Boost.Asio, the one Beast (viewer, foxglove) needs too.
namespace asio = boost::asio;
}  // namespace fovea::runtime

namespace fovea::runtime::detail {

using Clock = std::chrono::steady_clock;
using Bytes = std::vector<std::uint8_t>;

inline double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

inline std::uint64_t steady_ns(Clock::time_point t = Clock::now()) {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count());
}

inline std::shared_ptr<const Bytes> encode_shared(const protocol::Message& message) {
  auto bytes = std::make_shared<Bytes>();
  std::string why;
  if (!protocol::encode(message, *bytes, {}, &why)) return nullptr;
  return bytes;
}

/// One message to write: `head` and optionally a shared range-frame tail after it.
struct Outgoing {
  std::shared_ptr<const Bytes> head;
  std::array<std::uint8_t, protocol::kRangeFramePrefixBytes> prefix{};  ///< when tail is set
  std::shared_ptr<const protocol::SharedRangeFrame> tail;
  bool droppable = false;     ///< the owner may drop it while queued (latest wins)
  std::uint64_t tag = 0;      ///< owner's bookkeeping (e.g. a frame number)
  Clock::time_point ready{};  ///< when the data became ready (network-interface timing)
  std::function<void(const Outgoing&)> on_written;  ///< after the last byte was written
  std::size_t size() const {
    return (head ? head->size() : 0) + (tail ? prefix.size() + tail->tail.size() : 0);
  }
};

class Connection : public std::enable_shared_from_this<Connection> {
 public:
  struct Handlers {
    std::function<void(protocol::Message&&)> on_message;
    /// A rejected message (decode error); `fatal` when the connection is being closed for it.
    std::function<void(const protocol::DecodeError&, bool fatal)> on_decode_error;
    std::function<void(const std::string& why)> on_close;
  };

  explicit Connection(asio::ip::tcp::socket socket) : socket_(std::move(socket)) {
    boost::system::error_code ec;
    socket_.set_option(asio::ip::tcp::no_delay(true), ec);
    const auto remote = socket_.remote_endpoint(ec);
    peer_ =
        ec ? std::string("?") : remote.address().to_string() + ":" + std::to_string(remote.port());
  }

  void start(Handlers handlers, std::size_t stall_after_bytes = 0) {
    handlers_ = std::move(handlers);
    stall_after_bytes_ = stall_after_bytes;
    read();
  }

  /// Queues a message (dropped silently once closing).
  void send(Outgoing out) {
    if (closed_ || closing_) return;
    queued_bytes_ += out.size();
    if (out.droppable) ++queued_droppable_;
    queue_.push_back(std::move(out));
    if (!writing_) write_next();
  }
  void send(std::shared_ptr<const Bytes> bytes) {
    if (!bytes) return;
    Outgoing out;
    out.head = std::move(bytes);
    send(std::move(out));
  }

  /// Bytes / droppable messages waiting (the one being written excluded).
  std::size_t queued_bytes() const noexcept { return queued_bytes_; }
  std::size_t queued_droppable() const noexcept { return queued_droppable_; }
  std::size_t queued() const noexcept { return queue_.size(); }

  /// Removes the oldest queued droppable message; returns it (head null when none).
  Outgoing drop_oldest_droppable() {
    for (auto it = queue_.begin(); it != queue_.end(); ++it) {
      if (it->droppable) {
        Outgoing out = std::move(*it);
        queue_.erase(it);
        queued_bytes_ -= out.size();
        --queued_droppable_;
        return out;
      }
    }
    return {};
  }

  /// Queued droppable messages at close (for the owner's accounting).
  std::vector<std::uint64_t> droppable_tags() const {
    std::vector<std::uint64_t> tags;
    for (const auto& o : queue_) {
      if (o.droppable) tags.push_back(o.tag);
    }
    if (writing_ && in_flight_.droppable) tags.push_back(in_flight_.tag);
    return tags;
  }

  /// Writes what is queued, then closes.
  void close_after_flush(const std::string& why) {
    if (closed_) return;
    closing_ = true;
    close_reason_ = why;
    if (!writing_) close(why);
  }

  void close(const std::string& why) {
    if (closed_) return;
    closed_ = true;
    boost::system::error_code ec;
    socket_.shutdown(asio::ip::tcp::socket::shutdown_both, ec);
    socket_.close(ec);
    if (handlers_.on_close) {
      auto handler = std::move(handlers_.on_close);
      handlers_.on_close = nullptr;
      handler(why);
    }
  }

  bool closed() const noexcept { return closed_; }
  const std::string& peer() const noexcept { return peer_; }
  asio::ip::tcp::socket& socket() noexcept { return socket_; }

 private:
  void read() {
    if (closed_) return;
    if (stall_after_bytes_ > 0 && bytes_read_ >= stall_after_bytes_) return;  // a stalled peer
    socket_.async_read_some(
        asio::buffer(read_buffer_),
        [self = shared_from_this()](boost::system::error_code ec, std::size_t n) { self->on_read(ec, n); });
  }

  void on_read(boost::system::error_code ec, std::size_t n) {
    if (closed_) return;
    if (ec) {
      close(ec == asio::error::eof ? "peer closed the connection" : "read: " + ec.message());
      return;
    }
    bytes_read_ += n;
    decoder_.feed(std::span<const std::uint8_t>(read_buffer_.data(), n));
    for (;;) {
      auto event = decoder_.next();
      using Kind = protocol::StreamDecoder::Event::Kind;
      if (event.kind == Kind::need_more) break;
      if (event.kind == Kind::message) {
        if (handlers_.on_message) handlers_.on_message(std::move(*event.message));
        if (closed_) return;
        continue;
      }
      const bool fatal = event.kind == Kind::fatal;
      if (handlers_.on_decode_error) handlers_.on_decode_error(event.error, fatal);
      if (fatal) {
        close("protocol error: " + event.error.reason);
        return;
      }
    }
    read();
  }

  void write_next() {
    if (closed_) return;
    if (queue_.empty()) {
      writing_ = false;
      if (closing_) close(close_reason_);
      return;
    }
    writing_ = true;
    in_flight_ = std::move(queue_.front());
    queue_.pop_front();
    queued_bytes_ -= in_flight_.size();
    if (in_flight_.droppable) --queued_droppable_;
    // The buffer sequence must outlive the operation: it lives in the member buffers_.
    std::size_t count = 0;
    if (in_flight_.head) buffers_[count++] = asio::buffer(*in_flight_.head);
    if (in_flight_.tail) {
      buffers_[count++] = asio::buffer(in_flight_.prefix);
      buffers_[count++] = asio::buffer(in_flight_.tail->tail);
    }
    asio::async_write(
        socket_, std::span<const asio::const_buffer>(buffers_.data(), count),
        [self = shared_from_this()](boost::system::error_code ec, std::size_t) { self->on_written(ec); });
  }

  void on_written(boost::system::error_code ec) {
    if (closed_) return;
    if (ec) {
      close("write: " + ec.message());
      return;
    }
    if (in_flight_.on_written) in_flight_.on_written(in_flight_);
    in_flight_ = Outgoing{};
    write_next();
  }

  asio::ip::tcp::socket socket_;
  std::string peer_;
  Handlers handlers_;
  protocol::StreamDecoder decoder_;
  std::array<std::uint8_t, 1 << 16> read_buffer_{};
  std::size_t bytes_read_ = 0;
  std::size_t stall_after_bytes_ = 0;
  std::deque<Outgoing> queue_;
  Outgoing in_flight_;
  std::array<asio::const_buffer, 3> buffers_{};
  std::size_t queued_bytes_ = 0;
  std::size_t queued_droppable_ = 0;
  bool writing_ = false;
  bool closing_ = false;
  bool closed_ = false;
  std::string close_reason_;
};

}  // namespace fovea::runtime::detail
