#include "fovea/viewer/loop_view.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fovea/core/errors.hpp"
#include "fovea/viz/render.hpp"

namespace fovea::viewer {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::vector<float> to_floats(const std::vector<double>& v) {
  return std::vector<float>(v.begin(), v.end());
}

template <typename T>
void trim_front(std::vector<T>& v, std::size_t keep) {
  if (v.size() > keep) v.erase(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() - keep));
}

}  // namespace

FrameView make_frame_view(const Frame& frame, double range_scale_m) {
  FrameView v;
  v.number = frame.number;
  v.kind = frame.kind;
  v.complete = frame.complete;
  v.plan_fallback = frame.plan_fallback;
  v.range_scale_m = range_scale_m;
  v.range = encode_range(frame.range_m, frame.valid, range_scale_m);
  v.intensity = encode_unit(frame.intensity, frame.valid);
  v.truth = copy_plane(frame.truth);
  v.row_elevation_rad = to_floats(frame.row_elevation_rad);
  return v;
}

SnapshotBuilder::SnapshotBuilder(std::string source, const ScanGeometry& geometry,
                                 double max_range_m, std::size_t history_points,
                                 StageBudgets budgets)
    : max_range_m_(max_range_m), history_points_(history_points), budgets_(budgets) {
  require_in_range("viewer.history_points", static_cast<double>(history_points), 1, 100000);
  require_in_half_open("viewer.max_range_m", max_range_m, 0, 1e6);
  snapshot_.source = std::move(source);
  snapshot_.fov_h_rad = geometry.fov_h_rad();
  snapshot_.fov_v_rad = geometry.fov_v_rad();
  snapshot_.az_center_rad = geometry.az_center_rad();
  snapshot_.el_center_rad = geometry.el_center_rad();
  snapshot_.line_period_s = geometry.line_period_s();
  snapshot_.frame_period_s = geometry.frame_period_s();
}

void SnapshotBuilder::add(const loop::StepResult& step,
                          const std::optional<eval::IncreaseScores>& increase) {
  if (step.frame.kind == FrameKind::uniform && step.saliency && step.plan) {
    add_uniform(step.frame, *step.saliency, *step.plan, step.plan_target);
  } else if (step.frame.kind == FrameKind::zoomed) {
    add_zoomed(step.frame, increase);
  }
  add_times(step.frame.number, step.times);
}

void SnapshotBuilder::add_uniform(const Frame& frame, const SaliencyMap& saliency,
                                  const planner::PlanResult& plan,
                                  std::optional<std::uint64_t> plan_target) {
  snapshot_.uniform =
      make_frame_view(frame, viz::display_range_m(frame.range_m, frame.valid, max_range_m_));
  snapshot_.saliency = encode_unit(saliency.saliency);
  snapshot_.salient = plan.salient;
  snapshot_.regions.clear();
  for (const auto& r : plan.regions) snapshot_.regions.push_back({r.top_rad, r.bottom_rad});
  snapshot_.row_score = plan.row_score;
  snapshot_.density_per_deg = plan.density_per_deg;
  snapshot_.plan_elevation_rad = to_floats(plan.plan.elevation_rad);
  snapshot_.plan_target = plan_target;
  snapshot_.latest_frame = std::max(snapshot_.latest_frame, frame.number);
  if (!frame.complete) ++incomplete_;
}

void SnapshotBuilder::add_zoomed(const Frame& frame,
                                 const std::optional<eval::IncreaseScores>& increase) {
  // Same colour scale as the uniform frame it was planned from, so both read alike.
  const double scale = snapshot_.uniform
                           ? snapshot_.uniform->range_scale_m
                           : viz::display_range_m(frame.range_m, frame.valid, max_range_m_);
  snapshot_.zoomed = make_frame_view(frame, scale);
  snapshot_.increase_achieved.reset();
  snapshot_.increase_maximum.reset();
  if (increase) {
    snapshot_.increase_achieved = increase->achieved;
    snapshot_.increase_maximum = increase->maximum;
  }
  snapshot_.latest_frame = std::max(snapshot_.latest_frame, frame.number);
  if (!frame.complete) ++incomplete_;
}

void SnapshotBuilder::add_times(std::uint64_t frame, const loop::StageTimes& t) {
  const bool uniform = kind_of_frame(frame) == FrameKind::uniform;
  snapshot_.stages = {{"scan", t.scan_ms, budgets_.scan_ms},
                      {"receiver", t.receiver_ms, budgets_.receiver_ms},
                      {"attention", t.attention_ms, budgets_.attention_ms},
                      {"planner", t.planner_ms, budgets_.planner_ms}};
  ++frames_;
  if (t.receiver_ms > budgets_.receiver_ms || t.attention_ms > budgets_.attention_ms ||
      t.planner_ms > budgets_.planner_ms) {
    ++deadline_misses_;
  }
  History& h = snapshot_.history;
  h.frame.push_back(static_cast<float>(frame));
  const bool zoomed_here = !uniform && snapshot_.zoomed && snapshot_.zoomed->number == frame;
  h.achieved.push_back(zoomed_here && snapshot_.increase_achieved
                           ? static_cast<float>(*snapshot_.increase_achieved)
                           : kNaN);
  h.maximum.push_back(zoomed_here && snapshot_.increase_maximum
                          ? static_cast<float>(*snapshot_.increase_maximum)
                          : kNaN);
  h.receiver_ms.push_back(static_cast<float>(t.receiver_ms));
  h.attention_ms.push_back(uniform ? static_cast<float>(t.attention_ms) : kNaN);
  h.planner_ms.push_back(uniform ? static_cast<float>(t.planner_ms) : kNaN);
  h.scan_ms.push_back(static_cast<float>(t.scan_ms));
  push_history(frame);
}

void SnapshotBuilder::push_history(std::uint64_t frame) {
  History& h = snapshot_.history;
  for (auto* v : {&h.frame, &h.achieved, &h.maximum, &h.receiver_ms, &h.attention_ms, &h.planner_ms,
                  &h.scan_ms}) {
    trim_front(*v, history_points_);
  }
  snapshot_.latest_frame = std::max(snapshot_.latest_frame, frame);
}

Snapshot SnapshotBuilder::snapshot() const {
  Snapshot s = snapshot_;
  s.counters = {{"frames", frames_},
                {"deadline misses (stage over budget)", deadline_misses_},
                {"incomplete frames", incomplete_}};
  s.counters.insert(s.counters.end(), extra_counters_.begin(), extra_counters_.end());
  return s;
}

AppliedControl apply_control(const Control& control, const attention::AttentionConfig& attention,
                             const planner::PlannerConfig& planner) {
  AppliedControl out{attention, planner, false};
  if (control.attention) out.attention.algorithm = *control.attention;
  if (control.heuristics) out.attention.background.heuristics = *control.heuristics;
  if (control.planner) out.planner.algorithm = *control.planner;
  if (control.threshold) out.planner.wta.threshold = *control.threshold;
  if (control.sigma_deg) out.planner.wta.row_filter_sigma_deg = *control.sigma_deg;
  if (control.margin_deg) out.planner.wta.margin_deg = *control.margin_deg;
  out.attention.validate();
  out.planner.validate();
  out.attention_changed = out.attention.algorithm != attention.algorithm ||
                          out.attention.background.heuristics != attention.background.heuristics;
  return out;
}

ControlState control_state(const loop::LoopConfig& config, bool paused, std::uint64_t since_frame) {
  ControlState s;
  s.attention = config.attention.algorithm;
  s.heuristics = config.attention.background.heuristics;
  s.planner = config.planner.algorithm;
  s.threshold = config.planner.wta.threshold;
  s.sigma_deg = config.planner.wta.row_filter_sigma_deg;
  s.margin_deg = config.planner.wta.margin_deg;
  s.paused = paused;
  s.since_frame = since_frame;
  for (const auto& a : attention::attention_algorithms()) s.attention_choices.push_back(a.name);
  for (const auto& p : planner::planner_algorithms()) s.planner_choices.push_back(p.name);
  return s;
}

void LoopControls::poll(ViewerServer& server, loop::FoveationLoop& loop) {
  while (auto control = server.poll_control()) {
    const std::uint64_t next = loop.next_frame();
    switch (control->kind) {
      case Control::Kind::pause:
        paused_ = true;
        steps_ = 0;
        server.acknowledge(control->id, true, next, "paused before frame " + std::to_string(next));
        break;
      case Control::Kind::resume:
        paused_ = false;
        steps_ = 0;
        server.acknowledge(control->id, true, next, "running from frame " + std::to_string(next));
        break;
      case Control::Kind::step:
        if (!paused_) {
          server.acknowledge(control->id, false, next, "step needs pause first");
        } else {
          ++steps_;
          server.acknowledge(control->id, true, next, "one step: frame " + std::to_string(next));
        }
        break;
      case Control::Kind::set:
        try {
          const AppliedControl a =
              apply_control(*control, loop.config().attention, loop.config().planner);
          if (a.attention_changed) {
            loop.reconfigure(a.attention, a.planner);
          } else {
            loop.reconfigure_planner(a.planner);
          }
          since_frame_ = next;
          server.acknowledge(control->id, true, next,
                             std::string("in effect from frame ") + std::to_string(next) +
                                 (a.attention_changed ? " (attention restarted)" : ""));
        } catch (const ConfigError& e) {
          server.acknowledge(control->id, false, next, e.what());
        }
        break;
    }
  }
}

}  // namespace fovea::viewer
