#include "fovea/loop/foveation_step.hpp"

#include <algorithm>
#include <chrono>
#include <utility>

#include "fovea/core/units.hpp"
#include "fovea/loop/foveation_loop.hpp"

namespace fovea::loop {
namespace {

using Clock = std::chrono::steady_clock;

double elapsed_ms(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

}  // namespace

double steering_window_s(const ScanGeometry& g) noexcept {
  return std::max(0.0, g.frame_period_s() - g.lines_per_frame() * g.line_period_s());
}

MirrorPlan band_plan(const ElevationInterval& band, const ScanGeometry& geometry,
                     std::uint64_t sequence, std::int64_t source_uniform_frame) {
  MirrorPlan plan;
  plan.kind = FrameKind::zoomed;
  plan.sequence = sequence;
  plan.source_uniform_frame = source_uniform_frame;
  plan.elevation_rad = planner::spread_lines({band}, geometry.lines_per_frame(),
                                             deg_to_rad(geometry.config().optical_resolution_deg),
                                             0.5 * geometry.fov_v_rad());
  return plan;
}

FoveationStep::FoveationStep(const LoopConfig& config)
    : pipeline_depth_((config.validate(), config.pipeline_depth)),
      immediate_(config.steering == Steering::immediate),
      refine_cfg_(config.refine),
      attention_cfg_(config.attention),
      planner_cfg_(config.planner),
      attention_(attention::make_attention(config.attention)),
      planner_(planner::make_planner(config.planner)),
      ego_cfg_(config.ego_motion),
      ego_(config.ego_motion) {
  restart_refinement();
}

FoveationStep::~FoveationStep() = default;
FoveationStep::FoveationStep(FoveationStep&&) noexcept = default;
FoveationStep& FoveationStep::operator=(FoveationStep&&) noexcept = default;

void FoveationStep::observe_zoomed(const Frame& zoomed) {
  if (refiner_) refiner_->observe_zoomed(zoomed);
}

StepPlans FoveationStep::plan_uniform(const Frame& uniform, const ScanGeometry& g,
                                      SaliencyMap& saliency) {
  StepPlans out;
  const std::uint64_t frame = uniform.number;
  auto t0 = Clock::now();
  // Ego-motion from the scan, where odometry goes: attention sees the frame with the estimate.
  // The copy shares the images; only the odometry differs.
  std::optional<Frame> estimated;
  if (ego_cfg_.mode != odometry::EgoMotionMode::off) {
    estimated = uniform;
    out.ego_motion = odometry::apply_ego_motion(ego_cfg_, ego_, *estimated);
    out.odometry = estimated->odometry;
    out.ego_motion_ms = elapsed_ms(t0);
    t0 = Clock::now();
  }
  const Frame& seen = estimated ? *estimated : uniform;
  // Attention (Section 4).
  attention_->process_into(seen, saliency);
  out.attention_ms = elapsed_ms(t0);

  out.target = plan_target_frame(frame, pipeline_depth_);
  out.immediate_target = plan_target_frame(frame, 0);
  t0 = Clock::now();
  if (band_) {
    // The robot's band instead of attention's choice (Figure 1, "input from the user").
    const auto source = static_cast<std::int64_t>(frame);
    out.user_band = true;
    if (immediate_) {
      out.immediate.emplace();
      out.immediate->plan = band_plan(band_->band, g, sequence_++, source);
      out.immediate->salient = true;
      out.immediate->regions = {band_->band};
    }
    out.plan.plan = band_plan(band_->band, g, sequence_++, source);
    out.plan.salient = true;
    out.plan.regions = {band_->band};
    out.planner_ms = elapsed_ms(t0);
    if (band_->frames_left > 0 && --band_->frames_left == 0) {
      band_.reset();
      out.band_ended = true;
    }
    return out;
  }

  // The saliency-to-plan conversion (Section 4.1), each plan for its own target time.
  planner::PlanContext context;
  context.map_time_s = planner::frame_mid_time_s(g, frame);
  if (refiner_) {
    // Zoom refinement: the edges the last zoomed frame measured, and this frame's reaches
    // (which is why the refiner sees the uniform frame before the plan).
    refiner_->observe_uniform(seen, saliency);
    context.edge_hints = refiner_->hints();
    context.reach_hints = refiner_->reaches();
  }
  if (immediate_) {
    context.target_time_s = planner::frame_mid_time_s(g, out.immediate_target);
    out.immediate = planner_->plan(saliency, g, sequence_++, context);
    out.planner_ms = elapsed_ms(t0);
    context.target_time_s = planner::frame_mid_time_s(g, out.target);
    out.plan = planner_->plan(saliency, g, sequence_++, context);
  } else {
    context.target_time_s = planner::frame_mid_time_s(g, out.target);
    out.plan = planner_->plan(saliency, g, sequence_++, context);
    out.planner_ms = elapsed_ms(t0);
  }
  return out;
}

void FoveationStep::set_user_band(const ElevationInterval& band, std::uint32_t frames) {
  band_ = UserBand{band, frames};
}

void FoveationStep::reconfigure(const attention::AttentionConfig& attention,
                                const planner::PlannerConfig& planner) {
  attention.validate();
  planner.validate();
  auto new_attention = attention::make_attention(attention);
  auto new_planner = planner::make_planner(planner);
  attention_ = std::move(new_attention);
  planner_ = std::move(new_planner);
  attention_cfg_ = attention;
  planner_cfg_ = planner;
  restart_refinement();
}

void FoveationStep::reconfigure_planner(const planner::PlannerConfig& planner) {
  planner.validate();
  planner_ = planner::make_planner(planner);
  planner_cfg_ = planner;
  restart_refinement();
}

void FoveationStep::restart_refinement() {
  if (refine_cfg_.enabled) refiner_.emplace(refine_cfg_, planner_cfg_.wta.threshold);
}

}  // namespace fovea::loop
