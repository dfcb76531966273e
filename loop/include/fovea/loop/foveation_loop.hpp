#pragma once
// One control-loop step after the paper's Figure 3, in one process and one thread:
//   scan (sensor) -> receive (samples to images) -> on uniform frames: attention -> plan
// and the plan applied to a later zoomed frame. With pipeline_depth d the plan computed from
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
#include "fovea/planner/planner.hpp"
#include "fovea/receiver/receiver.hpp"
#include "fovea/sensor/scanner.hpp"

namespace fovea::loop {

struct LoopConfig {
  int pipeline_depth = 1;  ///< see the file comment; [0, 8]
  receiver::ReceiverConfig receiver;
  attention::AttentionConfig attention;
  planner::PlannerConfig planner;
  void validate() const;  ///< throws ConfigError naming the field
};

/// Wall-clock time of each stage of one step, milliseconds (0 for stages that did not run).
struct StageTimes {
  double scan_ms = 0.0;       ///< the simulator: ray casting and noise (not part of the paper's loop)
  double receiver_ms = 0.0;   ///< samples to images (paper Table 3: data receiver)
  double attention_ms = 0.0;  ///< uniform frames only (paper Table 3: attention computation)
  double planner_ms = 0.0;    ///< uniform frames only
};

/// What one step produced.
struct StepResult {
  Frame frame;                                ///< the received frame (uniform or zoomed)
  std::optional<SaliencyMap> saliency;        ///< uniform frames
  std::optional<planner::PlanResult> plan;    ///< uniform frames: the plan made from it
  std::optional<std::uint64_t> plan_target;   ///< the zoomed frame that plan will steer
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
  /// Plans computed whose target frame was never scanned yet.
  std::size_t pending_plans() const noexcept { return scheduled_.size(); }

 private:
  std::unique_ptr<sensor::SampleSource> source_;
  LoopConfig config_;
  receiver::FrameAssembler assembler_;
  std::unique_ptr<attention::Attention> attention_;
  std::unique_ptr<planner::Planner> planner_;
  std::map<std::uint64_t, MirrorPlan> scheduled_;  ///< zoomed frame -> plan to scan it with
  std::uint64_t next_frame_ = 0;
  std::uint64_t plan_sequence_ = 1;
  Frame spare_;  ///< buffers handed back to the receiver
};

/// The zoomed frame a plan from uniform frame `uniform_frame` steers (see the file comment).
constexpr std::uint64_t plan_target_frame(std::uint64_t uniform_frame, int pipeline_depth) {
  return uniform_frame + 2 * static_cast<std::uint64_t>(pipeline_depth) + 1;
}

}  // namespace fovea::loop
