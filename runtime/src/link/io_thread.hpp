#pragma once
// The runtime's I/O threads and listeners: an io_context on a thread of its own (the sensor
// server's, the node's receiver and client threads, the client's) and a bound TCP acceptor.

#include <utility>  // first: Boost.Asio 1.74's awaitable.hpp uses std::exchange without it

#include <boost/asio.hpp>

#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <string>
#include <thread>

#include "fovea/net/listen.hpp"
#include "link/connection.hpp"

namespace fovea::runtime::detail {

/// A thread running an io_context until stopped.
class IoThread {
 public:
  IoThread() : guard_(asio::make_work_guard(io_)) {}
  ~IoThread() { stop(); }
  /// Starts the thread; `first` (optional) runs on it before any handler (e.g. to set its
  /// scheduling).
  void start(std::function<void()> first = {}) {
    if (thread_.joinable()) return;
    thread_ = std::thread([this, first = std::move(first)] {
      if (first) first();
      io_.run();
    });
  }
  void stop() {
    guard_.reset();
    io_.stop();
    if (thread_.joinable()) thread_.join();
  }
  asio::io_context& io() noexcept { return io_; }
  /// Runs `f` on the thread; the future is ready once it has run.
  std::future<void> run(std::function<void()> f) {
    auto done = std::make_shared<std::promise<void>>();
    auto future = done->get_future();
    asio::post(io_, [f = std::move(f), done] {
      f();
      done->set_value();
    });
    return future;
  }

 private:
  asio::io_context io_;
  asio::executor_work_guard<asio::io_context::executor_type> guard_;
  std::thread thread_;
};

/// Binds a listening acceptor; throws std::runtime_error naming the endpoint on failure.
inline asio::ip::tcp::acceptor make_acceptor(asio::io_context& io, const std::string& host,
                                             std::uint16_t port, const std::string& what) {
  asio::ip::tcp::acceptor acceptor(io);
  net::listen(acceptor, host, port, what);
  return acceptor;
}

}  // namespace fovea::runtime::detail
