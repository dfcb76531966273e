// Faults (issue: "None of them stop the loop"): the sensor goes away and comes back, a client
// disconnects mid-message, a client never reads, corrupted and truncated packets, frames with
// missing samples, a second controller, no sensor at start-up. Loopback only, bounded in time.

#include <gtest/gtest.h>

#include <asio.hpp>

#include "fovea/core/units.hpp"
#include "fovea/protocol/codec.hpp"
#include "harness.hpp"

namespace fovea::runtime::test {
namespace {

TEST(RuntimeFaults, SensorGoesAwayAndComesBack) {
  auto first = std::make_unique<SensorServer>(scene_source(), sensor_config(4.0, 40));
  const std::uint16_t port = first->port();
  NodeConfig nc = node_config(port);
  FoveationNode node(nc);
  node.start();
  first->start();
  ASSERT_TRUE(node.wait_connected(5s));
  RobotClient client(client_config(node.port()));
  client.start();
  ASSERT_TRUE(eventually([&] { return node.stats().frames >= 20; }));
  first->stop();  // mid-stream: the frame being sent is cut short
  first.reset();
  ASSERT_TRUE(eventually([&] { return !node.sensor_status().connected; }));
  const std::uint64_t before = client.stats().frames;

  // Same port, a new sensor process: the node reconnects with backoff and carries on.
  SensorServerConfig again = sensor_config(4.0, 40);
  again.listen.port = port;
  SensorServer second(scene_source(), again);
  second.start();
  ASSERT_TRUE(eventually([&] { return node.sensor_status().connected; }));
  ASSERT_TRUE(second.wait_finished(20s));
  ASSERT_TRUE(eventually([&] { return client.stats().frames >= before + 40; }));
  const NodeStats ns = node.stats();
  SCOPED_TRACE(format_stats(ns));
  EXPECT_EQ(ns.sensor_connects, 2u);
  EXPECT_EQ(ns.sensor_disconnects, 1u);
  EXPECT_GE(ns.frames, 60u);
  EXPECT_LE(ns.incomplete_frames, 1u);  // at most the one cut short, kept and flagged
  const SensorServerStats ss = second.stats();
  EXPECT_GE(ss.zoomed_with_plan, 15u);  // the loop closed again on the new sensor
  EXPECT_EQ(ss.plans_late, 0u);
}

TEST(RuntimeFaults, NoSensorAtStartUpIsAClearError) {
  // A port nobody listens on: bind one, note it, close it.
  std::uint16_t port = 0;
  {
    asio::io_context io;
    asio::ip::tcp::acceptor a(io, asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
    port = a.local_endpoint().port();
  }
  NodeConfig nc = node_config(port);
  nc.reconnect = false;
  FoveationNode node(nc);
  node.start();
  EXPECT_FALSE(node.wait_connected(3s));
  const auto status = node.sensor_status();
  EXPECT_NE(status.last_error.find("cannot connect to sensor at 127.0.0.1:" + std::to_string(port)),
            std::string::npos)
      << status.last_error;
  EXPECT_NE(status.last_error.find("refused"), std::string::npos) << status.last_error;
}

TEST(RuntimeFaults, SecondControllerIsRefused) {
  SensorServer sensor(scene_source(), sensor_config(2.0, 1000));
  FoveationNode first(node_config(sensor.port()));
  first.start();
  sensor.start();
  ASSERT_TRUE(first.wait_connected(5s));
  NodeConfig nc = node_config(sensor.port());
  nc.name = "intruder";
  nc.reconnect = false;
  FoveationNode second(nc);
  second.start();
  EXPECT_FALSE(second.wait_connected(3s));
  const auto status = second.sensor_status();
  EXPECT_TRUE(status.refused);
  EXPECT_NE(status.last_error.find("already controlled by \"fovea-node\""), std::string::npos)
      << status.last_error;
  EXPECT_TRUE(eventually([&] { return sensor.stats().controllers_refused == 1; }));
  // The first node keeps control and frames keep coming.
  const auto frames = first.stats().frames;
  EXPECT_TRUE(eventually([&] { return first.stats().frames > frames + 5; }));
  EXPECT_TRUE(first.sensor_status().connected);
}

TEST(RuntimeFaults, MissingSamplesAreKeptAndFlagged) {
  SensorServerConfig sc = sensor_config(4.0, 60);
  sc.drop_every_nth_batch = 7;  // a lossy link: one line in seven never arrives
  SensorServer sensor(scene_source(), sc);
  FoveationNode node(node_config(sensor.port()));
  FrameLog log;
  ClientConfig cc = client_config(node.port());
  cc.on_frame = log.callback();
  RobotClient client(cc);
  node.start();
  client.start();
  ASSERT_TRUE(eventually([&] { return node.stats().clients_connected == 1; }));
  std::this_thread::sleep_for(50ms);
  sensor.start();
  ASSERT_TRUE(sensor.wait_finished(20s));
  ASSERT_TRUE(eventually([&] { return client.stats().frames == 60; }));
  const NodeStats ns = node.stats();
  SCOPED_TRACE(format_stats(ns));
  const std::uint64_t dropped_lines = sensor.stats().dropped_batches_test;
  EXPECT_EQ(dropped_lines, 60u * 80u / 7u);
  EXPECT_EQ(ns.frames, 60u);
  // Every lost line is 450 missing cells of its row (the receiver's grid is 450 wide).
  EXPECT_EQ(ns.missing_samples, dropped_lines * 450u);
  std::uint64_t incomplete = 0, missing = 0;
  for (const auto& m : log.snapshot()) {
    if (m.frame.complete) continue;
    ++incomplete;
    missing += m.frame.missing_samples;
    EXPECT_EQ(cv::countNonZero(m.frame.missing), static_cast<int>(m.frame.missing_samples));
    EXPECT_EQ(m.frame.missing_samples % 450u, 0u);
  }
  EXPECT_EQ(incomplete, ns.incomplete_frames);
  EXPECT_EQ(missing, ns.missing_samples);
  EXPECT_GE(incomplete, 55u);  // 80 lines, every 7th batch: nearly every frame loses a line
  // The loop went on: uniform frames with holes still produced plans that were used.
  EXPECT_GE(sensor.stats().zoomed_with_plan, 25u);
}

TEST(RuntimeFaults, CorruptedPacketsAreRejectedAndTheStreamResynchronises) {
  SensorServerConfig sc = sensor_config(4.0, 40);
  sc.corrupt_every_nth_batch = 10;
  SensorServer sensor(scene_source(), sc);
  FoveationNode node(node_config(sensor.port()));
  node.start();
  sensor.start();
  ASSERT_TRUE(sensor.wait_finished(20s));
  ASSERT_TRUE(eventually([&] { return node.stats().frames == 40; }));
  const NodeStats ns = node.stats();
  SCOPED_TRACE(format_stats(ns));
  const std::uint64_t corrupted = sensor.stats().corrupted_batches_test;
  EXPECT_EQ(corrupted, 40u * 80u / 10u);
  EXPECT_EQ(ns.rejected_messages, corrupted);  // each caught by its payload CRC
  EXPECT_EQ(ns.missing_samples, corrupted * 450u);
  EXPECT_TRUE(node.sensor_status().connected);  // resynchronised, not disconnected
  EXPECT_EQ(ns.sensor_disconnects, 0u);
}

TEST(RuntimeFaults, ClientThatNeverReadsDoesNotSlowTheLoopOrOthers) {
  SensorServer sensor(scene_source(), sensor_config(4.0, 160));
  NodeConfig nc = node_config(sensor.port());
  nc.client_queue_frames = 4;
  FoveationNode node(nc);
  ClientConfig stalled_config = client_config(node.port());
  stalled_config.name = "stalled";
  stalled_config.stall_after_bytes = 1;  // reads its first chunk, then nothing
  RobotClient stalled(stalled_config);
  RobotClient healthy(client_config(node.port()));
  node.start();
  stalled.start();
  healthy.start();
  ASSERT_TRUE(eventually([&] { return node.stats().clients_connected == 2; }));
  std::this_thread::sleep_for(50ms);
  sensor.start();
  ASSERT_TRUE(sensor.wait_finished(30s));
  ASSERT_TRUE(eventually([&] { return node.stats().frames == 160; }));
  const NodeStats ns = node.stats();
  SCOPED_TRACE(format_stats(ns));
  // 160 frames of ~330 kB: far more than the socket buffers hold, so the stalled client's
  // queue overflows and its frames are dropped, while the healthy client gets every frame.
  EXPECT_GT(ns.frames_dropped, 80u);
  ASSERT_TRUE(eventually([&] { return healthy.stats().frames == 160; }));
  EXPECT_EQ(healthy.stats().dropped_by_node, 0u);
  EXPECT_EQ(ns.frames_offered, 320u);
  // Offered = delivered + dropped + still queued (4 at most) + in the stalled socket.
  EXPECT_LE(ns.frames_delivered + ns.frames_dropped, 320u);
  EXPECT_GE(ns.frames_delivered + ns.frames_dropped + nc.client_queue_frames + 1, 320u - 10u);
  // The sensor path never waited: no deadline missed beyond what the healthy run would.
  EXPECT_LE(sensor.stats().deadline_misses, 2u);
  EXPECT_EQ(sensor.stats().plans_late, 0u);
}

/// Raw loopback socket to the node (a misbehaving robot).
struct RawPeer {
  asio::io_context io;
  asio::ip::tcp::socket socket{io};
  explicit RawPeer(std::uint16_t port) {
    socket.connect({asio::ip::make_address("127.0.0.1"), port});
  }
  void send(const std::vector<std::uint8_t>& bytes) { asio::write(socket, asio::buffer(bytes)); }
};

TEST(RuntimeFaults, ClientDisconnectsMidMessageAndSendsGarbage) {
  SensorServer sensor(scene_source(), sensor_config(4.0, 100));
  FoveationNode node(node_config(sensor.port()));
  RobotClient healthy(client_config(node.port()));
  node.start();
  healthy.start();
  ASSERT_TRUE(eventually([&] { return node.stats().clients_connected == 1; }));
  std::this_thread::sleep_for(50ms);
  sensor.start();
  ASSERT_TRUE(node.wait_connected(5s));
  {
    // Subscribes, reads part of a frame, sends half a user input, vanishes.
    RawPeer peer(node.port());
    peer.send(
        protocol::encode(protocol::Message{protocol::Subscribe{"raw", protocol::kStreamAll}}));
    std::vector<std::uint8_t> some(5000);
    asio::read(peer.socket, asio::buffer(some));
    protocol::UserInput input;
    input.request_id = 1;
    input.kind = protocol::UserInputKind::roi_band;
    input.band = {0.2, 0.0};
    auto bytes = protocol::encode(protocol::Message{input});
    bytes.resize(bytes.size() / 2);
    peer.send(bytes);
  }
  {
    // Garbage, a corrupted message and an oversized header (fatal: the node closes it).
    RawPeer peer(node.port());
    peer.send({1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22});
    auto sub = protocol::encode(protocol::Message{protocol::Subscribe{"raw2", 1}});
    sub.back() ^= 0xff;  // payload CRC no longer matches
    peer.send(sub);
    protocol::FrameEnd end{1, 2, 0.1};
    auto header = protocol::encode(protocol::Message{end});
    header.resize(protocol::kHeaderBytes);
    header[5] = static_cast<std::uint8_t>(protocol::MessageType::subscribe);
    const std::uint32_t length = 5u << 20;  // above the 1 MiB control limit
    for (int i = 0; i < 4; ++i) header[8 + i] = static_cast<std::uint8_t>(length >> (8 * i));
    const std::uint32_t crc = protocol::crc32(std::span(header).first(16));
    for (int i = 0; i < 4; ++i) header[16 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
    peer.send(header);
    // The node closes the connection: reading ends with EOF (bounded by the node's answer).
    std::error_code ec;
    std::vector<std::uint8_t> sink(1 << 16);
    for (int i = 0; i < 1000 && !ec; ++i) peer.socket.read_some(asio::buffer(sink), ec);
    EXPECT_TRUE(ec == asio::error::eof || ec == asio::error::connection_reset) << ec.message();
  }
  ASSERT_TRUE(sensor.wait_finished(20s));
  ASSERT_TRUE(eventually([&] { return healthy.stats().frames == 100; }));
  const NodeStats ns = node.stats();
  SCOPED_TRACE(format_stats(ns));
  EXPECT_EQ(ns.rejected_messages, 3u);  // garbage run, bad CRC, oversized header
  EXPECT_EQ(ns.clients_total, 3u);
  EXPECT_TRUE(eventually([&] { return node.stats().clients_connected == 1; }));
  EXPECT_EQ(ns.inputs_accepted + ns.inputs_refused, 0u);  // the half message never counted
  EXPECT_EQ(healthy.stats().dropped_by_node, 0u);
}

TEST(RuntimeSteering, UserBandIsAppliedReportedAndWithdrawn) {
  SensorServer sensor(scene_source(), sensor_config(2.0, 1000));
  FoveationNode node(node_config(sensor.port()));
  FrameLog log;
  ClientConfig cc = client_config(node.port());
  cc.on_frame = log.callback();
  RobotClient client(cc);
  node.start();
  sensor.start();
  ASSERT_TRUE(node.wait_connected(5s));
  client.start();
  ASSERT_TRUE(client.wait_frames(6, 5s));

  protocol::UserInput bad;
  bad.kind = protocol::UserInputKind::set_attention;
  bad.algorithm = "background";
  bad.parameters = {{"attention.background.no_such_thing", 1.0}};
  const std::uint32_t bad_id = client.send_input(bad);
  protocol::UserInput outside;
  outside.kind = protocol::UserInputKind::roi_band;
  outside.band = {deg_to_rad(40.0), deg_to_rad(20.0)};
  const std::uint32_t outside_id = client.send_input(outside);
  protocol::UserInput band;
  band.kind = protocol::UserInputKind::roi_band;
  band.band = {deg_to_rad(28.0), deg_to_rad(18.0)};
  band.frames = 5;
  const std::uint32_t band_id = client.send_input(band);
  ASSERT_TRUE(eventually([&] { return client.stats().replies.size() == 3; }));
  const auto replies = client.stats().replies;
  EXPECT_EQ(replies[0].request_id, bad_id);
  EXPECT_FALSE(replies[0].accepted);
  EXPECT_NE(replies[0].reason.find("unknown parameter \"attention.background.no_such_thing\""),
            std::string::npos);
  EXPECT_EQ(replies[1].request_id, outside_id);
  EXPECT_FALSE(replies[1].accepted);
  EXPECT_NE(replies[1].reason.find("leaves the vertical field"), std::string::npos)
      << replies[1].reason;
  EXPECT_EQ(replies[2].request_id, band_id);
  EXPECT_TRUE(replies[2].accepted) << replies[2].reason;

  // The band is reported in force, then steers zoomed frames, then runs out after 5 frames.
  ASSERT_TRUE(eventually([&] {
    for (const auto& m : log.snapshot()) {
      if (m.input.input_id == band_id && m.input.roi_active) return true;
    }
    return false;
  }));
  std::uint64_t expired_at = 0;  // first frame reported after the band ran out
  ASSERT_TRUE(eventually(
      [&] {
        const auto frames = log.snapshot();
        if (frames.empty() || frames.back().input.input_id != band_id ||
            frames.back().input.roi_active) {
          return false;
        }
        expired_at = frames.back().frame.number;
        return true;
      },
      10s));
  // The last band plan steers a zoomed frame up to 2 d + 1 = 3 frames later.
  ASSERT_TRUE(eventually([&] { return log.snapshot().back().frame.number >= expired_at + 4; }));
  std::uint64_t banded = 0;
  for (const auto& m : log.snapshot()) {
    const Frame& f = m.frame;
    if (f.kind != FrameKind::zoomed || f.plan_fallback) continue;
    bool inside = true;
    for (double e : f.row_elevation_rad) {
      inside = inside && e <= deg_to_rad(28.0) + 1e-9 && e >= deg_to_rad(18.0) - 1e-9;
    }
    if (inside) ++banded;
  }
  EXPECT_EQ(banded, 5u);  // one zoomed frame per uniform frame the band lasted
  EXPECT_EQ(node.stats().inputs_accepted, 1u);
  EXPECT_EQ(node.stats().inputs_refused, 2u);
}

}  // namespace
}  // namespace fovea::runtime::test

namespace fovea::runtime::test {
namespace {

TEST(RuntimeFaults, ClientWithoutNodeIsAClearError) {
  std::uint16_t port = 0;
  {
    asio::io_context io;
    asio::ip::tcp::acceptor a(io, asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
    port = a.local_endpoint().port();
  }
  RobotClient client(client_config(port));
  try {
    client.start();
    FAIL() << "connected to nothing";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(
        std::string(e.what()).find("cannot connect to node at 127.0.0.1:" + std::to_string(port)),
        std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace fovea::runtime::test
