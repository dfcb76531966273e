// Fault injection on the sensor link: a FaultProxy between the sensor and the node
// truncates, duplicates and reorders sample batches, delays and stalls the stream, cuts the
// connection in the middle of a message, and rewrites messages with NaN / infinite poses and
// timestamps that go backwards or jump. For each: no crash, no hang, the error is counted and
// said, the loop goes on, and the books balance. Loopback only, bounded waits (harness.hpp).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "fault_proxy.hpp"
#include "harness.hpp"

namespace fovea::runtime::test {
namespace {

constexpr double kSpeed = 4.0;
constexpr std::uint64_t kFrames = 24;
constexpr std::uint64_t kCellsPerLine = 450;  // the receiver's grid width: one line's samples

const protocol::SampleBatch* as_batch(const std::optional<protocol::Message>& m) {
  return m ? std::get_if<protocol::SampleBatch>(&*m) : nullptr;
}
const protocol::FrameStart* as_start(const std::optional<protocol::Message>& m) {
  return m ? std::get_if<protocol::FrameStart>(&*m) : nullptr;
}

/// sensor -> proxy -> node -> client, the client logging every frame.
struct Rig {
  explicit Rig(FaultRule rule, std::uint64_t frames = kFrames, double speed = kSpeed,
               FaultRule upstream = nullptr)
      : sensor(scene_source(), sensor_config(speed, frames)),
        proxy(sensor.port(), std::move(rule), std::move(upstream)),
        nc(node_config(proxy.port())),
        node(nc),
        client(logging_client_config(node.port(), log, regions)) {
    node.start();
    client.start();
  }
  /// Starts the sensor once the client is subscribed; false when something never happened.
  bool run() {
    if (!eventually([&] { return node.stats().clients_subscribed == 1; })) return false;
    sensor.start();
    return sensor.wait_finished(120s);
  }
  /// The node's books closed on `frames` slots and the client holds every frame and every
  /// plan's region of interest (the last one reaches it after its frames may have).
  bool settled(std::uint64_t frames) {
    const NodeStats s = node.stats();
    return node_settled(s, frames) && client.stats().frames == frames &&
           regions.size() == s.plans_computed;
  }
  SensorServer sensor;
  FaultProxy proxy;
  NodeConfig nc;
  FoveationNode node;
  FrameLog log;
  RegionLog regions;
  RobotClient client;
};

TEST(FaultSensorLink, TruncatedDuplicatedAndReorderedBatches) {
  std::uint64_t batch = 0;
  std::set<std::uint64_t> truncated_frames;
  std::uint64_t truncated = 0, duplicated = 0, swapped = 0;
  Rig rig([&](std::uint64_t, const std::optional<protocol::Message>& m, auto) {
    FaultAction a;
    const protocol::SampleBatch* b = as_batch(m);
    // Leave the last frame alone: a truncated message there would wait for bytes that never
    // come (the sensor sends nothing after its last frame_end).
    if (!b || b->samples.empty() || b->frame + 1 >= kFrames) return a;
    const std::uint64_t k = batch++;
    const std::uint16_t line = b->samples.front().line;
    if (k % 13 == 5) {
      a.kind = FaultAction::Kind::truncate;  // half a message, then the next one's header
      truncated_frames.insert(b->frame);
      ++truncated;
    } else if (k % 11 == 3) {
      a.kind = FaultAction::Kind::duplicate;
      ++duplicated;
    } else if (k % 7 == 1 && line < 70) {
      a.kind = FaultAction::Kind::swap;  // the next message (a batch of the same frame) first
      ++swapped;
    }
    return a;
  });
  ASSERT_TRUE(rig.run());
  ASSERT_TRUE(eventually([&] { return rig.settled(kFrames); })) << format_stats(rig.node.stats());
  const NodeStats ns = rig.node.stats();
  SCOPED_TRACE(format_stats(ns));
  ASSERT_GT(truncated, 10u);
  ASSERT_GT(duplicated, 10u);
  ASSERT_GT(swapped, 10u);
  EXPECT_EQ(rig.proxy.truncated, truncated);
  // Each truncated batch: one message rejected (its payload CRC covers the next message's
  // bytes), its line missing, and the stream resynchronised at the next message's magic.
  EXPECT_EQ(ns.rejected_messages, truncated);
  EXPECT_NE(ns.last_rejected.find("sensor: "), std::string::npos) << ns.last_rejected;
  EXPECT_NE(ns.last_rejected.find("CRC"), std::string::npos) << ns.last_rejected;
  EXPECT_EQ(ns.missing_samples, truncated * kCellsPerLine);
  EXPECT_EQ(ns.incomplete_frames, truncated_frames.size());
  // Each duplicate: the second copy's samples rejected by the assembler (first copy wins).
  EXPECT_EQ(ns.stray_samples, duplicated * kCellsPerLine);
  // Reordered batches lose nothing; no frame was lost, the link never dropped.
  EXPECT_EQ(ns.frames, kFrames);
  EXPECT_EQ(ns.frames_lost, 0u);
  EXPECT_EQ(ns.sensor_disconnects, 0u);
  EXPECT_TRUE(rig.node.sensor_status().connected);
  // The client got every frame, flagged as the node assembled it.
  const auto frames = rig.log.snapshot();
  ASSERT_EQ(frames.size(), kFrames);
  std::uint64_t incomplete = 0, missing = 0;
  for (const auto& f : frames) {
    incomplete += f.frame.complete ? 0 : 1;
    missing += f.frame.missing_samples;
  }
  EXPECT_EQ(incomplete, truncated_frames.size());
  EXPECT_EQ(missing, truncated * kCellsPerLine);
  // The plans' books hold slot by slot.
  audit_plans(frames, rig.regions.snapshot(), ns, rig.sensor.stats(), rig.nc, rig.sensor.geometry(),
              kFrames);
}

TEST(FaultSensorLink, DelayedAndStalledStreamCostsDeadlinesNotFrames) {
  std::uint64_t ends = 0;
  Rig rig([&](std::uint64_t, const std::optional<protocol::Message>& m, auto) {
    FaultAction a;
    if (m && std::holds_alternative<protocol::FrameEnd>(*m)) {
      const std::uint64_t k = ends++;
      if (k % 4 == 2) a.delay = 40ms;  // a late packet: one slot at speed 4 is 10 ms
      if (k == 9) a.stall = 300ms;     // the reader stalls: ~30 slots' worth at speed 4
    }
    return a;
  });
  ASSERT_TRUE(rig.run());
  ASSERT_TRUE(eventually([&] { return rig.settled(kFrames); })) << format_stats(rig.node.stats());
  const NodeStats ns = rig.node.stats();
  const SensorServerStats ss = rig.sensor.stats();
  SCOPED_TRACE(format_stats(ns) + "\n" + format_stats(ss));
  EXPECT_EQ(rig.proxy.stalls, 1u);
  EXPECT_EQ(rig.proxy.delayed, kFrames / 4);
  // Nothing was lost: the sensor's queue held the stalled data, every frame arrived complete.
  EXPECT_EQ(ss.dropped_messages, 0u);
  EXPECT_EQ(ns.frames, kFrames);
  EXPECT_EQ(ns.incomplete_frames, 0u);
  EXPECT_EQ(ns.rejected_messages, 0u);
  EXPECT_EQ(ns.stray_samples, 0u);
  // Plans the stall made late (how many depends on the machine's load: a lagging simulator is
  // judged at its own pace) are counted as misses on both sides, slot by slot.
  EXPECT_EQ(ns.deadline_misses,
            ns.plans_not_sent_late + ns.plans_rejected_late + ns.attention_drops);
  audit_plans(rig.log.snapshot(), rig.regions.snapshot(), ns, ss, rig.nc, rig.sensor.geometry(),
              kFrames);
}

TEST(FaultSensorLink, CutMidMessageTheNodeReconnectsAndCarriesOn) {
  // A sensor that outlasts the test (at the paper's real-time pace): the test stops it once the
  // node is back and has assembled 10 more frames, however long the reconnection took.
  constexpr std::uint64_t kEndless = 5000;
  constexpr std::uint64_t kNotYet = std::numeric_limits<std::uint64_t>::max();
  // The cut: in the batch of line 40 of frame 4, or of the first frame after it that streams
  // (a slot that begins before the node's link is up passes unscanned, so the frames streamed
  // need not start at 0: counting batches from the first one cut a frame other than frame 4).
  std::atomic<std::uint64_t> cut_frame{kNotYet};
  Rig rig(
      [&](std::uint64_t, const std::optional<protocol::Message>& m, auto) {
        FaultAction a;
        const protocol::SampleBatch* b = as_batch(m);
        if (b && !b->samples.empty() && b->frame >= 4 && b->samples.front().line == 40 &&
            cut_frame.load() == kNotYet) {
          cut_frame = b->frame;
          a.kind = FaultAction::Kind::cut;
        }
        return a;
      },
      kEndless, 1.0);
  ASSERT_TRUE(eventually([&] { return rig.node.stats().clients_subscribed == 1; }));
  rig.sensor.start();
  ASSERT_TRUE(eventually([&] { return rig.node.stats().sensor_connects == 1; }));
  ASSERT_TRUE(eventually([&] { return rig.node.stats().sensor_connects == 2; }, 60000ms))
      << format_stats(rig.node.stats());
  const std::uint64_t at_reconnect = rig.node.stats().frames;
  ASSERT_TRUE(eventually([&] { return rig.node.stats().frames >= at_reconnect + 10; }, 60000ms));
  rig.sensor.stop();
  // Settle: the link is down, every frame assembled reached the client, every plan answered or
  // counted as unlinked.
  ASSERT_TRUE(eventually([&] {
    const NodeStats s = rig.node.stats();
    return !s.sensor.connected && rig.client.stats().frames == s.frames &&
           s.frames_offered == s.frames_delivered + s.frames_dropped + s.frames_discarded &&
           s.plans_computed + s.attention_drops == s.uniform_frames &&
           s.plans_sent + s.plans_not_sent_late + s.plans_not_sent_unlinked == s.plans_computed;
  })) << format_stats(rig.node.stats());
  const NodeStats ns = rig.node.stats();
  const SensorServerStats ss = rig.sensor.stats();
  SCOPED_TRACE(format_stats(ns) + "\n" + format_stats(ss));
  EXPECT_EQ(rig.proxy.cuts, 1u);
  EXPECT_EQ(rig.proxy.connections, 2u);
  EXPECT_EQ(ns.sensor_connects, 2u);
  EXPECT_EQ(ss.controllers_accepted, 2u);  // the sensor took the node back
  EXPECT_EQ(ns.rejected_messages, 0u);     // a half message at a cut is never an error
  const auto frames = rig.log.snapshot();
  ASSERT_GT(frames.size(), 5u);
  // The frame cut short was kept and flagged: lines 0-39 arrived, 40-79 are missing.
  ASSERT_NE(cut_frame.load(), kNotYet);
  const auto cut = std::find_if(frames.begin(), frames.end(),
                                [&](const auto& f) { return f.frame.number == cut_frame.load(); });
  ASSERT_NE(cut, frames.end()) << "frame " << cut_frame.load() << " (cut) not at the client";
  EXPECT_FALSE(cut->frame.complete);
  EXPECT_EQ(cut->frame.missing_samples, 40u * kCellsPerLine);
  EXPECT_GE(ns.incomplete_frames, 1u);
  EXPECT_LE(ns.incomplete_frames, 2u);  // and the one the final stop may have cut short
  // Every slot from the first assembled to the newest is accounted for: assembled, or lost
  // while the node was away.
  EXPECT_EQ(ns.frames + ns.frames_lost,
            frames.back().frame.number - frames.front().frame.number + 1);
  EXPECT_EQ(frames.size(), ns.frames);
  EXPECT_GE(ns.frames, at_reconnect + 10);
}

TEST(FaultSensorLink, NonFinitePosesAreRejectedNamedAndCountedAsLostFrames) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  Rig rig([&](std::uint64_t, const std::optional<protocol::Message>& m, auto) {
    FaultAction a;
    const protocol::FrameStart* s = as_start(m);
    if (!s || (s->info.frame != 6 && s->info.frame != 9)) return a;
    protocol::FrameStart bad = *s;
    StampedPose pose;
    pose.world_from_sensor = Pose::Identity();
    if (s->info.frame == 6) {
      pose.world_from_sensor.translation() = Eigen::Vector3d(nan, 0, 0);
    } else {
      pose.time_s = inf;
    }
    bad.info.odometry = pose;
    return rewrite(protocol::Message{bad});
  });
  ASSERT_TRUE(rig.run());
  ASSERT_TRUE(eventually([&] {
    const NodeStats s = rig.node.stats();
    return s.frames == kFrames - 2 && rig.client.stats().frames == kFrames - 2 &&
           s.plans_acked + s.plans_rejected == s.plans_sent &&
           s.plans_computed + s.attention_drops == s.uniform_frames;
  })) << format_stats(rig.node.stats());
  const NodeStats ns = rig.node.stats();
  SCOPED_TRACE(format_stats(ns));
  EXPECT_EQ(rig.proxy.rewritten, 2u);
  EXPECT_EQ(ns.rejected_messages, 2u);
  EXPECT_NE(ns.last_rejected.find("frame_start"), std::string::npos) << ns.last_rejected;
  EXPECT_NE(ns.last_rejected.find("odometry"), std::string::npos) << ns.last_rejected;
  // Books: the two frames are counted as lost, their samples as stray; the rest arrived whole.
  EXPECT_EQ(ns.frames_lost, 2u);
  EXPECT_EQ(ns.frames + ns.frames_lost, kFrames);
  EXPECT_EQ(ns.stray_samples, 2u * 80u * kCellsPerLine);
  EXPECT_EQ(ns.incomplete_frames, 0u);
  EXPECT_EQ(ns.uniform_frames, kFrames / 2 - 1);  // frame 6 was uniform
  EXPECT_TRUE(rig.node.sensor_status().connected);
  std::set<std::uint64_t> numbers;
  for (const auto& f : rig.log.snapshot()) numbers.insert(f.frame.number);
  EXPECT_EQ(numbers.count(6), 0u);
  EXPECT_EQ(numbers.count(9), 0u);
  EXPECT_EQ(numbers.size(), kFrames - 2);
  EXPECT_EQ(rig.client.stats().frame_number_gaps, 2u);
}

TEST(FaultSensorLink, TimestampsThatGoBackwardsOrJumpDoNotStopTheLoop) {
  Rig rig([&](std::uint64_t, const std::optional<protocol::Message>& m, auto) {
    FaultAction a;
    const protocol::SampleBatch* b = as_batch(m);
    if (!b || (b->frame != 8 && b->frame != 12)) return a;
    protocol::SampleBatch bad = *b;
    // Frame 8: every sample 100 s in the past; frame 12: 1000 s in the future.
    for (auto& s : bad.samples) s.time_s += b->frame == 8 ? -100.0 : 1000.0;
    return rewrite(protocol::Message{bad});
  });
  ASSERT_TRUE(rig.run());
  ASSERT_TRUE(eventually([&] { return rig.settled(kFrames); })) << format_stats(rig.node.stats());
  const NodeStats ns = rig.node.stats();
  const SensorServerStats ss = rig.sensor.stats();
  SCOPED_TRACE(format_stats(ns) + "\n" + format_stats(ss));
  EXPECT_EQ(rig.proxy.rewritten, 2u * 80u);
  // The samples are kept (the sensor's timestamps are its own business) and every frame is
  // whole; the node says which batches had a clock out of their slot, and does not take them
  // as the sensor clock (frame 12's would make its plan look 1000 s late).
  EXPECT_EQ(ns.clock_anomalies, 2u * 80u);
  EXPECT_EQ(ns.frames, kFrames);
  EXPECT_EQ(ns.incomplete_frames, 0u);
  EXPECT_EQ(ns.stray_samples, 0u);
  EXPECT_EQ(ns.rejected_messages, 0u);
  const auto regions = rig.regions.snapshot();
  audit_plans(rig.log.snapshot(), regions, ns, ss, rig.nc, rig.sensor.geometry(), kFrames);
}

TEST(FaultSensorLink, CorruptedPlansAreRejectedByTheSensorAndTheLoopGoesOn) {
  std::uint64_t plans = 0, corrupted = 0;
  const FaultRule pass = [](std::uint64_t, const std::optional<protocol::Message>&, auto) {
    return FaultAction{};
  };
  Rig rig(pass, kFrames, kSpeed,
          [&](std::uint64_t, const std::optional<protocol::Message>& m, auto) {
            FaultAction a;
            if (m && std::holds_alternative<protocol::MirrorPlanMessage>(*m) && plans++ % 3 == 1) {
              a.kind = FaultAction::Kind::corrupt;  // on its way to the sensor
              ++corrupted;
            }
            return a;
          });
  ASSERT_TRUE(rig.run());
  ASSERT_TRUE(eventually([&] {
    const NodeStats s = rig.node.stats();
    return s.frames == kFrames && s.plans_computed + s.attention_drops == s.uniform_frames &&
           s.plans_sent + s.plans_not_sent_late + s.plans_not_sent_unlinked == s.plans_computed &&
           s.plans_acked + s.plans_rejected + corrupted == s.plans_sent &&
           rig.client.stats().frames == kFrames;
  })) << format_stats(rig.node.stats())
      << "\n"
      << format_stats(rig.sensor.stats());
  const NodeStats ns = rig.node.stats();
  const SensorServerStats ss = rig.sensor.stats();
  SCOPED_TRACE(format_stats(ns) + "\n" + format_stats(ss));
  ASSERT_GE(corrupted, 2u);
  // The sensor rejected each corrupted plan by its CRC and kept the controller; the node's
  // unanswered plans are exactly those; the slots they were for were scanned uniform.
  EXPECT_EQ(ss.rejected_messages, corrupted);
  EXPECT_EQ(ss.plans_received, ns.plans_sent - corrupted);
  EXPECT_EQ(ss.controllers_accepted, 1u);
  EXPECT_EQ(ns.sensor_disconnects, 0u);
  EXPECT_EQ(ss.zoomed_with_plan + ss.deadline_misses + ss.startup_fallbacks, kFrames / 2);
  EXPECT_EQ(ns.zoomed_with_plan, ss.zoomed_with_plan);
  EXPECT_EQ(ns.frames, kFrames);
  EXPECT_EQ(ns.incomplete_frames, 0u);
}

}  // namespace
}  // namespace fovea::runtime::test
