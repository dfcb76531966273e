#pragma once
// `fovea node`: the foveation system (paper Figure 1, violet; Figure 3) between a sensor and any
// number of robot clients.
//
// Threads (paper Section 3: "multi-threading, queues and latency hiding"):
//   receiver   Asio thread of the sensor link: connects (with backoff, again after the sensor
//              goes away), decodes, assembles frames with receiver::FrameAssembler, sends
//              plans. A frame cut short (the sensor vanished, samples lost) is finished,
//              flagged incomplete and passed on like any other.
//   attention  takes uniform frames from a bounded queue (latest wins: when attention falls
//              behind, the older frame is dropped and its plan counted as a deadline miss),
//              runs the foveation step (loop/foveation_step.hpp: refinement, attention,
//              plans, the user's band), hands the plans to the receiver thread, saliency and
//              region of interest to the clients.
//   clients    Asio thread of the robot link: accepts clients, answers their input, and
//              writes to each from its own bounded latest-wins queue of client_queue_frames
//              frames: a client that reads slowly or not at all has its oldest queued frames
//              dropped and counted, and never delays the sensor path or other clients.
//              A client gets every uniform frame before its saliency map and region of
//              interest.
//
// Deadline (paper Section 3: 80 ms at 25 Hz). The plan from uniform frame u steers zoomed
// frame plan_target_frame(u, pipeline_depth) and must reach the sensor before that slot's
// first line (after the flyback). With immediate steering the foveation step also makes a
// candidate for zoomed frame u + 1, judged the same way against that frame's first line: it
// is sent when in time, else the pipelined plan already sent for u + 1 steers it. Just before sending, the receiver thread estimates the sensor clock (the newest
// sample time plus the wall time since it arrived, times the sensor's pace) and the wall time
// left before that slot; when less than plan_margin_ms would remain, the plan is not sent and a
// deadline miss counted (the sensor counts the same slot as a miss when it scans it uniform).
// The pace is the sensor's speed while it keeps its clock, and the pace it was observed to keep
// over the last frames while it lags (a simulator slower than its --speed starts every slot
// late; judged at its nominal speed, plans with ample time left would not be sent).
//
// User input is validated on the client thread (decide_steering), answered at once, and
// applied by the attention thread from the next uniform frame it processes; every frame sent
// reports the input in force.
//
// Thread safety: all public functions may be called from any thread.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "fovea/loop/foveation_loop.hpp"
#include "fovea/runtime/endpoint.hpp"
#include "fovea/runtime/stats.hpp"

namespace fovea::runtime {

/// What the node saw, for an observer (the live viewer of `fovea node --http`). Pointers are
/// valid only during the call.
struct NodeObservation {
  const Frame* frame = nullptr;
  const ScanGeometry* geometry = nullptr;
  const SaliencyMap* saliency = nullptr;      ///< uniform frames: the attention's map
  const planner::PlanResult* plan = nullptr;  ///< uniform frames: the plan made from it
  std::uint64_t plan_target = 0;              ///< uniform frames: the zoomed frame it steers
  double attention_ms = 0.0;                  ///< uniform frames
  double planner_ms = 0.0;                    ///< uniform frames
};

struct NodeConfig {
  Endpoint sensor{"127.0.0.1", 0};  ///< where the sensor listens (port required)
  Endpoint listen{"127.0.0.1", 0};  ///< for clients; port 0: ephemeral
  std::string name = "fovea-node";
  loop::LoopConfig loop;  ///< receiver, attention, planner, refinement, steering, pipeline depth
  double plan_margin_ms = 1.0;          ///< wall time a plan must have left to be sent, [0, 1000]
  std::size_t client_queue_frames = 4;  ///< per client, [1, 1024]
  std::size_t attention_queue_frames = 2;  ///< [1, 64]
  bool reconnect = true;                   ///< reconnect to the sensor when it goes away
  double reconnect_initial_s = 0.05;       ///< first backoff, doubled per failure, (0, 60]
  double reconnect_max_s = 2.0;            ///< [reconnect_initial_s, 600]
  /// SCHED_FIFO priority of the deadline path, [0, kMaxRealtimePriority]: the receiver and
  /// attention threads run at it, the client thread one below (at least 1); 0: ordinary
  /// scheduling. Needs privilege; when refused the node runs on and says why
  /// (NodeStats::realtime_error). fovea/runtime/scheduling.hpp.
  int realtime_priority = 0;
  /// Optional observer: called on the attention thread for every uniform frame after planning
  /// (frame, saliency, plan) and on the receiver thread for every zoomed frame (frame only).
  /// It must be quick, thread-safe and must not throw (an exception is caught and ignored);
  /// it runs on the real-time path, so hand the work to another thread (the viewer's publish
  /// is latest-wins and never blocks).
  std::function<void(const NodeObservation&)> observer;
  /// Throws ConfigError naming "node.<field>" (or the loop's field) and its allowed range.
  void validate() const;
};

/// The sensor link as the node sees it.
struct SensorLinkStatus {
  bool connected = false;      ///< connected and accepted as controller
  std::uint64_t connects = 0;  ///< successful controller sessions
  std::string last_error;      ///< why the last attempt or session ended ("" when none)
  bool refused = false;        ///< the sensor refused control (another node controls it)
};

struct NodeStats {
  // frames
  std::uint64_t frames = 0;  ///< assembled (uniform + zoomed)
  std::uint64_t uniform_frames = 0;
  std::uint64_t zoomed_frames = 0;
  std::uint64_t incomplete_frames = 0;
  std::uint64_t missing_samples = 0;
  std::uint64_t zoomed_with_plan = 0;  ///< zoomed frames the sensor scanned with our plan
  std::uint64_t zoomed_fallback = 0;   ///< zoomed frames scanned uniform
  // plans and deadlines
  std::uint64_t plans_computed = 0;  ///< = sent + not_sent_late + not_sent_unlinked
  std::uint64_t plans_sent = 0;
  /// Plans with at least one band end placed by zoom refinement (loop.refine.enabled).
  std::uint64_t plans_refined = 0;
  /// Computed for a sensor session that had ended before the plan could go out (the sensor
  /// went away): not sent, not a deadline miss (no slot of a live sensor awaited it).
  std::uint64_t plans_not_sent_unlinked = 0;
  std::uint64_t plans_acked = 0;
  std::uint64_t plans_rejected = 0;   ///< by the sensor, any reason
  std::uint64_t deadline_misses = 0;  ///< not sent (late) + rejected late + attention drops
  std::uint64_t plans_not_sent_late = 0;
  std::uint64_t plans_rejected_late = 0;
  std::uint64_t attention_drops = 0;  ///< uniform frames dropped before attention
  /// Immediate steering (loop.steering): each uniform frame's candidate for the very next zoomed
  /// frame, judged against the time left before that frame's first line (the flyback window).
  /// The counts above are of the pipelined plans, which are also the fallbacks.
  std::uint64_t immediate_on_time = 0;    ///< sent in time and accepted by the sensor
  std::uint64_t immediate_fell_back = 0;  ///< too little time left: not sent, the fallback steers
  std::uint64_t immediate_missed = 0;     ///< sent, but refused by the sensor (late)
  std::uint64_t immediate_unanswered = 0;  ///< sent, no answer from the sensor yet
  // links
  std::uint64_t sensor_connects = 0;
  std::uint64_t sensor_disconnects = 0;
  std::uint64_t rejected_messages = 0;  ///< undecodable messages from sensor or clients
  std::uint64_t stray_samples = 0;      ///< rejected by the assembler or of no open frame
  /// Frame numbers skipped between two frame_starts the node assembled: frames whose
  /// frame_start was rejected (e.g. a NaN pose; their samples are counted in stray_samples),
  /// frames lost with a sensor link that went down, and slots the sensor let pass while no
  /// node controlled it. For one sensor numbering from 0: frames + frames_lost = newest + 1.
  std::uint64_t frames_lost = 0;
  /// Sample batches whose timestamps lie outside their frame's slot by more than a frame period
  /// (a sensor clock that went backwards or jumped): the samples are kept, but not used to
  /// estimate the sensor clock for plan deadlines.
  std::uint64_t clock_anomalies = 0;
  /// Why the newest rejected message was rejected, with its link: "sensor: <reason>" or
  /// "client <address>: <reason>" ("" when none was).
  std::string last_rejected;
  /// Real-time scheduling (NodeConfig::realtime_priority): true when every thread asked for it
  /// got it; otherwise the first refusal ("" when none was asked for or all were granted).
  bool realtime = false;
  std::string realtime_error;
  // clients
  std::uint64_t clients_connected = 0;   ///< now
  std::uint64_t clients_subscribed = 0;  ///< now: connected and subscribed (frames go to these)
  std::uint64_t clients_total = 0;
  std::uint64_t frames_offered = 0;    ///< frames queued toward subscribed clients
  std::uint64_t frames_delivered = 0;  ///< written completely to a client socket
  std::uint64_t frames_dropped = 0;    ///< dropped from a full client queue
  std::uint64_t frames_discarded = 0;  ///< still queued when their client went away
  std::uint64_t inputs_accepted = 0;
  std::uint64_t inputs_refused = 0;
  // timing (paper Table 3)
  DurationSummary receiver_ms;         ///< decode + assemble CPU time per frame
  DurationSummary attention_ms;        ///< attention per uniform frame
  DurationSummary planner_ms;          ///< planning per uniform frame
  DurationSummary control_cycle_ms;    ///< between two plan submissions
  DurationSummary plan_latency_ms;     ///< sensor-measured: last sample sent -> plan received
  DurationSummary plan_turnaround_ms;  ///< node: last sample received -> plan sent
  DurationSummary network_ms;          ///< frame ready -> written to a client socket
  SensorLinkStatus sensor;
};

class FoveationNode {
 public:
  /// Validates the config (ConfigError) and binds the client listener (std::runtime_error
  /// naming the address). Does not connect yet.
  explicit FoveationNode(const NodeConfig& config);
  ~FoveationNode();  ///< stops
  FoveationNode(const FoveationNode&) = delete;
  FoveationNode& operator=(const FoveationNode&) = delete;

  std::uint16_t port() const noexcept;  ///< the client listener's port
  /// Starts the threads and the first connection attempt.
  void start();
  /// Closes every connection and joins the threads. Idempotent.
  void stop();
  /// Waits until the sensor link is up (true), or it failed and will not retry, or the timeout.
  bool wait_connected(std::chrono::milliseconds timeout);
  SensorLinkStatus sensor_status() const;
  NodeStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::string format_stats(const NodeStats& stats);
/// JSON object with the keys listed in docs/protocol.md ("Statistics").
std::string to_json(const NodeStats& stats);

}  // namespace fovea::runtime
