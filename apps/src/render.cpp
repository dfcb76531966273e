#include "render.hpp"

#include <algorithm>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>

#include "fovea/viz/render.hpp"

namespace fovea::app {

cv::Mat3b frame_panel(const Frame& frame, double fov_h_rad, double fov_v_rad, double max_range_m,
                      const std::string& caption) {
  auto view = [&](const cv::Mat3b& image) {
    cv::Mat3b v = viz::as_scanned(image, fov_h_rad, fov_v_rad, 2);
    if (frame.has_truth()) viz::draw_truth_outline(v, frame.truth);
    return v;
  };
  return viz::hconcat_padded(
      {viz::label(view(viz::colorize_range(frame.range_m, frame.valid, max_range_m)),
                  caption + ": range (near red, far blue), truth green"),
       viz::label(view(viz::colorize_intensity(frame.intensity, frame.valid)), "intensity")});
}

// The colour scale's far end for range images: the 98th percentile of the frame's valid
// ranges (a room's far wall, not the sensor's 20 m limit that no return reaches).
void write_png(const std::filesystem::path& path, const cv::Mat& image) {
  if (!cv::imwrite(path.string(), image)) {
    throw std::runtime_error("cannot write " + path.string());
  }
}

void write_step_png(const std::filesystem::path& folder, const loop::SourceSpec& spec,
                    const loop::StepResult& step, const ScanGeometry& g) {
  const Frame& f = step.frame;
  const std::string caption = std::string(to_string(f.kind)) + " frame " + std::to_string(f.number);
  std::vector<cv::Mat3b> rows{frame_panel(
      f, g.fov_h_rad(), g.fov_v_rad(),
      viz::display_range_m(f.range_m, f.valid, spec.world->info().max_range_m), caption)};
  if (step.saliency) {
    cv::Mat3b sal = viz::as_scanned(viz::colorize_saliency(step.saliency->saliency), g.fov_h_rad(),
                                    g.fov_v_rad(), 2);
    if (f.has_truth()) viz::draw_truth_outline(sal, f.truth);
    if (step.plan && !step.plan->density_per_deg.empty()) {
      std::vector<double> d(step.plan->density_per_deg.begin(), step.plan->density_per_deg.end());
      sal = viz::with_profile(sal, d, 80);
    }
    rows.push_back(viz::label(sal, "saliency, line density of the plan (yellow)"));
  }
  char name[64];
  std::snprintf(name, sizeof name, "_%06llu.png", static_cast<unsigned long long>(f.number));
  write_png(folder / (spec.name + name), viz::vconcat_padded(rows));
}

}  // namespace fovea::app
