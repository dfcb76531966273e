// Security basics: every listener binds 127.0.0.1 unless told otherwise (checked in
// the kernel's socket table, not only in the config), every message has a size limit that
// closes the connection, a second controller is refused, and names that arrive from the network
// are data, never a format string. Loopback only, bounded waits.

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "harness.hpp"

namespace fovea::runtime::test {
namespace {

/// Local addresses (hex, as /proc/net/tcp writes them, e.g. "0100007F") of the sockets listening
/// on `port` (IPv4 and IPv6 tables).
std::vector<std::string> listening_addresses(std::uint16_t port) {
  std::vector<std::string> found;
  char want[8];
  std::snprintf(want, sizeof want, "%04X", static_cast<unsigned>(port));
  for (const char* table : {"/proc/net/tcp", "/proc/net/tcp6"}) {
    std::ifstream in(table);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      std::string slot, local, remote, state;
      fields >> slot >> local >> remote >> state;
      const auto colon = local.rfind(':');
      if (state == "0A" && colon != std::string::npos && local.substr(colon + 1) == want) {
        found.push_back(local.substr(0, colon));  // 0A: LISTEN
      }
    }
  }
  return found;
}

TEST(Security, ListenersBindLoopbackByDefault) {
  const SensorServerConfig sensor_defaults;
  const NodeConfig node_defaults;
  EXPECT_EQ(sensor_defaults.listen.host, "127.0.0.1");
  EXPECT_EQ(node_defaults.listen.host, "127.0.0.1");
  SensorServer sensor(scene_source(), sensor_config(4.0, 2));  // default listen address
  NodeConfig nc = node_config(sensor.port());
  nc.listen = node_defaults.listen;
  FoveationNode node(nc);
  for (const std::uint16_t port : {sensor.port(), node.port()}) {
    const auto addresses = listening_addresses(port);
    ASSERT_EQ(addresses.size(), 1u) << "port " << port;
    EXPECT_EQ(addresses[0], "0100007F") << "port " << port << " listens beyond loopback";
  }
}

TEST(Security, OversizedMessageClosesTheSensorConnection) {
  SensorServer sensor(scene_source(), sensor_config(4.0, 4));
  sensor.start();
  RawPeer peer(sensor.port());
  // A valid header announcing a 5 MiB controller_hello (the limit is 1 MiB): fatal.
  std::vector<std::uint8_t> header = protocol::encode(protocol::ControllerHello{"x"});
  header.resize(protocol::kHeaderBytes);
  const std::uint32_t length = 5u << 20;
  for (int i = 0; i < 4; ++i) header[8 + i] = static_cast<std::uint8_t>(length >> (8 * i));
  const std::span<const std::uint8_t> first16(header.data(), 16);
  const std::uint32_t crc = protocol::crc32(first16);
  for (int i = 0; i < 4; ++i) header[16 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  peer.send(header);
  const boost::system::error_code ended = peer.read_until_closed();
  EXPECT_NE(ended, asio::error::timed_out) << "the sensor kept an oversized message's link";
  EXPECT_TRUE(eventually([&] { return sensor.stats().rejected_messages == 1; }));
  EXPECT_EQ(sensor.stats().controllers_accepted, 0u);
}

TEST(Security, NamesFromTheNetworkAreDataNotFormats) {
  SensorServer sensor(scene_source(), sensor_config(4.0, 200));
  sensor.start();
  RawPeer first(sensor.port());
  const std::string hostile = "%s%s%n%x {} {0} ../../etc/passwd";
  first.send(protocol::Message{protocol::ControllerHello{hostile}});
  ASSERT_TRUE(eventually([&] { return sensor.stats().controllers_accepted == 1; }));
  // A second node is refused, and the refusal quotes the first one's name byte for byte.
  RawPeer second(sensor.port());
  second.send(protocol::Message{protocol::ControllerHello{"second"}});
  std::optional<protocol::ControllerRefused> refused;
  for (int i = 0; i < 8 && !refused; ++i) {
    auto m = second.read_message();
    if (!m) break;
    if (auto* r = std::get_if<protocol::ControllerRefused>(&*m)) refused = *r;
  }
  ASSERT_TRUE(refused) << "no controller_refused";
  EXPECT_NE(refused->reason.find("\"" + hostile + "\""), std::string::npos) << refused->reason;
  EXPECT_EQ(sensor.stats().controllers_refused, 1u);
  sensor.stop();
}

}  // namespace
}  // namespace fovea::runtime::test
