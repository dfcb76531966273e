// Sensor, node and robot client on ephemeral loopback ports, 240 frames at an accelerated clock
// (the paper's Figure 3 over TCP): plans reach the sensor before their deadlines, the zoomed
// frames are scanned with exactly the plans attention and the planner make from the uniform
// frames the client also received, and every count adds up.

#include <gtest/gtest.h>

#include "fovea/attention/attention.hpp"
#include "fovea/planner/planner.hpp"
#include "harness.hpp"

namespace fovea::runtime::test {
namespace {

constexpr std::uint64_t kFrames = 240;
constexpr double kSpeed = 4.0;  // 100 frames/s: 4 M sample slots/s, a 20 ms plan budget

TEST(RuntimeIntegration, ThreeProgramsCloseTheLoopOverTcp) {
  // The sensor listens from construction but streams only once started: the client subscribes
  // before frame 0 exists.
  SensorServer sensor(scene_source(), sensor_config(kSpeed, kFrames));
  const ScanGeometry geometry = sensor.geometry();
  NodeConfig nc = node_config(sensor.port());
  FoveationNode node(nc);
  FrameLog log;
  ClientConfig cc = client_config(node.port());
  cc.on_frame = log.callback();
  RobotClient client(cc);
  node.start();
  client.start();
  ASSERT_TRUE(eventually([&] { return node.stats().clients_connected == 1; }));
  std::this_thread::sleep_for(50ms);  // the subscribe message follows the connection at once
  sensor.start();
  ASSERT_TRUE(node.wait_connected(5s)) << node.sensor_status().last_error;
  ASSERT_TRUE(sensor.wait_finished(30s));
  // Everything the sensor sent reaches the node and the client.
  ASSERT_TRUE(eventually([&] { return node.stats().frames == kFrames; }));
  ASSERT_TRUE(eventually([&] {
    const auto s = node.stats();
    return client.stats().frames == s.frames_delivered &&
           s.frames_offered == s.frames_delivered + s.frames_dropped;
  }));
  client.stop();
  node.stop();
  sensor.stop();

  const SensorServerStats ss = sensor.stats();
  const NodeStats ns = node.stats();
  const ClientStats cs = client.stats();
  SCOPED_TRACE(format_stats(ss) + "\n" + format_stats(ns) + "\n" + format_stats(cs));

  // Sensor: every slot streamed, no plan late, every zoomed slot after the first plan had one.
  EXPECT_EQ(ss.slots, kFrames);
  EXPECT_EQ(ss.frames_streamed, kFrames);
  EXPECT_EQ(ss.samples_sent, kFrames * 80 * 450);
  EXPECT_EQ(ss.plans_late, 0u);
  EXPECT_EQ(ss.plans_rejected, 0u);
  EXPECT_EQ(ss.rejected_messages, 0u);
  EXPECT_EQ(ss.controllers_accepted, 1u);
  // Pipeline depth 1: the first plan (from uniform frame 0) steers zoomed frame 3, so frame 1
  // is the one start-up fallback.
  EXPECT_EQ(ss.startup_fallbacks, 1u);
  // Misses are counted on both sides, for the same slots.
  EXPECT_EQ(ss.deadline_misses, ns.deadline_misses);
  EXPECT_LE(ns.deadline_misses, 2u) << "the loop could not keep a 20 ms budget";
  EXPECT_EQ(ss.zoomed_with_plan + ss.deadline_misses + ss.startup_fallbacks, kFrames / 2);
  EXPECT_EQ(ss.plan_latency_ms.count, ss.plans_accepted);

  // Node: every frame assembled, complete; plans sent and acknowledged.
  EXPECT_EQ(ns.frames, kFrames);
  EXPECT_EQ(ns.uniform_frames, kFrames / 2);
  EXPECT_EQ(ns.incomplete_frames, 0u);
  EXPECT_EQ(ns.stray_samples, 0u);
  EXPECT_EQ(ns.rejected_messages, 0u);
  EXPECT_EQ(ns.plans_computed, kFrames / 2);
  EXPECT_EQ(ns.plans_acked, ns.plans_sent);
  EXPECT_EQ(ns.plans_rejected, 0u);
  EXPECT_EQ(ns.zoomed_with_plan, ss.zoomed_with_plan);
  EXPECT_EQ(ns.zoomed_fallback, ss.deadline_misses + ss.startup_fallbacks);
  EXPECT_EQ(ns.receiver_ms.count, kFrames);
  EXPECT_EQ(ns.attention_ms.count, kFrames / 2);
  EXPECT_GE(ns.control_cycle_ms.count, ns.plans_sent - 1);
  // The sensor-control cycle is one uniform/zoomed pair: 80 ms of sensor time, 20 ms of wall
  // time at this speed when the simulator keeps up (on a loaded machine it lags and catches up,
  // so only the mean over the run is pinned: the run's length over the plans sent).
  ASSERT_TRUE(ns.control_cycle_ms.mean_ms);
  EXPECT_GE(*ns.control_cycle_ms.mean_ms, 80.0 / kSpeed * 0.9);

  // Client: received = delivered (+ dropped, none with this queue), numbers contiguous.
  EXPECT_EQ(cs.frames, ns.frames_delivered);
  EXPECT_EQ(ns.frames_offered, ns.frames_delivered + ns.frames_dropped + ns.frames_discarded);
  EXPECT_EQ(cs.dropped_by_node, ns.frames_dropped);
  EXPECT_EQ(cs.frames + cs.dropped_by_node, kFrames);
  EXPECT_EQ(cs.frame_number_gaps, cs.dropped_by_node);
  EXPECT_EQ(cs.rejected_messages, 0u);
  EXPECT_EQ(cs.saliency_maps, kFrames / 2);
  EXPECT_EQ(cs.regions, kFrames / 2);
  EXPECT_EQ(cs.latency_ms.count, cs.frames);

  // The zoomed frames were scanned with the plans made from the client's own uniform frames:
  // replay attention and the planner on them and compare line by line.
  const auto frames = log.snapshot();
  ASSERT_EQ(frames.size(), kFrames);
  auto attention = attention::make_attention(nc.loop.attention);
  auto planner = planner::make_planner(nc.loop.planner);
  std::map<std::uint64_t, MirrorPlan> expected;  // zoomed frame -> plan
  std::uint64_t sequence = 1, checked = 0;
  for (const auto& m : frames) {
    const Frame& f = m.frame;
    EXPECT_EQ(f.kind, kind_of_frame(f.number));
    EXPECT_TRUE(f.complete);
    EXPECT_EQ(f.height(), geometry.lines_per_frame());
    EXPECT_EQ(m.input.input_id, 0u);
    if (f.kind == FrameKind::uniform) {
      const SaliencyMap map = attention->process(f);
      expected[loop::plan_target_frame(f.number, nc.loop.pipeline_depth)] =
          planner->plan(map, geometry, sequence++).plan;
      continue;
    }
    if (f.plan_fallback) continue;
    const auto it = expected.find(f.number);
    ASSERT_NE(it, expected.end()) << "zoomed frame " << f.number;
    EXPECT_EQ(f.plan.source_uniform_frame, static_cast<std::int64_t>(f.number) - 3);
    EXPECT_EQ(f.plan.sequence, it->second.sequence);
    ASSERT_EQ(f.plan.elevation_rad.size(), it->second.elevation_rad.size());
    for (std::size_t l = 0; l < f.plan.elevation_rad.size(); ++l) {
      EXPECT_NEAR(f.plan.elevation_rad[l], it->second.elevation_rad[l], 1e-12);
      EXPECT_NEAR(f.row_elevation_rad[l], it->second.elevation_rad[l], 1e-6);
    }
    ++checked;
  }
  EXPECT_EQ(checked, ss.zoomed_with_plan);
  EXPECT_GE(checked, kFrames / 2 - 3);
}

}  // namespace
}  // namespace fovea::runtime::test
