#pragma once
// The foveation step (paper Figure 3, Section 4): what happens between a received frame and the
// mirror plans it leads to. Every front end calls this one component: the offline loop
// (FoveationLoop), the node's attention worker, the benchmark workload and the runtime tests.
//
//   zoomed frame   -> zoom refinement measures the edges of the band it was scanned for
//   uniform frame  -> ego-motion from the scan (when on) -> attention -> refinement (its
//                     reaches) -> plan(s)
//
// Plans. With steering `pipelined` one plan, for zoomed frame plan_target_frame(u, depth).
// With steering `immediate` two: first the immediate candidate for u + 1 (its time is the
// planner time the caller judges it by), then the pipelined fallback for the depth-d target;
// the caller decides whether the immediate one arrives in time (FoveationLoop from measured
// times, the node from the sensor clock). Each plan is made for its own target time
// (PlanContext::target_time_s), which is what prediction uses.
//
// User input (the robot's steering): a user band replaces attention's plans with the band
// scanned densely (for a number of uniform frames, or until withdrawn); reconfigure() changes
// the attention and the planner.
//
// Pure: no threads, sockets or files. Not thread-safe: one caller at a time.

#include <cstdint>
#include <memory>
#include <optional>

#include "fovea/attention/attention.hpp"
#include "fovea/core/frame.hpp"
#include "fovea/core/mirror_plan.hpp"
#include "fovea/core/saliency.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/odometry/ego_motion.hpp"
#include "fovea/planner/edge_refiner.hpp"
#include "fovea/planner/planner.hpp"

namespace fovea::loop {

struct LoopConfig;

/// The zoomed frame a plan from uniform frame `uniform_frame` steers at pipeline depth d.
constexpr std::uint64_t plan_target_frame(std::uint64_t uniform_frame, int pipeline_depth) {
  return uniform_frame + 2 * static_cast<std::uint64_t>(pipeline_depth) + 1;
}

/// The window an immediate plan must arrive in: from the end of a frame's last line to the
/// next frame's first line (flyback plus idle time), seconds; 0 without flyback.
double steering_window_s(const ScanGeometry& geometry) noexcept;

/// The plan for a user band: the geometry's lines spread uniformly over it, at least one
/// optical resolution apart. Kind zoomed.
MirrorPlan band_plan(const ElevationInterval& band, const ScanGeometry& geometry,
                     std::uint64_t sequence, std::int64_t source_uniform_frame);

/// A user band in force: scanned instead of attention's plans.
struct UserBand {
  ElevationInterval band;        ///< radians, sensor axes
  std::uint32_t frames_left = 0;  ///< uniform frames it still lasts; 0 = until withdrawn
};

/// What one uniform frame produced.
struct StepPlans {
  /// The pipelined plan (immediate steering: the fallback) and the zoomed frame it steers.
  planner::PlanResult plan;
  std::uint64_t target = 0;
  /// Immediate steering: the candidate for the very next zoomed frame.
  std::optional<planner::PlanResult> immediate;
  std::uint64_t immediate_target = 0;
  double attention_ms = 0.0;
  /// Refinement plus the first plan made (the immediate candidate with immediate steering).
  double planner_ms = 0.0;
  /// Ego-motion on (LoopConfig::ego_motion): how the scan registration went, its time, and the
  /// odometry attention used (the estimate, or the source's where the mode keeps it).
  std::optional<odometry::EgoMotionEstimate> ego_motion;
  double ego_motion_ms = 0.0;
  std::optional<StampedPose> odometry;
  bool user_band = false;   ///< the plans scan the user's band, not attention's choice
  bool band_ended = false;  ///< that band has run its course with this frame
};

class FoveationStep {
 public:
  /// Uses config's steering, pipeline depth, attention, planner and refine (not its receiver).
  /// Throws ConfigError on a bad config.
  explicit FoveationStep(const LoopConfig& config);
  ~FoveationStep();
  FoveationStep(FoveationStep&&) noexcept;
  FoveationStep& operator=(FoveationStep&&) noexcept;

  /// A zoomed frame as received: zoom refinement measures the edges of its band.
  void observe_zoomed(const Frame& zoomed);
  /// A uniform frame as received: attention into `saliency` (its buffers reused), then the
  /// plans (see the file comment). Never throws on data.
  StepPlans plan_uniform(const Frame& uniform, const ScanGeometry& geometry,
                         SaliencyMap& saliency);

  /// User input: scan `band` for `frames` uniform frames (0: until withdrawn) from the next
  /// uniform frame; clear_user_band() returns to attention's plans.
  void set_user_band(const ElevationInterval& band, std::uint32_t frames);
  void clear_user_band() noexcept { band_.reset(); }
  const std::optional<UserBand>& user_band() const noexcept { return band_; }

  /// Replaces the attention and the planner: validates both (throws ConfigError naming the
  /// field, and then changes nothing) and recreates both, so the attention's learnt state and
  /// the refinement restart. The plan numbering goes on.
  void reconfigure(const attention::AttentionConfig& attention,
                   const planner::PlannerConfig& planner);
  /// As reconfigure() for the planner alone: the attention keeps its learnt state.
  void reconfigure_planner(const planner::PlannerConfig& planner);
  /// Forgets what refinement measured (a new sensor session numbers its frames anew).
  void restart_refinement();
  /// Forgets the ego-motion's local map and velocity (a new sensor session).
  void restart_ego_motion() { ego_.reset(); }
  /// Forgets the attention's learnt state (a new pass over a recording).
  void reset_attention() { attention_->reset(); }

  const attention::AttentionConfig& attention_config() const noexcept { return attention_cfg_; }
  const planner::PlannerConfig& planner_config() const noexcept { return planner_cfg_; }
  /// The sequence number the next plan will carry (plans are numbered from 1 in order made).
  std::uint64_t next_sequence() const noexcept { return sequence_; }

 private:
  int pipeline_depth_ = 1;
  bool immediate_ = false;
  planner::RefineConfig refine_cfg_;
  attention::AttentionConfig attention_cfg_;
  planner::PlannerConfig planner_cfg_;
  std::unique_ptr<attention::Attention> attention_;
  std::unique_ptr<planner::Planner> planner_;
  std::optional<planner::EdgeRefiner> refiner_;  ///< refine.enabled
  std::optional<UserBand> band_;
  odometry::EgoMotionConfig ego_cfg_;
  odometry::EgoMotionEstimator ego_;  ///< used when ego_cfg_.mode is not off
  std::uint64_t sequence_ = 1;
};

}  // namespace fovea::loop
