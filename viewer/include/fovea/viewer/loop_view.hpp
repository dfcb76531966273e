#pragma once
// Glue between a foveation loop and the viewer: SnapshotBuilder folds loop steps into the
// Snapshot the page draws; LoopControls applies the pages' control requests to a FoveationLoop
// (pause, step, attention and planner settings) and acknowledges each. Hosts with their own
// threads (the runtime's node) use SnapshotBuilder's per-part calls and apply_control().
//
// Not thread-safe: one instance per host thread. Nothing here blocks.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fovea/eval/metrics.hpp"
#include "fovea/loop/foveation_loop.hpp"
#include "fovea/viewer/server.hpp"
#include "fovea/viewer/snapshot.hpp"

namespace fovea::viewer {

/// Stage budgets drawn against the stage times, milliseconds (paper Table 3 at 25 Hz: data
/// receiver 40, attention computation 50, sensor control 80; the simulator's ray casting has
/// one frame period to keep up with the frame rate).
struct StageBudgets {
  double scan_ms = 40.0;
  double receiver_ms = 40.0;
  double attention_ms = 50.0;
  double planner_ms = 80.0;
};

/// FrameView of a frame. range_scale_m: the colour scale's far end (e.g. the 98th percentile
/// of valid ranges, as `fovea preview` uses).
FrameView make_frame_view(const Frame& frame, double range_scale_m);

class SnapshotBuilder {
 public:
  /// history_points: length of the running plots, [1, 100000]; throws ConfigError
  /// ("viewer.history_points") otherwise.
  SnapshotBuilder(std::string source, const ScanGeometry& geometry, double max_range_m = 20.0,
                  std::size_t history_points = 300, StageBudgets budgets = {});

  /// Folds one loop step in (copies what it needs: the step's frame may be recycled after).
  /// `increase`: the zoomed frame's frame-rate increase, when the source has ground truth.
  /// Counts a deadline miss when a stage exceeded its budget.
  void add(const loop::StepResult& step,
           const std::optional<eval::IncreaseScores>& increase = std::nullopt);

  // The same in parts, for hosts that see them separately.
  void add_uniform(const Frame& frame, const SaliencyMap& saliency, const planner::PlanResult& plan,
                   std::optional<std::uint64_t> plan_target);
  void add_zoomed(const Frame& frame, const std::optional<eval::IncreaseScores>& increase);
  void add_times(std::uint64_t frame, const loop::StageTimes& times);

  /// Counters shown by the page, replacing the builder's own (frames, deadline misses).
  void set_extra_counters(std::vector<Counter> counters) { extra_counters_ = std::move(counters); }
  void set_control(ControlState control) { snapshot_.control = std::move(control); }

  /// The snapshot so far (a copy, to hand to ViewerServer::publish).
  Snapshot snapshot() const;
  std::uint64_t deadline_misses() const noexcept { return deadline_misses_; }

 private:
  void push_history(std::uint64_t frame);
  Snapshot snapshot_;
  double max_range_m_;
  std::size_t history_points_;
  StageBudgets budgets_;
  std::uint64_t frames_ = 0;
  std::uint64_t deadline_misses_ = 0;
  std::uint64_t incomplete_ = 0;
  std::vector<Counter> extra_counters_;
};

/// What a "set" control does to configs: copies with the request's fields applied and
/// validated (throws ConfigError naming the field, e.g. "planner.wta.threshold").
struct AppliedControl {
  attention::AttentionConfig attention;
  planner::PlannerConfig planner;
  bool attention_changed = false;  ///< algorithm or heuristics differ: attention is recreated
};
AppliedControl apply_control(const Control& control, const attention::AttentionConfig& attention,
                             const planner::PlannerConfig& planner);

/// The settings in effect, as the page shows them.
ControlState control_state(const loop::LoopConfig& config, bool paused, std::uint64_t since_frame);

/// Pause / step / settings for a host that owns a FoveationLoop on its own thread:
///   controls.poll(server, loop);
///   if (controls.may_step()) { step ...; controls.stepped(); } else { sleep a little }
class LoopControls {
 public:
  explicit LoopControls(bool start_paused = false) : paused_(start_paused) {}
  /// Applies every queued request; acknowledges each (ok with "in effect from frame N", or the
  /// ConfigError's message, in which case nothing changes).
  void poll(ViewerServer& server, loop::FoveationLoop& loop);
  /// True when running, or paused with a step requested.
  bool may_step() const noexcept { return !paused_ || steps_ > 0; }
  /// Call after each step.
  void stepped() noexcept {
    if (paused_ && steps_ > 0) --steps_;
  }
  bool paused() const noexcept { return paused_; }
  std::uint64_t since_frame() const noexcept { return since_frame_; }
  ControlState state(const loop::FoveationLoop& loop) const {
    return control_state(loop.config(), paused_, since_frame_);
  }

 private:
  bool paused_ = false;
  int steps_ = 0;
  std::uint64_t since_frame_ = 0;
};

}  // namespace fovea::viewer
