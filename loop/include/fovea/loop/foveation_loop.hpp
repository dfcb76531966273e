#pragma once
// One control-loop step after the paper's Figure 3, in one process and one thread:
//   scan (sensor) -> receive (samples to images) -> the foveation step (foveation_step.hpp:
//   refinement, attention, plans) -> the plan applied to a later zoomed frame. With pipeline_depth d the plan computed from
// uniform frame 2k steers zoomed frame 2(k + d) + 1: d = 1 is the paper's pipelining (the plan
// from "Uniform 1" steers "Zoom 2", because attention runs while the sensor scans "Zoom 1" and
// "Uniform 2"); d = 0 steers the zoomed frame right after the uniform frame it was computed
// from, which a loop as fast as fovea's can afford. A zoomed slot with no plan scheduled (the
// first d zoomed frames) is scanned uniform and counted as a fallback by the sensor.
//
// Pure: no threads, sockets or files; the runtime (threads, TCP) and the apps wrap it.

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>

#include "fovea/attention/attention.hpp"
#include "fovea/core/frame.hpp"
#include "fovea/loop/foveation_step.hpp"
#include "fovea/odometry/ego_motion.hpp"
#include "fovea/planner/edge_refiner.hpp"
#include "fovea/planner/planner.hpp"
#include "fovea/receiver/receiver.hpp"
#include "fovea/sensor/scanner.hpp"

namespace fovea::loop {

/// How a plan is scheduled.
///  pipelined: the plan from uniform frame 2k steers zoomed frame 2(k + pipeline_depth) + 1.
///  immediate (fovea's latency-aware steering): the plan may steer zoomed frame 2k + 1, the
///    very next one, if it arrives in time. The window it must arrive in is the time from the
///    end of the uniform frame's last line to the start of the zoomed frame's first line: the
///    vertical mirror's flyback plus any idle time at the end of the frame,
///      window = frame period - lines_per_frame * line period   (0 with flyback_s = 0).
///    The plan's latency is the measured attention + planning time of this step plus
///    transport_latency_ms (sending the plan to the sensor); the receiver is taken as
///    streaming during the scan, so its time is not counted. latency <= window: the plan steers
///    2k + 1 ("immediate"); otherwise 2k + 1 keeps whatever was scheduled for it and the plan
///    is pipelined ("pipelined": depth pipeline_depth). Either way the plan is also re-planned
///    for, and scheduled as the fallback of, the pipelined target, so a late plan at 2k + 2
///    leaves 2k + 3 the plan from 2k, as in the paper's regime.
enum class Steering : std::uint8_t { pipelined = 0, immediate = 1 };
const char* to_string(Steering steering) noexcept;

struct LoopConfig {
  int pipeline_depth = 1;  ///< see the file comment; [0, 8]; with immediate steering, [1, 8]
  Steering steering = Steering::pipelined;
  double transport_latency_ms = 0.5;  ///< plan to sensor, added to the compute time, [0, 1000]
  receiver::ReceiverConfig receiver;
  attention::AttentionConfig attention;
  planner::PlannerConfig planner;
  /// Zoom refinement (planner/edge_refiner.hpp): each zoomed frame measures the edges of the
  /// band it was planned for, and the next plans end their bands there.
  planner::RefineConfig refine;
  /// Ego-motion from the scans (odometry/ego_motion.hpp): sets uniform frames' odometry before
  /// attention; mode off by default.
  odometry::EgoMotionConfig ego_motion;
  void validate() const;  ///< throws ConfigError naming the field
};

/// Wall-clock time of each stage of one step, milliseconds (0 for stages that did not run).
struct StageTimes {
  double scan_ms = 0.0;       ///< the simulator: ray casting and noise (not part of the paper's loop)
  double receiver_ms = 0.0;   ///< samples to images (paper Table 3: data receiver)
  double attention_ms = 0.0;  ///< uniform frames only (paper Table 3: attention computation)
  double planner_ms = 0.0;    ///< uniform frames only
  double ego_motion_ms = 0.0; ///< uniform frames with ego_motion on; not in attention_ms
};

/// What one step produced.
struct StepResult {
  Frame frame;                                ///< the received frame (uniform or zoomed)
  std::optional<SaliencyMap> saliency;        ///< uniform frames
  std::optional<planner::PlanResult> plan;    ///< uniform frames: the plan made from it
  std::optional<std::uint64_t> plan_target;   ///< the zoomed frame that plan will steer
  /// Immediate steering: whether this uniform frame's plan made the window (plan_target is
  /// then frame + 1), and the latency and window it was judged by, milliseconds.
  std::optional<bool> immediate_on_time;
  /// Uniform frames with ego_motion on: how the scan registration went (see apply_ego_motion).
  std::optional<odometry::EgoMotionEstimate> ego_motion;
  double plan_latency_ms = 0.0;
  double steering_window_ms = 0.0;
  StageTimes times;
};

class FoveationLoop {
 public:
  /// Takes ownership of the source. Throws ConfigError on a bad config.
  FoveationLoop(std::unique_ptr<sensor::SampleSource> source, const LoopConfig& config);

  /// Scans and processes sensor frame next_frame(), then advances. Never throws on data:
  /// whatever the source delivers is received (incomplete frames flagged) and processed.
  StepResult step();

  /// Hands a frame back so the receiver reuses its buffers (no allocation per frame).
  void recycle(Frame&& frame) noexcept { spare_ = std::move(frame); }

  std::uint64_t next_frame() const noexcept { return next_frame_; }
  const sensor::SampleSource& source() const noexcept { return *source_; }
  sensor::SampleSource& source() noexcept { return *source_; }
  const ScanGeometry& geometry() const noexcept { return source_->geometry(); }
  const LoopConfig& config() const noexcept { return config_; }
  /// Replaces the attention algorithm and the planner (e.g. from a viewer's controls): validates
  /// both (throws ConfigError naming the field, and then changes nothing), recreates both, so
  /// the attention's learnt state restarts; effective from the next step(). Plans already
  /// scheduled for zoomed frames are kept.
  void reconfigure(const attention::AttentionConfig& attention,
                   const planner::PlannerConfig& planner);
  /// As reconfigure() for the planner alone: the attention keeps its learnt state.
  void reconfigure_planner(const planner::PlannerConfig& planner);
  /// Immediate steering: plans that made the window, and plans that were late (pipelined).
  std::uint64_t immediate_plans() const noexcept { return immediate_plans_; }
  std::uint64_t late_plans() const noexcept { return late_plans_; }
  /// The window a plan must arrive in for immediate steering, seconds (see Steering).
  double steering_window_s() const noexcept;
  /// The foveation step this loop runs (e.g. for a user band).
  FoveationStep& foveation() noexcept { return foveation_; }
  /// Plans computed whose target frame was never scanned yet.
  std::size_t pending_plans() const noexcept { return scheduled_.size(); }

 private:
  std::unique_ptr<sensor::SampleSource> source_;
  LoopConfig config_;
  receiver::FrameAssembler assembler_;
  FoveationStep foveation_;
  std::map<std::uint64_t, MirrorPlan> scheduled_;  ///< zoomed frame -> plan to scan it with
  std::uint64_t next_frame_ = 0;
  std::uint64_t immediate_plans_ = 0, late_plans_ = 0;
  Frame spare_;  ///< buffers handed back to the receiver
};

}  // namespace fovea::loop
