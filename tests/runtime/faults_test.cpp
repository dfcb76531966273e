// Faults (issue: "None of them stop the loop"): the sensor goes away and comes back, a client
// disconnects mid-message, a client never reads, corrupted and truncated packets, frames with
// missing samples, a second controller, no sensor at start-up. Loopback only, bounded in time,
// no timing asserted (harness.hpp).

#include <gtest/gtest.h>

#include <utility>  // first: Boost.Asio 1.74's awaitable.hpp uses std::exchange without it

#include <boost/asio.hpp>

#include "fovea/core/units.hpp"
#include "fovea/protocol/codec.hpp"
#include "harness.hpp"

namespace fovea::runtime::test {
namespace {

constexpr double kSpeed = 4.0;

/// A loopback port nobody listens on: bound, noted, closed.
std::uint16_t unused_port() {
  asio::io_context io;
  asio::ip::tcp::acceptor a(io, asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
  return a.local_endpoint().port();
}

TEST(RuntimeFaults, SensorGoesAwayAndComesBack) {
  auto first = std::make_unique<SensorServer>(scene_source(), sensor_config(kSpeed, 400));
  const std::uint16_t port = first->port();
  NodeConfig nc = node_config(port);
  FoveationNode node(nc);
  node.start();
  first->start();
  ASSERT_TRUE(node.wait_connected(20s));
  RobotClient client(client_config(node.port()));
  client.start();
  ASSERT_TRUE(eventually([&] { return node.stats().frames >= 20; }));
  first->stop();  // mid-stream: the frame being sent is cut short
  first.reset();
  ASSERT_TRUE(eventually([&] { return !node.sensor_status().connected; }));
  const std::uint64_t frames_before = node.stats().frames;
  const std::uint64_t received_before = client.stats().frames;

  // Same port, a new sensor process: the node reconnects with backoff and carries on.
  SensorServerConfig again = sensor_config(kSpeed, 30);
  again.listen.port = port;
  SensorServer second(scene_source(), again);
  second.start();
  ASSERT_TRUE(eventually([&] { return node.sensor_status().connected; }));
  ASSERT_TRUE(second.wait_finished(60s));
  // The node finishes with the second session: 30 more frames, attention done, plans answered.
  ASSERT_TRUE(eventually([&] {
    const NodeStats s = node.stats();
    return s.frames == frames_before + 30 &&
           s.plans_computed + s.attention_drops == s.uniform_frames &&
           s.plans_sent + s.plans_not_sent_late + s.plans_not_sent_unlinked == s.plans_computed;
  }));
  ASSERT_TRUE(eventually([&] { return client.stats().frames >= received_before + 30; }));
  const NodeStats ns = node.stats();
  const SensorServerStats ss = second.stats();
  SCOPED_TRACE(format_stats(ns) + "\n" + format_stats(ss));
  EXPECT_EQ(ns.sensor_connects, 2u);
  EXPECT_EQ(ns.sensor_disconnects, 1u);
  // Every uniform frame of both sessions was planned or dropped before attention, and every plan
  // was sent, not sent for lateness, or not sent because its session had ended.
  EXPECT_EQ(ns.plans_computed + ns.attention_drops, ns.uniform_frames);
  EXPECT_EQ(ns.plans_sent + ns.plans_not_sent_late + ns.plans_not_sent_unlinked, ns.plans_computed);
  EXPECT_LE(ns.incomplete_frames, 1u);  // at most the one cut short, kept and flagged
  EXPECT_EQ(ns.incomplete_frames, ns.missing_samples > 0 ? 1u : 0u);
  EXPECT_EQ(ns.stray_samples, 0u);
  EXPECT_EQ(ns.rejected_messages, 0u);
  // The second sensor: every slot streamed to the node, plans only refused for lateness (no
  // stale plan of the first session reached it), every zoomed slot accounted for.
  EXPECT_EQ(ss.frames_streamed, 30u);
  EXPECT_EQ(ss.dropped_messages, 0u);
  EXPECT_EQ(ss.rejected_messages, 0u);
  EXPECT_EQ(ss.plans_rejected, ss.plans_late);
  EXPECT_EQ(ss.zoomed_with_plan + ss.deadline_misses + ss.startup_fallbacks, 15u);
  // The loop closed again on the new sensor: at least half of its 14 plannable slots.
  EXPECT_GE(ss.zoomed_with_plan, 7u);
}

TEST(RuntimeFaults, FrameCutShortAndItsPlanAreAccountedFor) {
  // A hand-written sensor streams half of uniform frame 0 and goes away without frame_end. The
  // node keeps the frame (incomplete, its missing half flagged), runs attention on it, and the
  // plan, made after the link had ended, is counted as not sent for a lost link: not sent, not a
  // deadline miss, and the books balance (computed = sent + not sent late + unlinked).
  RawListener sensor;
  NodeConfig nc = node_config(sensor.port());
  nc.reconnect = false;
  FoveationNode node(nc);
  FrameLog log;
  RegionLog regions;
  RobotClient client(logging_client_config(node.port(), log, regions));
  node.start();
  client.start();
  ASSERT_TRUE(eventually([&] { return node.stats().clients_subscribed == 1; }));
  ASSERT_TRUE(sensor.accept());

  auto source = scene_source();
  const ScanGeometry geometry = source->geometry();
  protocol::SensorHello hello;
  hello.sensor_name = "hand-written";
  hello.scanner = geometry.config();
  hello.speed = 1.0;
  sensor.peer.send(protocol::Message{hello});
  const auto claim = sensor.peer.read_message();
  ASSERT_TRUE(claim && std::holds_alternative<protocol::ControllerHello>(*claim));
  const ScannedFrame scanned = source->scan(0, nullptr);
  sensor.peer.send(protocol::Message{protocol::FrameStart{scanned.info}});
  const int lines = geometry.lines_per_frame();
  std::size_t sent = 0;
  for (int line = 0; line < lines / 2; ++line) {
    protocol::SampleBatch batch;
    batch.frame = 0;
    for (const Sample& s : scanned.samples) {
      if (s.line == line) batch.samples.push_back(s);
    }
    sent += batch.samples.size();
    sensor.peer.send(protocol::Message{batch});
  }
  boost::system::error_code ec;
  sensor.peer.socket.shutdown(asio::ip::tcp::socket::shutdown_both, ec);
  sensor.peer.socket.close(ec);

  ASSERT_TRUE(eventually([&] { return regions.size() == 1 && log.size() == 1; }));
  ASSERT_TRUE(eventually([&] { return node.stats().plans_computed == 1; }));
  const NodeStats ns = node.stats();
  SCOPED_TRACE(format_stats(ns));
  EXPECT_FALSE(node.sensor_status().connected);
  EXPECT_EQ(ns.frames, 1u);
  EXPECT_EQ(ns.incomplete_frames, 1u);
  const std::uint64_t cells = scanned.samples.size();
  EXPECT_EQ(ns.missing_samples, cells - sent);
  EXPECT_EQ(ns.plans_computed, 1u);
  EXPECT_EQ(ns.plans_sent, 0u);
  EXPECT_EQ(ns.plans_not_sent_unlinked, 1u);
  EXPECT_EQ(ns.plans_not_sent_late, 0u);
  EXPECT_EQ(ns.deadline_misses, 0u);
  const auto roi = regions.snapshot().at(0);
  EXPECT_EQ(roi.uniform_frame, 0u);
  EXPECT_EQ(roi.target_frame, 3u);
  EXPECT_FALSE(roi.plan_sent);
  const auto received = log.snapshot();
  const Frame& f = received.at(0).frame;
  EXPECT_FALSE(f.complete);
  EXPECT_EQ(f.missing_samples, cells - sent);
  EXPECT_EQ(static_cast<std::uint64_t>(cv::countNonZero(f.missing)), cells - sent);
  // The missing half is the bottom half of the grid, row by row.
  EXPECT_EQ(cv::countNonZero(f.missing.rowRange(0, lines / 2)), 0);
  EXPECT_EQ(cv::countNonZero(f.missing.rowRange(lines / 2, lines)), static_cast<int>(cells - sent));
}

/// Sends frame_start, one sample_batch per line and frame_end of `scanned`.
void send_frame(RawPeer& peer, const ScannedFrame& scanned) {
  peer.send(protocol::Message{protocol::FrameStart{scanned.info}});
  protocol::SampleBatch batch;
  batch.frame = scanned.info.frame;
  for (std::size_t i = 0; i < scanned.samples.size(); ++i) {
    batch.samples.push_back(scanned.samples[i]);
    if (i + 1 == scanned.samples.size() || scanned.samples[i + 1].line != scanned.samples[i].line) {
      peer.send(protocol::Message{batch});
      batch.samples.clear();
    }
  }
  protocol::FrameEnd end;
  end.frame = scanned.info.frame;
  end.sample_count = static_cast<std::uint32_t>(scanned.samples.size());
  end.end_time_s = scanned.samples.back().time_s;
  peer.send(protocol::Message{end});
}

TEST(RuntimeFaults, PlansAreJudgedAtThePaceOfALaggingSensor) {
  // A hand-written sensor announces speed 1000 (an 80 ms budget becomes 0.08 ms of wall time)
  // but streams a frame (40 ms of sensor time) every 50 ms: it lags its clock, as the simulator
  // does when it cannot scan as fast as its speed asks, and starts every slot late. Judged at
  // the nominal speed no plan could ever be sent; at the pace the sensor keeps (0.8) the plan
  // from uniform frame 2 has ~100 ms left and must go out.
  RawListener sensor;
  NodeConfig nc = node_config(sensor.port());
  nc.reconnect = false;
  FoveationNode node(nc);
  node.start();
  ASSERT_TRUE(sensor.accept());
  auto source = scene_source();
  protocol::SensorHello hello;
  hello.sensor_name = "lagging";
  hello.scanner = source->geometry().config();
  hello.speed = 1000.0;
  sensor.peer.send(protocol::Message{hello});
  const auto claim = sensor.peer.read_message();
  ASSERT_TRUE(claim && std::holds_alternative<protocol::ControllerHello>(*claim));
  for (std::uint64_t f = 0; f < 3; ++f) {
    if (f > 0) std::this_thread::sleep_for(50ms);  // the lag itself, not a wait for the node
    send_frame(sensor.peer, source->scan(f, nullptr));
  }
  // The plan from uniform frame 2 arrives (the one from frame 0, judged with a single frame of
  // pace history, may or may not: it is not waited for).
  std::optional<protocol::MirrorPlanMessage> plan;
  for (int i = 0; i < 4 && !plan; ++i) {
    const auto m = sensor.peer.read_message();
    ASSERT_TRUE(m) << "no plan arrived; " << format_stats(node.stats());
    const auto* p = std::get_if<protocol::MirrorPlanMessage>(&*m);
    if (p && p->target_frame == 5) plan = *p;
  }
  ASSERT_TRUE(plan);
  EXPECT_EQ(plan->plan.source_uniform_frame, 2);
  EXPECT_TRUE(eventually([&] {
    const NodeStats s = node.stats();
    return s.plans_computed == 2 && s.plans_sent + s.plans_not_sent_late == 2;
  })) << format_stats(node.stats());
  EXPECT_GE(node.stats().plans_sent, 1u);
}

TEST(RuntimeFaults, NoSensorAtStartUpIsAClearError) {
  const std::uint16_t port = unused_port();
  NodeConfig nc = node_config(port);
  nc.reconnect = false;
  FoveationNode node(nc);
  node.start();
  EXPECT_FALSE(node.wait_connected(20s));  // returns as soon as the connection is refused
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
  ASSERT_TRUE(first.wait_connected(20s));
  NodeConfig nc = node_config(sensor.port());
  nc.name = "intruder";
  nc.reconnect = false;
  FoveationNode second(nc);
  second.start();
  EXPECT_FALSE(second.wait_connected(20s));  // returns as soon as the refusal arrives
  const auto status = second.sensor_status();
  EXPECT_TRUE(status.refused);
  EXPECT_NE(status.last_error.find("already controlled by \"fovea-node\""), std::string::npos)
      << status.last_error;
  EXPECT_TRUE(eventually([&] { return sensor.stats().controllers_refused == 1; }));
  // The first node keeps control and frames keep coming.
  const auto frames = first.stats().frames;
  EXPECT_TRUE(eventually([&] { return first.stats().frames > frames + 5; }));
  EXPECT_TRUE(first.sensor_status().connected);
  EXPECT_EQ(sensor.stats().controllers_accepted, 1u);
}

TEST(RuntimeFaults, MissingSamplesAreKeptAndFlagged) {
  constexpr std::uint64_t kFrames = 30;
  SensorServerConfig sc = sensor_config(kSpeed, kFrames);
  sc.drop_every_nth_batch = 7;  // a lossy link: one line in seven never arrives
  SensorServer sensor(scene_source(), sc);
  NodeConfig nc = node_config(sensor.port());
  FoveationNode node(nc);
  FrameLog log;
  RegionLog regions;
  RobotClient client(logging_client_config(node.port(), log, regions));  // queue 64 > 30 frames
  node.start();
  client.start();
  ASSERT_TRUE(eventually([&] { return node.stats().clients_subscribed == 1; }));
  sensor.start();
  ASSERT_TRUE(sensor.wait_finished(60s));
  ASSERT_TRUE(eventually([&] {
    const NodeStats s = node.stats();
    return node_settled(s, kFrames) && client.stats().frames == kFrames &&
           regions.size() == s.plans_computed;
  }));
  const NodeStats ns = node.stats();
  const SensorServerStats ss = sensor.stats();
  SCOPED_TRACE(format_stats(ns) + "\n" + format_stats(ss));
  const std::uint64_t dropped_lines = ss.dropped_batches_test;
  EXPECT_EQ(dropped_lines, kFrames * 80u / 7u);
  EXPECT_EQ(ns.frames, kFrames);
  // Every lost line is 450 missing cells of its row (the receiver's grid is 450 wide).
  EXPECT_EQ(ns.missing_samples, dropped_lines * 450u);
  std::uint64_t incomplete = 0, missing = 0;
  const auto frames = log.snapshot();
  for (const auto& m : frames) {
    if (m.frame.complete) continue;
    ++incomplete;
    missing += m.frame.missing_samples;
    EXPECT_EQ(cv::countNonZero(m.frame.missing), static_cast<int>(m.frame.missing_samples));
    EXPECT_EQ(m.frame.missing_samples % 450u, 0u);
  }
  EXPECT_EQ(incomplete, ns.incomplete_frames);
  EXPECT_EQ(missing, ns.missing_samples);
  // 80 lines a frame, every 7th batch lost: every frame loses 11 or 12 lines.
  EXPECT_EQ(incomplete, kFrames);
  // The loop went on: uniform frames with holes still produced the plans the zoomed frames were
  // scanned with, slot by slot, and at least half of the 14 plannable slots had theirs.
  const std::uint64_t with_plan =
      audit_plans(frames, regions.snapshot(), ns, ss, nc, sensor.geometry(), kFrames);
  EXPECT_GE(with_plan, 7u);
}

TEST(RuntimeFaults, CorruptedPacketsAreRejectedAndTheStreamResynchronises) {
  constexpr std::uint64_t kFrames = 30;
  SensorServerConfig sc = sensor_config(kSpeed, kFrames);
  sc.corrupt_every_nth_batch = 10;
  SensorServer sensor(scene_source(), sc);
  FoveationNode node(node_config(sensor.port()));
  node.start();
  sensor.start();
  ASSERT_TRUE(sensor.wait_finished(60s));
  ASSERT_TRUE(eventually([&] { return node.stats().frames == kFrames; }));
  const NodeStats ns = node.stats();
  SCOPED_TRACE(format_stats(ns));
  const std::uint64_t corrupted = sensor.stats().corrupted_batches_test;
  EXPECT_EQ(corrupted, kFrames * 80u / 10u);
  EXPECT_EQ(ns.rejected_messages, corrupted);  // each caught by its payload CRC
  EXPECT_EQ(ns.missing_samples, corrupted * 450u);
  EXPECT_EQ(ns.incomplete_frames, kFrames);  // 80 lines a frame, every 10th corrupted
  EXPECT_EQ(ns.stray_samples, 0u);
  EXPECT_TRUE(node.sensor_status().connected);  // resynchronised, not disconnected
  EXPECT_EQ(ns.sensor_disconnects, 0u);
}

TEST(RuntimeFaults, ClientThatNeverReadsDoesNotSlowTheLoopOrOthers) {
  constexpr std::uint64_t kFrames = 64;
  constexpr std::size_t kQueue = 16;
  SensorServer sensor(scene_source(), sensor_config(kSpeed, kFrames));
  NodeConfig nc = node_config(sensor.port());
  // Per client: the healthy client, whose work per frame is a small fraction of the simulator's,
  // would have to fall 16 frames (and its socket buffers) behind to lose one.
  nc.client_queue_frames = kQueue;
  FoveationNode node(nc);
  ClientConfig stalled_config = client_config(node.port());
  stalled_config.name = "stalled";
  stalled_config.stall_after_bytes = 1;  // reads its first chunk, then nothing
  RobotClient stalled(stalled_config);
  FrameLog log;
  RegionLog regions;
  RobotClient healthy(logging_client_config(node.port(), log, regions));
  node.start();
  stalled.start();
  healthy.start();
  ASSERT_TRUE(eventually([&] { return node.stats().clients_subscribed == 2; }));
  sensor.start();
  ASSERT_TRUE(sensor.wait_finished(60s));
  ASSERT_TRUE(eventually([&] {
    const NodeStats s = node.stats();
    return node_settled(s, kFrames) && s.frames_offered == 2 * kFrames &&
           healthy.stats().frames == kFrames && regions.size() == s.plans_computed;
  }));
  // The stalled client leaves: what was still queued for it is discarded and counted.
  EXPECT_EQ(stalled.stats().frames, 0u);  // its first chunk cannot hold a whole frame
  stalled.stop();
  ASSERT_TRUE(eventually([&] { return node.stats().clients_connected == 1; }));
  const NodeStats ns = node.stats();
  const SensorServerStats ss = sensor.stats();
  const ClientStats hs = healthy.stats();
  SCOPED_TRACE(format_stats(ns) + "\n" + format_stats(ss) + "\n" + format_stats(hs));

  // The sensor path never waited: every frame was assembled complete and sent on to the healthy
  // client, and the sensor never had to drop data for a node that did not read.
  EXPECT_EQ(ns.frames, kFrames);
  EXPECT_EQ(ns.incomplete_frames, 0u);
  EXPECT_EQ(ss.dropped_messages, 0u);
  // The healthy client got every frame, none dropped for it.
  EXPECT_EQ(hs.frames, kFrames);
  EXPECT_EQ(hs.dropped_by_node, 0u);
  EXPECT_EQ(hs.frame_number_gaps, 0u);
  // The books balance exactly: offered = delivered + dropped + discarded (none left queued).
  EXPECT_EQ(ns.frames_offered, 2 * kFrames);
  EXPECT_EQ(ns.frames_delivered + ns.frames_dropped + ns.frames_discarded, ns.frames_offered);
  // The stalled client's frames: a few fit in the socket buffers (the kernel caps them at a few
  // MB, ~10 frames of ~400 kB; 32 is a loose bound), at most its queue and the one being written
  // were left to discard, and every other one was dropped for it.
  ASSERT_GE(ns.frames_delivered, kFrames);
  const std::uint64_t into_stalled_socket = ns.frames_delivered - kFrames;
  EXPECT_LE(into_stalled_socket, 32u);
  EXPECT_LE(ns.frames_discarded, kQueue + 1);
  EXPECT_GE(ns.frames_dropped, kFrames - 32u - (kQueue + 1));
  // The deadline books hold slot by slot, and the loop closed (half of the 31 plannable slots).
  const std::uint64_t with_plan =
      audit_plans(log.snapshot(), regions.snapshot(), ns, ss, nc, sensor.geometry(), kFrames);
  EXPECT_GE(with_plan, 16u);
}

TEST(RuntimeFaults, ClientDisconnectsMidMessageAndSendsGarbage) {
  constexpr std::uint64_t kFrames = 40;
  SensorServer sensor(scene_source(), sensor_config(kSpeed, kFrames));
  NodeConfig nc = node_config(sensor.port());
  nc.client_queue_frames = 128;  // holds the whole run for the healthy client
  FoveationNode node(nc);
  RobotClient healthy(client_config(node.port()));
  node.start();
  healthy.start();
  // Subscribed before the sensor starts: frames will flow to it.
  RawPeer vanishing(node.port());
  vanishing.send(protocol::Message{protocol::Subscribe{"raw", protocol::kStreamAll}});
  ASSERT_TRUE(eventually([&] { return node.stats().clients_subscribed == 2; }));
  sensor.start();
  ASSERT_TRUE(node.wait_connected(20s));
  {
    // Reads part of a frame (frames are ~400 kB), sends half a user input, vanishes.
    ASSERT_TRUE(vanishing.read_exactly(5000));
    protocol::UserInput input;
    input.request_id = 1;
    input.kind = protocol::UserInputKind::roi_band;
    input.band = {0.2, 0.0};
    auto bytes = protocol::encode(protocol::Message{input});
    bytes.resize(bytes.size() / 2);
    vanishing.send(bytes);
    boost::system::error_code ec;
    vanishing.socket.close(ec);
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
    // The node closes the connection: reading ends with EOF (bounded in time).
    const boost::system::error_code ec = peer.read_until_closed();
    EXPECT_TRUE(ec == asio::error::eof || ec == asio::error::connection_reset) << ec.message();
  }
  ASSERT_TRUE(sensor.wait_finished(60s));
  ASSERT_TRUE(eventually([&] { return healthy.stats().frames == kFrames; }));
  ASSERT_TRUE(eventually([&] { return node.stats().clients_connected == 1; }));
  const NodeStats ns = node.stats();
  SCOPED_TRACE(format_stats(ns));
  EXPECT_EQ(ns.rejected_messages, 3u);  // garbage run, bad CRC, oversized header
  EXPECT_EQ(ns.clients_total, 3u);
  EXPECT_EQ(ns.clients_subscribed, 1u);
  EXPECT_EQ(ns.inputs_accepted + ns.inputs_refused, 0u);  // the half message never counted
  EXPECT_EQ(healthy.stats().dropped_by_node, 0u);
  EXPECT_EQ(healthy.stats().frame_number_gaps, 0u);
  // The vanished client's frames were delivered into its socket or discarded when it went away
  // (the socket buffers decide how many of each); no queue overflowed.
  EXPECT_EQ(ns.frames_dropped, 0u);
  EXPECT_EQ(ns.frames_delivered + ns.frames_discarded, ns.frames_offered);
  EXPECT_GE(ns.frames_offered, kFrames + 1);  // the healthy client's and at least one more
}

TEST(RuntimeSteering, UserBandIsAppliedReportedAndWithdrawn) {
  SensorServer sensor(scene_source(), sensor_config(std::min(2.0, kMaxTestSpeed / 2), 1000));
  NodeConfig nc = node_config(sensor.port());
  nc.client_queue_frames = 256;  // far more than the test runs: no frame is dropped for it
  FoveationNode node(nc);
  FrameLog log;
  RegionLog regions;
  RobotClient client(logging_client_config(node.port(), log, regions));
  node.start();
  sensor.start();
  ASSERT_TRUE(node.wait_connected(20s));
  client.start();
  ASSERT_TRUE(client.wait_frames(6, 20s));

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

  // The band is reported in force, then runs out after 5 uniform frames: exactly 5 plans of the
  // user's band, then the planner's again.
  ASSERT_TRUE(eventually([&] {
    for (const auto& m : log.snapshot()) {
      if (m.input.input_id == band_id && m.input.roi_active) return true;
    }
    return false;
  }));
  auto user_regions = [&] {
    std::vector<protocol::RegionOfInterest> out;
    for (const auto& r : regions.snapshot()) {
      if (r.source == protocol::RoiSource::user) out.push_back(r);
    }
    return out;
  };
  auto after_band = [&] {
    const auto all = regions.snapshot();
    const auto users = user_regions();
    return users.size() == 5 && !all.empty() &&
           all.back().source == protocol::RoiSource::attention &&
           all.back().plan_sequence > users.back().plan_sequence;
  };
  ASSERT_TRUE(eventually(after_band));
  const auto band_plans = user_regions();
  ASSERT_EQ(band_plans.size(), 5u);
  // Frames report the band's end, and the zoomed frames the band plans steer have arrived.
  ASSERT_TRUE(eventually([&] {
    const auto frames = log.snapshot();
    return !frames.empty() && frames.back().input.input_id == band_id &&
           !frames.back().input.roi_active &&
           frames.back().frame.number >= band_plans.back().target_frame;
  }));
  // Each band plan steered its zoomed frame with every line inside the band, or, when it missed
  // its deadline (not sent, or rejected late), the frame was scanned uniform.
  std::map<std::uint64_t, protocol::RegionOfInterest> by_target;
  for (const auto& r : band_plans) {
    EXPECT_EQ(r.target_frame, r.uniform_frame + 3);
    EXPECT_TRUE(r.salient);
    ASSERT_EQ(r.regions.size(), 1u);
    EXPECT_DOUBLE_EQ(r.regions[0].top_rad, deg_to_rad(28.0));
    EXPECT_DOUBLE_EQ(r.regions[0].bottom_rad, deg_to_rad(18.0));
    by_target[r.target_frame] = r;
  }
  std::uint64_t banded = 0, missed = 0;
  for (const auto& m : log.snapshot()) {
    const Frame& f = m.frame;
    const auto r = by_target.find(f.number);
    if (f.kind != FrameKind::zoomed || r == by_target.end()) continue;
    if (f.plan_fallback) {
      ++missed;
      continue;
    }
    EXPECT_TRUE(r->second.plan_sent);
    EXPECT_EQ(f.plan.sequence, r->second.plan_sequence);
    EXPECT_EQ(f.plan.source_uniform_frame, static_cast<std::int64_t>(r->second.uniform_frame));
    for (double e : f.row_elevation_rad) {
      EXPECT_LE(e, deg_to_rad(28.0) + 1e-9);
      EXPECT_GE(e, deg_to_rad(18.0) - 1e-9);
    }
    ++banded;
  }
  EXPECT_EQ(banded + missed, 5u);  // every band plan's slot was received
  // Ample slack (speed 2; under TSan 0.25, twice kMaxTestSpeed's slots: at 0.5 CI once saw 3
  // of 5 late, and on a 3x oversubscribed host 3 of 12 runs had 1-2 late): nearly every plan
  // arrives in time.
  EXPECT_GE(banded, 3u) << missed << " of 5 band plans missed their zoomed frame";
  EXPECT_EQ(node.stats().inputs_accepted, 1u);
  EXPECT_EQ(node.stats().inputs_refused, 2u);
}

TEST(RuntimeFaults, ClientWithoutNodeIsAClearError) {
  const std::uint16_t port = unused_port();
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
