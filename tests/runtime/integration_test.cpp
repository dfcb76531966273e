// Sensor, node and robot client on ephemeral loopback ports, 200 frames at an accelerated clock
// (the paper's Figure 3 over TCP): the zoomed frames are scanned with exactly the plans attention
// and the planner make from the uniform frames the client also received, every slot scanned
// without a plan is a deadline miss counted by cause on the node and on the sensor, and every
// count adds up. How many deadlines are met is measured by benchmarks/runtime.sh, not here.

#include <atomic>
#include <gtest/gtest.h>

#include "harness.hpp"

namespace fovea::runtime::test {
namespace {

constexpr std::uint64_t kFrames = 200;
constexpr double kSpeed = 4.0;  // 100 frames/s nominal; the simulator sets the pace (harness.hpp)

// Everything a sensor of `frames` slots sent has reached the node and the client (none dropped
// on the way: the tests size the client queue for the run), and every plan is answered.
bool everything_arrived(const NodeStats& s, const ClientStats& c, std::uint64_t frames) {
  return node_settled(s, frames) && s.frames_offered == frames &&
         s.frames_delivered + s.frames_dropped == frames && c.frames == s.frames_delivered &&
         c.regions == s.plans_computed && c.saliency_maps == s.plans_computed;
}

// A node on `nc` and a robot client subscribed to it that logs every frame and region.
struct NodeAndClient {
  explicit NodeAndClient(const NodeConfig& nc)
      : node(nc), client(logging_client_config(node.port(), log, regions)) {}
  FoveationNode node;
  FrameLog log;
  RegionLog regions;
  RobotClient client;
};

// Starts the node and the client (subscribed before frame 0 exists: the sensor listens from
// construction but streams only once started), streams the sensor's whole session of `frames`
// slots, waits until everything arrived (held: whether it did), and stops all three.
void close_the_loop(SensorServer& sensor, NodeAndClient& rig, std::uint64_t frames, bool& held) {
  FoveationNode& node = rig.node;
  RobotClient& client = rig.client;
  node.start();
  client.start();
  ASSERT_TRUE(eventually([&] { return node.stats().clients_subscribed == 1; }));
  sensor.start();
  ASSERT_TRUE(node.wait_connected(20s)) << node.sensor_status().last_error;
  ASSERT_TRUE(sensor.wait_finished(120s));
  held = eventually([&] { return everything_arrived(node.stats(), client.stats(), frames); });
  client.stop();
  node.stop();
  sensor.stop();
}

TEST(RuntimeIntegration, ThreeProgramsCloseTheLoopOverTcp) {
  const SensorServerConfig sc = sensor_config(kSpeed, kFrames);  // speed capped under TSan
  SensorServer sensor(scene_source(), sc);
  const ScanGeometry geometry = sensor.geometry();
  NodeConfig nc = node_config(sensor.port());
  nc.client_queue_frames = 256;  // holds the whole run: the node never has to drop for it
  // The observer (fovea node --http's viewer) sees every uniform frame with its saliency and
  // plan, and every zoomed frame.
  std::atomic<std::uint64_t> seen_uniform{0}, seen_zoomed{0}, seen_bad{0};
  nc.observer = [&](const NodeObservation& o) {
    if (o.frame == nullptr || o.geometry == nullptr) {
      ++seen_bad;
    } else if (o.frame->kind == FrameKind::uniform) {
      const bool whole = o.saliency != nullptr && o.plan != nullptr &&
                         o.saliency->saliency.rows == o.frame->height() &&
                         o.plan_target == o.frame->number + 3;
      ++(whole ? seen_uniform : seen_bad);
    } else {
      ++(o.saliency == nullptr ? seen_zoomed : seen_bad);
    }
  };
  NodeAndClient rig(nc);
  // Everything the sensor sent reaches the node and the client; every plan is answered.
  bool settled = false;
  close_the_loop(sensor, rig, kFrames, settled);
  if (HasFatalFailure()) return;

  const SensorServerStats ss = sensor.stats();
  const NodeStats ns = rig.node.stats();
  const ClientStats cs = rig.client.stats();
  SCOPED_TRACE(format_stats(ss) + "\n" + format_stats(ns) + "\n" + format_stats(cs));
  ASSERT_TRUE(settled);
  EXPECT_EQ(seen_uniform.load(), ns.plans_computed);
  EXPECT_EQ(seen_zoomed.load(), ns.zoomed_frames);
  EXPECT_EQ(seen_bad.load(), 0u);

  // Sensor: every slot streamed, nothing dropped or rejected, one controller.
  EXPECT_EQ(ss.slots, kFrames);
  EXPECT_EQ(ss.frames_streamed, kFrames);
  EXPECT_EQ(ss.samples_sent, kFrames * 80 * 450);
  EXPECT_EQ(ss.dropped_messages, 0u);
  EXPECT_EQ(ss.rejected_messages, 0u);
  EXPECT_EQ(ss.controllers_accepted, 1u);
  EXPECT_EQ(ss.plans_received, ns.plans_sent);
  EXPECT_EQ(ss.plans_accepted, ns.plans_acked);
  EXPECT_EQ(ss.plans_rejected, ns.plans_rejected);
  EXPECT_EQ(ss.plan_latency_ms.count, ss.plans_accepted);

  // Node: every frame assembled, complete; every uniform frame planned or counted as dropped.
  EXPECT_EQ(ns.frames, kFrames);
  EXPECT_EQ(ns.uniform_frames, kFrames / 2);
  EXPECT_EQ(ns.zoomed_frames, kFrames / 2);
  EXPECT_EQ(ns.incomplete_frames, 0u);
  EXPECT_EQ(ns.stray_samples, 0u);
  EXPECT_EQ(ns.rejected_messages, 0u);
  EXPECT_EQ(ns.plans_computed + ns.attention_drops, kFrames / 2);
  EXPECT_EQ(ns.plans_computed, ns.plans_sent + ns.plans_not_sent_late);
  EXPECT_EQ(ns.plans_acked + ns.plans_rejected, ns.plans_sent);
  EXPECT_EQ(ns.receiver_ms.count, kFrames);
  EXPECT_EQ(ns.attention_ms.count, ns.plans_computed);
  EXPECT_EQ(ns.control_cycle_ms.count + 1, ns.plans_sent);  // one cycle between two plans
  // The sensor-control cycle is one uniform/zoomed pair: 80 ms of sensor time, 20 ms of wall
  // time at speed 4. The sensor never streams ahead of its clock (it can only lag), so the
  // mean over the run cannot be shorter, whatever the load.
  ASSERT_TRUE(ns.control_cycle_ms.mean_ms);
  EXPECT_GE(*ns.control_cycle_ms.mean_ms, 80.0 / sc.speed * 0.9);

  // Client: received every frame (its queue holds the run), numbers contiguous; books balance.
  EXPECT_EQ(cs.frames, kFrames);
  EXPECT_EQ(ns.frames_dropped, 0u);
  EXPECT_EQ(ns.frames_discarded, 0u);
  EXPECT_EQ(cs.frames, ns.frames_delivered);
  EXPECT_EQ(ns.frames_offered, ns.frames_delivered + ns.frames_dropped + ns.frames_discarded);
  EXPECT_EQ(cs.dropped_by_node, 0u);
  EXPECT_EQ(cs.frame_number_gaps, 0u);
  EXPECT_EQ(cs.incomplete_frames, 0u);
  EXPECT_EQ(cs.rejected_messages, 0u);
  EXPECT_EQ(cs.saliency_maps, ns.plans_computed);
  EXPECT_EQ(cs.regions, ns.plans_computed);
  EXPECT_EQ(cs.latency_ms.count, cs.frames);

  const auto frames = rig.log.snapshot();
  for (const auto& m : frames) {
    EXPECT_TRUE(m.frame.complete);
    EXPECT_EQ(m.input.input_id, 0u);
  }
  // The zoomed frames were scanned with the plans made from the client's own uniform frames, and
  // every other slot is a miss both sides counted (see audit_plans).
  const std::uint64_t with_plan =
      audit_plans(frames, rig.regions.snapshot(), ns, ss, nc, geometry, kFrames);
  // The loop closed: with a budget of two simulator scans per plan (harness.hpp), at least half
  // of the 99 plannable slots got their plan.
  EXPECT_GE(with_plan, (kFrames / 2 - 1) / 2);
  // Reported (--gtest_output=xml), not judged: how the deadlines fared on this machine's load.
  RecordProperty("zoomed_with_plan", static_cast<int>(with_plan));
  RecordProperty("deadline_misses", static_cast<int>(ns.deadline_misses));
  RecordProperty("sensor_max_lag_ms", static_cast<int>(ss.max_lag_ms));
}

// Zoom refinement in the node: each uniform frame's job carries the zoomed frame before it, the
// plans end their bands where those zoomed frames saw the robot's edges, and every plan is
// still exactly what the loop's refiner makes when replayed on the frames the client received.
TEST(RuntimeIntegration, ZoomRefinementInTheNodeReplaysExactly) {
  constexpr std::uint64_t kShort = 60;
  const SensorServerConfig sc = sensor_config(kSpeed, kShort);
  SensorServer sensor(scene_source(), sc);
  const ScanGeometry geometry = sensor.geometry();
  NodeConfig nc = node_config(sensor.port());
  nc.client_queue_frames = 128;
  nc.loop.refine.enabled = true;
  NodeAndClient rig(nc);
  bool settled = false;
  close_the_loop(sensor, rig, kShort, settled);
  if (HasFatalFailure()) return;
  const NodeStats ns = rig.node.stats();
  SCOPED_TRACE(format_stats(ns));
  ASSERT_TRUE(settled);
  const std::uint64_t with_plan =
      audit_plans(rig.log.snapshot(), rig.regions.snapshot(), ns, sensor.stats(), nc, geometry,
                  kShort);
  EXPECT_GE(with_plan, (kShort / 2 - 1) / 2);
  // The robot of scene 0 is in view from the start and its top edge stands against the wall.
  EXPECT_GT(ns.plans_refined, 0u);
  RecordProperty("plans_refined", static_cast<int>(ns.plans_refined));
}


// Immediate steering in the node: each uniform frame's candidate for the very next zoomed frame
// is sent when the flyback window leaves time for it, else the pipelined plan steers that frame.
// How many are on time is the benchmark's business; here every candidate is accounted for once,
// and the zoomed frames scanned with a candidate are exactly the ones the sensor accepted.
TEST(RuntimeIntegration, ImmediateSteeringAccountsForEveryCandidate) {
  constexpr std::uint64_t kShort = 60;
  loop::SourceSpec spec = loop::resolve_source("0");
  spec.scanner.flyback_s = 0.008;  // the window, sensor time
  SensorServer sensor(loop::make_source(spec), sensor_config(1.0, kShort));
  NodeConfig nc = node_config(sensor.port());
  nc.client_queue_frames = 128;
  nc.loop.steering = loop::Steering::immediate;
  NodeAndClient rig(nc);
  bool settled = false;
  close_the_loop(sensor, rig, kShort, settled);
  if (HasFatalFailure()) return;
  const NodeStats ns = rig.node.stats();
  const ClientStats cs = rig.client.stats();
  SCOPED_TRACE(format_stats(ns) + "\n" + format_stats(cs));
  ASSERT_TRUE(settled);
  EXPECT_EQ(ns.immediate_unanswered, 0u);
  EXPECT_EQ(ns.immediate_on_time + ns.immediate_fell_back + ns.immediate_missed,
            ns.plans_computed);
  EXPECT_EQ(cs.regions_immediate, ns.immediate_on_time + ns.immediate_missed);
  std::uint64_t scanned_immediate = 0;
  for (const auto& m : rig.log.snapshot()) {
    if (m.frame.kind != FrameKind::zoomed || m.frame.plan_fallback) continue;
    const std::int64_t source = m.frame.plan.source_uniform_frame;
    EXPECT_TRUE(source == static_cast<std::int64_t>(m.frame.number) - 1 ||
                source == static_cast<std::int64_t>(m.frame.number) - 3)
        << "zoomed frame " << m.frame.number << " from uniform frame " << source;
    if (source == static_cast<std::int64_t>(m.frame.number) - 1) ++scanned_immediate;
  }
  EXPECT_EQ(scanned_immediate, ns.immediate_on_time);
  RecordProperty("immediate_on_time", static_cast<int>(ns.immediate_on_time));
}

}  // namespace
}  // namespace fovea::runtime::test
