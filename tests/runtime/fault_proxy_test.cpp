// The fault proxy itself (tests/runtime/fault_proxy.hpp): what the fault tests conclude about
// the node holds only if the proxy does exactly the fault asked for and nothing more.

#include <poll.h>

#include <gtest/gtest.h>

#include <utility>  // first: Boost.Asio 1.74's awaitable.hpp uses std::exchange without it

#include <boost/asio.hpp>

#include <chrono>
#include <cstdint>
#include <exception>
#include <string>
#include <thread>
#include <vector>

#include "fault_proxy.hpp"
#include "harness.hpp"

namespace fovea::runtime::test {
namespace {

using namespace std::chrono_literals;

// A framed sample batch of `n` samples (about 40 bytes each on the wire).
std::vector<std::uint8_t> batch(std::uint64_t frame, std::uint16_t line, int n) {
  protocol::SampleBatch b;
  b.frame = frame;
  b.samples.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    Sample& s = b.samples[static_cast<std::size_t>(i)];
    s.frame = static_cast<std::uint32_t>(frame);
    s.line = line;
    s.index = static_cast<std::uint16_t>(i);
    s.range_m = 3.0f;
    s.valid = true;
  }
  return protocol::encode(protocol::Message{std::move(b)});
}

// A cut must deliver everything forwarded before it, also to a peer that is behind in reading
// and writes after the cut (the node sends plans): shutting the proxy's sockets for reading
// made the kernel answer that write with a reset, which threw away what the proxy had queued
// for the peer (the node lost a frame before the cut, under TSan, in CI).
TEST(FaultProxy, ACutDeliversWhatWasForwardedToASlowPeerThatWritesAfterIt) {
  constexpr int kBefore = 40;  // messages forwarded whole; message kBefore is cut
  std::vector<std::vector<std::uint8_t>> messages;
  for (int i = 0; i <= kBefore + 5; ++i)
    messages.push_back(batch(1, static_cast<std::uint16_t>(i), 800));
  std::size_t expected = messages[kBefore].size() / 2;
  for (int i = 0; i < kBefore; ++i) expected += messages[static_cast<std::size_t>(i)].size();

  // The server: everything it sends is read by the proxy (after the cut, read and discarded),
  // then it waits for the proxy to close its side.
  RawListener server;
  std::string server_error;
  std::thread serving([&] {
    if (!server.accept()) return;
    try {
      for (const auto& m : messages) server.peer.send(m);
    } catch (const std::exception& e) {
      server_error = e.what();
    }
    server.peer.read_until_closed();
  });

  FaultProxy proxy(server.port(),
                   [](std::uint64_t index, const std::optional<protocol::Message>&, auto) {
                     FaultAction a;
                     if (index == kBefore) a.kind = FaultAction::Kind::cut;
                     return a;
                   });
  asio::io_context io;
  asio::ip::tcp::socket peer(io);
  peer.open(asio::ip::tcp::v4());
  peer.set_option(asio::socket_base::receive_buffer_size(8192));  // a reader that lags
  peer.connect({asio::ip::make_address("127.0.0.1"), proxy.port()});

  std::size_t received = 0;
  bool wrote_after_cut = false;
  std::vector<std::uint8_t> chunk(2048);
  boost::system::error_code ec, write_ec;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < deadline) {
    if (!wrote_after_cut && proxy.cuts == 1) {
      const std::uint8_t plan[16] = {};  // what the node would send back (not framed: ignored)
      asio::write(peer, asio::buffer(plan), write_ec);
      wrote_after_cut = true;
    }
    pollfd p{peer.native_handle(), POLLIN, 0};
    if (::poll(&p, 1, 1000) <= 0) continue;  // bounded: the deadline ends the loop
    const std::size_t n = peer.read_some(asio::buffer(chunk), ec);
    if (ec) break;  // end of stream (or a reset: the bug)
    received += n;
    std::this_thread::sleep_for(200us);  // slower than the server writes
  }
  proxy.stop();
  peer.close();
  serving.join();

  EXPECT_EQ(server_error, "");
  EXPECT_TRUE(wrote_after_cut);
  EXPECT_FALSE(write_ec) << write_ec.message();
  EXPECT_EQ(ec, asio::error::eof) << ec.message();
  EXPECT_EQ(received, expected) << "bytes the peer got before the end of the stream";
}

}  // namespace
}  // namespace fovea::runtime::test
