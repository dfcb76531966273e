#include "fovea/loop/foveation_loop.hpp"

#include <algorithm>
#include <chrono>
#include <utility>

#include "fovea/core/errors.hpp"

namespace fovea::loop {
namespace {

using Clock = std::chrono::steady_clock;

double elapsed_ms(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

}  // namespace

const char* to_string(Steering steering) noexcept {
  return steering == Steering::immediate ? "immediate" : "pipelined";
}

void LoopConfig::validate() const {
  require_in_range("loop.pipeline_depth", pipeline_depth, 0, 8);
  if (steering == Steering::immediate && pipeline_depth < 1) {
    throw ConfigError("loop.pipeline_depth",
                      "must be in [1, 8] with immediate steering (the depth of the fallback)");
  }
  require_in_range("loop.transport_latency_ms", transport_latency_ms, 0.0, 1000.0);
  receiver.validate();
  attention.validate();
  planner.validate();
  refine.validate();
  ego_motion.validate();
}

FoveationLoop::FoveationLoop(std::unique_ptr<sensor::SampleSource> source, const LoopConfig& config)
    : source_(std::move(source)),
      config_((config.validate(), config)),
      assembler_(source_->geometry(), config_.receiver),
      attention_(attention::make_attention(config_.attention)),
      planner_(planner::make_planner(config_.planner)),
      ego_motion_(config_.ego_motion) {
  if (config_.refine.enabled) refiner_.emplace(config_.refine, config_.planner.wta.threshold);
}

StepResult FoveationLoop::step() {
  const std::uint64_t frame = next_frame_++;
  StepResult result;

  // Sensor: a zoomed slot takes the plan scheduled for it, if any (paper Figure 3).
  const MirrorPlan* plan = nullptr;
  auto scheduled = scheduled_.find(frame);
  if (kind_of_frame(frame) == FrameKind::zoomed && scheduled != scheduled_.end()) {
    plan = &scheduled->second;
  }
  auto t0 = Clock::now();
  const ScannedFrame scanned = source_->scan(frame, plan);
  result.times.scan_ms = elapsed_ms(t0);
  // Plans for this frame or older can no longer be used.
  scheduled_.erase(scheduled_.begin(), scheduled_.upper_bound(frame));

  // Data receiver (Figure 3, green).
  t0 = Clock::now();
  assembler_.begin(scanned.info);
  assembler_.add(scanned.samples);
  result.frame = assembler_.finish(std::move(spare_));
  result.times.receiver_ms = elapsed_ms(t0);
  if (refiner_ && result.frame.kind == FrameKind::zoomed) refiner_->observe_zoomed(result.frame);

  // --- ego-motion hook (fovea's addition): the scan estimate where odometry goes ---
  if (result.frame.kind == FrameKind::uniform &&
      config_.ego_motion.mode != odometry::EgoMotionMode::off) {
    t0 = Clock::now();
    result.ego_motion = odometry::apply_ego_motion(config_.ego_motion, ego_motion_, result.frame);
    result.times.ego_motion_ms = elapsed_ms(t0);
  }
  // --- end of the ego-motion hook ---

  if (result.frame.kind == FrameKind::uniform) {
    // Attention (Section 4) and the saliency-to-plan conversion (Section 4.1).
    t0 = Clock::now();
    result.saliency = attention_->process(result.frame);
    result.times.attention_ms = elapsed_ms(t0);
    const ScanGeometry& g = geometry();
    planner::PlanContext context;
    context.map_time_s = planner::frame_mid_time_s(g, frame);
    // Zoom refinement: the edges the last zoomed frame measured, and this frame's reaches
    // (which is why the refiner sees the uniform frame before the plan); its time counts as
    // the planner's.
    double refine_ms = 0.0;
    if (refiner_) {
      t0 = Clock::now();
      refiner_->observe_uniform(result.frame, *result.saliency);
      context.edge_hints = refiner_->hints();
      context.reach_hints = refiner_->reaches();
      refine_ms = elapsed_ms(t0);
    }
    const std::uint64_t pipelined = plan_target_frame(frame, config_.pipeline_depth);
    if (config_.steering == Steering::immediate) {
      const std::uint64_t next = plan_target_frame(frame, 0);
      context.target_time_s = planner::frame_mid_time_s(g, next);
      t0 = Clock::now();
      result.plan = planner_->plan(*result.saliency, g, plan_sequence_++, context);
      result.times.planner_ms = refine_ms + elapsed_ms(t0);
      result.plan_latency_ms =
          result.times.ego_motion_ms + result.times.attention_ms + result.times.planner_ms +
          config_.transport_latency_ms;
      result.steering_window_ms = 1e3 * steering_window_s();
      const bool on_time = result.plan_latency_ms <= result.steering_window_ms;
      result.immediate_on_time = on_time;
      // The fallback for the pipelined target, planned for its own time (the same plan unless
      // the planner predicts); not counted in the latency above.
      context.target_time_s = planner::frame_mid_time_s(g, pipelined);
      planner::PlanResult later = planner_->plan(*result.saliency, g, plan_sequence_++, context);
      if (on_time) {
        ++immediate_plans_;
        scheduled_[next] = result.plan->plan;
        result.plan_target = next;
        scheduled_[pipelined] = later.plan;
      } else {
        ++late_plans_;
        result.plan = std::move(later);
        result.plan_target = pipelined;
        scheduled_[pipelined] = result.plan->plan;
      }
    } else {
      context.target_time_s = planner::frame_mid_time_s(g, pipelined);
      t0 = Clock::now();
      result.plan = planner_->plan(*result.saliency, g, plan_sequence_++, context);
      result.times.planner_ms = refine_ms + elapsed_ms(t0);
      result.plan_target = pipelined;
      scheduled_[pipelined] = result.plan->plan;
    }
  }
  return result;
}

double FoveationLoop::steering_window_s() const noexcept {
  const ScanGeometry& g = geometry();
  return std::max(0.0, g.frame_period_s() - g.lines_per_frame() * g.line_period_s());
}

void FoveationLoop::reconfigure(const attention::AttentionConfig& attention,
                                const planner::PlannerConfig& planner) {
  attention.validate();
  planner.validate();
  auto new_attention = attention::make_attention(attention);
  auto new_planner = planner::make_planner(planner);
  attention_ = std::move(new_attention);
  planner_ = std::move(new_planner);
  config_.attention = attention;
  config_.planner = planner;
  if (refiner_) refiner_.emplace(config_.refine, planner.wta.threshold);
}

void FoveationLoop::reconfigure_planner(const planner::PlannerConfig& planner) {
  planner.validate();
  planner_ = planner::make_planner(planner);
  config_.planner = planner;
  if (refiner_) refiner_.emplace(config_.refine, planner.wta.threshold);
}

}  // namespace fovea::loop
