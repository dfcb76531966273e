#include "fovea/loop/evaluation.hpp"

#include <filesystem>

#include "fovea/core/errors.hpp"
#include "fovea/eval/metrics.hpp"
#include "fovea/replay/replay.hpp"
#include "fovea/sensor/scenes.hpp"

namespace fovea::loop {

SourceSpec resolve_source(const std::string& scene_or_folder) {
  SourceSpec spec;
  if (std::filesystem::is_directory(scene_or_folder)) {
    spec.world = replay::make_replay_world(scene_or_folder);
    spec.scanner = replay::scanner_for_world(spec.world->info());
    spec.name = spec.world->info().name.empty()
                    ? std::filesystem::path(scene_or_folder).filename().string()
                    : spec.world->info().name;
    // A recording is already noisy: replay adds no range noise of its own, and its odometry is
    // what the recording says (poses.txt), reported as is.
    spec.noise.range_sigma_m = 0.0;
    spec.noise.dropout_probability = 0.0;
    spec.noise.mixed_pixels = false;
    spec.odometry.translation_sigma_m = 0.0;
    spec.odometry.rotation_sigma_deg = 0.0;
    return spec;
  }
  if (scene_or_folder.find('/') != std::string::npos || std::filesystem::exists(scene_or_folder)) {
    throw FormatError(scene_or_folder, "is not a range-sequence folder (nor a built-in scene)");
  }
  sensor::SceneSpec scene = sensor::make_builtin_scene(scene_or_folder);
  spec.world = scene.world;
  spec.noise = scene.noise;
  spec.odometry = scene.odometry;
  spec.scanner = scene.scanner;
  spec.name = spec.world->info().name;
  return spec;
}

std::unique_ptr<sensor::SampleSource> make_source(const SourceSpec& spec) {
  return std::make_unique<sensor::SimulatedScanner>(spec.world, spec.scanner, spec.noise,
                                                    spec.odometry);
}

eval::RunScores run_and_score(const SourceSpec& spec, const LoopConfig& config,
                              const EvalOptions& options) {
  if (options.warmup_frames < 0) throw ConfigError("eval.warmup_frames", "must be >= 0");
  FoveationLoop loop(make_source(spec), config);
  const ScanGeometry& geometry = loop.geometry();
  const std::uint64_t frames = options.frames.value_or(spec.world->info().frames);
  const auto warmup = static_cast<std::uint64_t>(options.warmup_frames);

  eval::RunScores run;
  for (std::uint64_t f = 0; f < frames; ++f) {
    StepResult step = loop.step();
    const Frame& frame = step.frame;
    run.times.scan_ms.push_back(step.times.scan_ms);
    run.times.receiver_ms.push_back(step.times.receiver_ms);
    if (frame.kind == FrameKind::uniform) {
      run.times.attention_ms.push_back(step.times.attention_ms);
      run.times.planner_ms.push_back(step.times.planner_ms);
    }
    if (f >= warmup && frame.kind == FrameKind::uniform && step.saliency) {
      eval::UnlabelledFrameScore u;
      u.frame = frame.number;
      u.salient_share = eval::salient_share(step.saliency->saliency, frame.valid);
      if (step.plan && step.plan->salient) {
        u.plan_salient = true;
        u.band = eval::band_scores(step.plan->plan.elevation_rad, step.plan->regions,
                                   geometry.field_band());
      }
      run.unlabelled.push_back(u);
    }
    if (f >= warmup && frame.kind == FrameKind::uniform && frame.has_truth() && step.saliency &&
        cv::countNonZero(frame.truth == kTruthMoving) > 0) {
      eval::UniformFrameScore score;
      score.frame = frame.number;
      score.saliency = eval::saliency_scores(step.saliency->saliency, frame.truth);
      score.segmentation = eval::segmentation_scores(step.saliency->saliency, frame.truth);
      run.uniform.push_back(score);
    }
    if (f >= warmup && frame.kind == FrameKind::zoomed) {
      ++run.zoomed_frames_total;
      const double mid_s = 0.5 * (frame.start_time_s + frame.end_time_s);
      const auto extent =
          spec.world->moving_extent(mid_s, static_cast<std::uint32_t>(f), geometry.field());
      if (extent && !extent->empty()) {
        if (const auto inc = eval::frame_rate_increase(frame.row_elevation_rad, *extent,
                                                       geometry.field_band())) {
          eval::ZoomedFrameScore z;
          z.frame = frame.number;
          z.plan_fallback = frame.plan_fallback;
          z.source_uniform_frame = frame.plan.source_uniform_frame;
          z.increase = *inc;
          if (const auto objects = spec.world->moving_extents_by_object(
                  mid_s, static_cast<std::uint32_t>(f), geometry.field())) {
            for (const sensor::ObjectExtent& o : *objects) {
              if (const auto oi = eval::frame_rate_increase(frame.row_elevation_rad, o.extent,
                                                            geometry.field_band())) {
                z.objects.push_back(eval::ObjectIncrease{o.name, *oi});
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

eval::SourceEvaluation evaluate_source(const SourceSpec& spec, const LoopConfig& config,
                                       const EvalOptions& options) {
  eval::SourceEvaluation result;
  result.name = spec.name;
  result.attention = config.attention.algorithm;
  result.planner = config.planner.algorithm;
  result.frames = options.frames.value_or(spec.world->info().frames);
  result.warmup_frames = options.warmup_frames;
  result.has_truth = spec.world->info().has_truth;

  LoopConfig with = config;
  with.attention.background.heuristics = true;
  result.with_heuristics = run_and_score(spec, with, options);

  LoopConfig without = config;
  without.attention.background.heuristics = false;
  EvalOptions quiet = options;
  quiet.observer = nullptr;
  result.without_heuristics = run_and_score(spec, without, quiet);
  return result;
}

}  // namespace fovea::loop
