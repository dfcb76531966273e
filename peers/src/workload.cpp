#include "fovea/peers/workload.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "fovea/loop/foveation_loop.hpp"
#include "fovea/loop/source.hpp"

namespace fovea::peers {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// Forwards to the simulator and keeps a copy of every scanned frame.
class RecordingSource final : public sensor::SampleSource {
 public:
  RecordingSource(std::unique_ptr<sensor::SampleSource> inner, std::vector<ScannedFrame>* out)
      : inner_(std::move(inner)), out_(out) {}
  const ScanGeometry& geometry() const override { return inner_->geometry(); }
  std::optional<std::uint64_t> frames() const override { return inner_->frames(); }
  bool has_truth() const override { return inner_->has_truth(); }
  ScannedFrame scan(std::uint64_t frame, const MirrorPlan* plan) override {
    ScannedFrame s = inner_->scan(frame, plan);
    out_->push_back(s);
    return s;
  }
  std::uint64_t fallbacks() const override { return inner_->fallbacks(); }

 private:
  std::unique_ptr<sensor::SampleSource> inner_;
  std::vector<ScannedFrame>* out_;
};

/// n values spanning [first, last] as the centres of n equal cells of the old grid's span.
std::vector<double> resample_angles(const std::vector<double>& old, int n) {
  std::vector<double> out(static_cast<std::size_t>(n));
  const int m = static_cast<int>(old.size());
  if (m == 1) {
    out.assign(out.size(), old.front());
    return out;
  }
  // Old cell i covers [i, i + 1) in index units, centre i + 0.5; new cell k maps to the
  // index position (k + 0.5) m / n - 0.5, interpolated linearly (extrapolated at the ends).
  for (int k = 0; k < n; ++k) {
    const double x = (k + 0.5) * m / n - 0.5;
    int i = static_cast<int>(x);
    i = std::min(std::max(i, 0), m - 2);
    const double t = x - i;
    out[static_cast<std::size_t>(k)] =
        old[static_cast<std::size_t>(i)] * (1 - t) + old[static_cast<std::size_t>(i + 1)] * t;
  }
  return out;
}

}  // namespace

SceneRecording record_scene(const std::string& scene, const loop::LoopConfig& config,
                            std::optional<std::uint64_t> frames) {
  const loop::SourceSpec spec = loop::resolve_source(scene);
  SceneRecording r;
  r.scene = spec.name;
  loop::FoveationLoop fl(std::make_unique<RecordingSource>(loop::make_source(spec), &r.scanned),
                         config);
  r.geometry = fl.geometry();
  const std::uint64_t n = frames.value_or(spec.world->info().frames);
  r.scanned.reserve(n);
  for (std::uint64_t f = 0; f < n; ++f) {
    const auto t0 = Clock::now();
    loop::StepResult step = fl.step();
    const double ms = ms_since(t0);
    // Includes the recorder's copy of the samples (~1.4 MB, far below the ray casting's ms).
    r.step_ms.push_back(ms);
    r.scan_ms.push_back(step.times.scan_ms);
    if (step.frame.kind == FrameKind::uniform) r.uniform.push_back(deep_copy(step.frame));
    fl.recycle(std::move(step.frame));
  }
  return r;
}

Frame upscale_frame(const Frame& frame, int width, int height) {
  if (width < 1 || height < 1) {
    throw std::invalid_argument("upscale_frame: width and height must be >= 1, got " +
                                std::to_string(width) + " x " + std::to_string(height));
  }
  if (frame.range_m.empty() || frame.row_elevation_rad.empty() || frame.col_azimuth_rad.empty()) {
    throw std::invalid_argument("upscale_frame: empty frame or angle vectors");
  }
  Frame out = frame;
  const cv::Size size(width, height);
  cv::resize(frame.range_m, out.range_m, size, 0, 0, cv::INTER_NEAREST);
  cv::resize(frame.intensity, out.intensity, size, 0, 0, cv::INTER_NEAREST);
  cv::resize(frame.valid, out.valid, size, 0, 0, cv::INTER_NEAREST);
  if (!frame.truth.empty()) cv::resize(frame.truth, out.truth, size, 0, 0, cv::INTER_NEAREST);
  if (!frame.missing.empty()) {
    cv::resize(frame.missing, out.missing, size, 0, 0, cv::INTER_NEAREST);
  }
  out.row_elevation_rad = resample_angles(frame.row_elevation_rad, height);
  out.col_azimuth_rad = resample_angles(frame.col_azimuth_rad, width);
  out.missing_samples =
      out.missing.empty() ? 0 : static_cast<std::size_t>(cv::countNonZero(out.missing));
  return out;
}

ReplayPipeline::ReplayPipeline(const ScanGeometry& geometry, const loop::LoopConfig& config,
                               bool reuse_buffers)
    : geometry_(geometry),
      reuse_(reuse_buffers),
      assembler_(geometry, (config.validate(), config.receiver)),
      foveation_(config) {}

bool ReplayPipeline::step(const ScannedFrame& scanned) {
  assembler_.begin(scanned.info);
  assembler_.add(scanned.samples);
  frame_ = assembler_.finish(reuse_ ? std::move(frame_) : Frame{});
  if (frame_.kind != FrameKind::uniform) {
    foveation_.observe_zoomed(frame_);
    return false;
  }
  if (!reuse_) map_ = SaliencyMap{};  // a new map each frame, as FoveationLoop::step() makes
  plan_ = std::move(foveation_.plan_uniform(frame_, geometry_, map_).plan);
  return true;
}

}  // namespace fovea::peers
