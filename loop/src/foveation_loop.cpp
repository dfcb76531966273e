#include "fovea/loop/foveation_loop.hpp"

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

void LoopConfig::validate() const {
  require_in_range("loop.pipeline_depth", pipeline_depth, 0, 8);
  receiver.validate();
  attention.validate();
  planner.validate();
}

FoveationLoop::FoveationLoop(std::unique_ptr<sensor::SampleSource> source,
                             const LoopConfig& config)
    : source_(std::move(source)),
      config_((config.validate(), config)),
      assembler_(source_->geometry(), config_.receiver),
      attention_(attention::make_attention(config_.attention)),
      planner_(planner::make_planner(config_.planner)) {}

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

  if (result.frame.kind == FrameKind::uniform) {
    // Attention (Section 4) and the saliency-to-plan conversion (Section 4.1).
    t0 = Clock::now();
    result.saliency = attention_->process(result.frame);
    result.times.attention_ms = elapsed_ms(t0);
    t0 = Clock::now();
    result.plan = planner_->plan(*result.saliency, geometry(), plan_sequence_++);
    result.times.planner_ms = elapsed_ms(t0);
    const std::uint64_t target = plan_target_frame(frame, config_.pipeline_depth);
    result.plan_target = target;
    scheduled_[target] = result.plan->plan;
  }
  return result;
}

}  // namespace fovea::loop
