#include "fovea/eval/runner.hpp"

#include <algorithm>

#include "fovea/core/errors.hpp"
#include "fovea/eval/metrics.hpp"
#include "fovea/sensor/world.hpp"

namespace fovea::eval {

RunScores run_and_score(const loop::SourceSpec& spec, const loop::LoopConfig& config,
                        const EvalOptions& options) {
  if (options.warmup_frames < 0) throw ConfigError("eval.warmup_frames", "must be >= 0");
  loop::FoveationLoop loop(loop::make_source(spec), config);
  const ScanGeometry& geometry = loop.geometry();
  const std::uint64_t frames = options.frames.value_or(spec.world->info().frames);
  const auto warmup = static_cast<std::uint64_t>(options.warmup_frames);

  RunScores run;
  for (std::uint64_t f = 0; f < frames; ++f) {
    loop::StepResult step = loop.step();
    const Frame& frame = step.frame;
    run.times.scan_ms.push_back(step.times.scan_ms);
    run.times.receiver_ms.push_back(step.times.receiver_ms);
    if (frame.kind == FrameKind::uniform) {
      run.times.attention_ms.push_back(step.times.attention_ms);
      run.times.planner_ms.push_back(step.times.planner_ms);
    }
    if (f >= warmup && frame.kind == FrameKind::uniform && step.saliency) {
      UnlabelledFrameScore u;
      u.frame = frame.number;
      u.salient_share = salient_share(step.saliency->saliency, frame.valid);
      if (step.plan && step.plan->salient) {
        u.plan_salient = true;
        u.band =
            band_scores(step.plan->plan.elevation_rad, step.plan->regions, geometry.field_band());
      }
      run.unlabelled.push_back(u);
    }
    if (f >= warmup && frame.kind == FrameKind::uniform && frame.has_truth() && step.saliency &&
        cv::countNonZero(frame.truth == kTruthMoving) > 0) {
      UniformFrameScore score;
      score.frame = frame.number;
      score.saliency = saliency_scores(step.saliency->saliency, frame.truth);
      score.segmentation = segmentation_scores(step.saliency->saliency, frame.truth);
      if (!frame.truth_object.empty()) {
        const double mid_s = 0.5 * (frame.start_time_s + frame.end_time_s);
        if (const auto motion =
                spec.world->moving_object_motion(mid_s, static_cast<std::uint32_t>(f))) {
          std::vector<std::int16_t> ids;
          for (const sensor::ObjectMotion& m : *motion) ids.push_back(m.id);
          for (const ObjectRecall& r : object_recalls(step.saliency->saliency, frame.truth,
                                                      frame.truth_object, ids)) {
            const auto& m = (*motion)[static_cast<std::size_t>(
                std::find(ids.begin(), ids.end(), r.id) - ids.begin())];
            score.objects.push_back({m.name, r, m.range_rate_mps, m.own_range_rate_mps});
          }
        }
      }
      run.uniform.push_back(score);
    }
    if (f >= warmup && frame.kind == FrameKind::zoomed) {
      ++run.zoomed_frames_total;
      const double mid_s = 0.5 * (frame.start_time_s + frame.end_time_s);
      const auto extent =
          spec.world->moving_extent(mid_s, static_cast<std::uint32_t>(f), geometry.field());
      if (extent && !extent->empty()) {
        if (const auto inc =
                frame_rate_increase(frame.row_elevation_rad, *extent, geometry.field_band())) {
          ZoomedFrameScore z;
          z.frame = frame.number;
          z.plan_fallback = frame.plan_fallback;
          z.source_uniform_frame = frame.plan.source_uniform_frame;
          z.increase = *inc;
          if (const auto objects = spec.world->moving_extents_by_object(
                  mid_s, static_cast<std::uint32_t>(f), geometry.field())) {
            for (const sensor::ObjectExtent& o : *objects) {
              if (const auto oi = frame_rate_increase(frame.row_elevation_rad, o.extent,
                                                      geometry.field_band())) {
                z.objects.push_back(ObjectIncrease{o.name, *oi});
              }
            }
          }
          run.zoomed.push_back(z);
        }
      }
    }
    if (options.observer) options.observer(step);
    loop.recycle(std::move(step.frame));
  }
  run.fallbacks = loop.source().fallbacks();
  run.immediate_plans = loop.immediate_plans();
  run.late_plans = loop.late_plans();
  return run;
}

SourceEvaluation evaluate_source(const loop::SourceSpec& spec, const loop::LoopConfig& config,
                                 const EvalOptions& options) {
  SourceEvaluation result;
  result.name = spec.name;
  result.attention = config.attention.algorithm;
  result.planner = config.planner.algorithm;
  result.frames = options.frames.value_or(spec.world->info().frames);
  result.warmup_frames = options.warmup_frames;
  result.has_truth = spec.world->info().has_truth;

  loop::LoopConfig with = config;
  with.attention.background.heuristics = true;
  result.with_heuristics = run_and_score(spec, with, options);

  loop::LoopConfig without = config;
  without.attention.background.heuristics = false;
  EvalOptions quiet = options;
  quiet.observer = nullptr;
  result.without_heuristics = run_and_score(spec, without, quiet);
  return result;
}

}  // namespace fovea::eval
