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
      foveation_(config_) {}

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
  if (result.frame.kind == FrameKind::zoomed) {
    foveation_.observe_zoomed(result.frame);
    return result;
  }

  // Attention and planning (Section 4), then the steering policy decides which plan is used.
  result.saliency.emplace();
  StepPlans plans = foveation_.plan_uniform(result.frame, geometry(), *result.saliency);
  result.times.attention_ms = plans.attention_ms;
  result.times.planner_ms = plans.planner_ms;
  if (plans.ego_motion) {
    result.frame.odometry = plans.odometry;  // what attention used, for eval and recordings
    result.ego_motion = std::move(plans.ego_motion);
    result.times.ego_motion_ms = plans.ego_motion_ms;
  }
  if (plans.immediate) {
    // Simulated time: the measured compute time plus the transport against the window.
    result.plan_latency_ms = result.times.ego_motion_ms + result.times.attention_ms +
                             result.times.planner_ms + config_.transport_latency_ms;
    result.steering_window_ms = 1e3 * steering_window_s();
    const bool on_time = result.plan_latency_ms <= result.steering_window_ms;
    result.immediate_on_time = on_time;
    scheduled_[plans.target] = plans.plan.plan;
    if (on_time) {
      ++immediate_plans_;
      scheduled_[plans.immediate_target] = plans.immediate->plan;
      result.plan = std::move(*plans.immediate);
      result.plan_target = plans.immediate_target;
      return result;
    }
    ++late_plans_;
  } else {
    scheduled_[plans.target] = plans.plan.plan;
  }
  result.plan = std::move(plans.plan);
  result.plan_target = plans.target;
  return result;
}

double FoveationLoop::steering_window_s() const noexcept {
  return loop::steering_window_s(geometry());
}

void FoveationLoop::reconfigure(const attention::AttentionConfig& attention,
                                const planner::PlannerConfig& planner) {
  foveation_.reconfigure(attention, planner);
  config_.attention = attention;
  config_.planner = planner;
}

void FoveationLoop::reconfigure_planner(const planner::PlannerConfig& planner) {
  foveation_.reconfigure_planner(planner);
  config_.planner = planner;
}

}  // namespace fovea::loop
