// Fault injection on the robot link: a FaultProxy between the node's client port and
// a robot client corrupts, truncates and duplicates range frames, stalls the client's reader,
// and cuts the connection in the middle of a frame. For each: the client counts and names what
// it rejected, the node's books balance (offered = delivered + dropped + discarded), and the
// sensor path never notices. Loopback only, bounded waits (harness.hpp).

#include <gtest/gtest.h>

#include <set>

#include "fault_proxy.hpp"
#include "harness.hpp"

namespace fovea::runtime::test {
namespace {

constexpr double kSpeed = 4.0;
constexpr std::uint64_t kFrames = 24;

bool is_range_frame(const std::optional<protocol::Message>& m) {
  return m && std::holds_alternative<protocol::RangeFrame>(*m);
}

/// A rule that does `fault` to range frame n (from 0) of those the proxy forwards, and passes
/// every other message.
FaultRule fault_at_range_frame(std::uint64_t n, FaultAction fault) {
  return [n, fault, seen = std::uint64_t{0}](std::uint64_t,
                                             const std::optional<protocol::Message>& m,
                                             auto) mutable {
    FaultAction a;
    if (is_range_frame(m) && seen++ == n) a = fault;
    return a;
  };
}

/// sensor -> node -> proxy -> client; a second, direct client sees the untouched stream.
struct Rig {
  Rig(FaultRule rule, std::size_t queue_frames)
      : sensor(scene_source(), sensor_config(kSpeed, kFrames)),
        nc(with_queue(node_config(sensor.port()), queue_frames)),
        node(nc),
        proxy(node.port(), std::move(rule)),
        client(logging_client_config(proxy.port(), log, regions)),
        direct(client_config(node.port())) {
    node.start();
    client.start();
    direct.start();
  }
  static NodeConfig with_queue(NodeConfig c, std::size_t frames) {
    c.client_queue_frames = frames;
    return c;
  }
  bool run() {
    if (!eventually([&] { return node.stats().clients_subscribed == 2; })) return false;
    sensor.start();
    return sensor.wait_finished(120s);
  }
  /// The node's and the proxied client's statistics, for failure messages.
  std::string stats_text() const {
    return format_stats(node.stats()) + "\n" + format_stats(client.stats());
  }
  SensorServer sensor;
  NodeConfig nc;
  FoveationNode node;
  FaultProxy proxy;
  FrameLog log;
  RegionLog regions;
  RobotClient client;
  RobotClient direct;
};

bool books_balance(const NodeStats& s) {
  return s.frames_offered == s.frames_delivered + s.frames_dropped + s.frames_discarded;
}

TEST(FaultClientLink, CorruptedTruncatedAndDuplicatedFramesAreCountedByTheClient) {
  std::uint64_t k = 0, corrupted = 0, truncated = 0, duplicated = 0;
  std::set<std::uint64_t> lost;  // frame numbers the client cannot decode
  Rig rig(
      [&](std::uint64_t, const std::optional<protocol::Message>& m, auto) {
        FaultAction a;
        // Leave the last frames alone: a truncated message at the end would wait for bytes
        // that never come.
        if (!is_range_frame(m)) return a;
        const std::uint64_t number = std::get<protocol::RangeFrame>(*m).frame.number;
        if (number + 2 >= kFrames) return a;
        const std::uint64_t i = k++;
        if (i % 5 == 1) {
          a.kind = FaultAction::Kind::corrupt;
          ++corrupted;
          lost.insert(number);
        } else if (i % 7 == 3) {
          a.kind = FaultAction::Kind::truncate;
          ++truncated;
          lost.insert(number);
        } else if (i % 4 == 0) {
          a.kind = FaultAction::Kind::duplicate;
          ++duplicated;
        }
        return a;
      },
      64);
  ASSERT_TRUE(rig.run());
  ASSERT_TRUE(eventually([&] {
    const NodeStats s = rig.node.stats();
    return s.frames == kFrames && s.frames_delivered == 2 * kFrames &&
           rig.direct.stats().frames == kFrames &&
           rig.client.stats().frames == kFrames - lost.size() + duplicated;
  })) << rig.stats_text();
  const NodeStats ns = rig.node.stats();
  const ClientStats cs = rig.client.stats();
  SCOPED_TRACE(format_stats(ns) + "\n" + format_stats(cs));
  ASSERT_GE(corrupted, 3u);
  ASSERT_GE(truncated, 2u);
  ASSERT_GE(duplicated, 3u);
  // Each corrupted or truncated frame is one rejected message, named; the client carried on.
  EXPECT_EQ(cs.rejected_messages, corrupted + truncated);
  EXPECT_NE(cs.last_error.find("CRC"), std::string::npos) << cs.last_error;
  EXPECT_TRUE(cs.connected);
  std::set<std::uint64_t> got;
  for (const auto& f : rig.log.snapshot()) got.insert(f.frame.number);
  for (std::uint64_t n = 0; n < kFrames; ++n) {
    EXPECT_EQ(got.count(n), lost.count(n) ? 0u : 1u) << "frame " << n;
  }
  // The node delivered everything to both (the proxy read it all); nothing was dropped, and the
  // direct client and the sensor path saw no fault.
  EXPECT_TRUE(books_balance(ns));
  EXPECT_EQ(ns.frames_dropped, 0u);
  EXPECT_EQ(ns.rejected_messages, 0u);
  EXPECT_EQ(rig.direct.stats().rejected_messages, 0u);
  EXPECT_EQ(rig.direct.stats().frame_number_gaps, 0u);
  EXPECT_EQ(ns.incomplete_frames, 0u);
}

TEST(FaultClientLink, StalledReaderIsDroppedForNotWaitedOn) {
  FaultAction stalled;
  stalled.stall = 600ms;  // ~60 slots at speed 4
  // A short queue: the stalled client's frames must be dropped, not buffered.
  Rig rig(fault_at_range_frame(2, stalled), 2);
  ASSERT_TRUE(rig.run());
  ASSERT_TRUE(eventually([&] {
    const NodeStats s = rig.node.stats();
    return s.frames == kFrames && rig.direct.stats().frames == kFrames && books_balance(s) &&
           s.clients_subscribed == 2 &&
           rig.client.stats().frames + rig.client.stats().dropped_by_node == kFrames;
  })) << rig.stats_text();
  const NodeStats ns = rig.node.stats();
  const ClientStats cs = rig.client.stats();
  SCOPED_TRACE(format_stats(ns) + "\n" + format_stats(cs));
  EXPECT_EQ(rig.proxy.stalls, 1u);
  // The direct client lost nothing; the sensor path never waited.
  EXPECT_EQ(rig.direct.stats().frame_number_gaps, 0u);
  EXPECT_EQ(ns.incomplete_frames, 0u);
  EXPECT_EQ(rig.sensor.stats().dropped_messages, 0u);
  // The stalled client: every frame offered to it was delivered or dropped for it and said so.
  EXPECT_EQ(ns.frames_offered, 2 * kFrames);
  EXPECT_EQ(ns.frames_delivered + ns.frames_dropped, 2 * kFrames);
  EXPECT_EQ(cs.frames, ns.frames_delivered - kFrames);
  EXPECT_EQ(cs.frame_number_gaps, cs.dropped_by_node);
  EXPECT_EQ(ns.frames_dropped, cs.dropped_by_node);
}

TEST(FaultClientLink, CutMidFrameTheNodeDiscardsAndTheClientSaysWhy) {
  FaultAction cut;
  cut.kind = FaultAction::Kind::cut;
  Rig rig(fault_at_range_frame(5, cut), 64);
  ASSERT_TRUE(rig.run());
  ASSERT_TRUE(eventually([&] {
    const NodeStats s = rig.node.stats();
    return s.frames == kFrames && rig.direct.stats().frames == kFrames &&
           s.clients_connected == 1 && books_balance(s) && !rig.client.stats().connected;
  })) << rig.stats_text();
  const NodeStats ns = rig.node.stats();
  const ClientStats cs = rig.client.stats();
  SCOPED_TRACE(format_stats(ns) + "\n" + format_stats(cs));
  EXPECT_EQ(rig.proxy.cuts, 1u);
  EXPECT_EQ(cs.frames, 5u);             // frames 0-4; frame 5 was cut in half
  EXPECT_EQ(cs.rejected_messages, 0u);  // half a message at a close is not an error
  EXPECT_FALSE(cs.last_error.empty());
  // The node: the direct client got everything; the cut client's frames were delivered into
  // the proxy's socket or discarded when it went away, never lost from the books.
  EXPECT_EQ(rig.direct.stats().frame_number_gaps, 0u);
  EXPECT_EQ(ns.frames_dropped, 0u);
  EXPECT_GE(ns.frames_offered, kFrames + 6);
  EXPECT_EQ(ns.clients_total, 2u);
  EXPECT_TRUE(rig.node.sensor_status().connected);
}

}  // namespace
}  // namespace fovea::runtime::test
