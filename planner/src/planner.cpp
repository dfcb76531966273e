#include "fovea/planner/planner.hpp"

#include <algorithm>
#include <cmath>

#include "fovea/core/errors.hpp"
#include "line_layout.hpp"
#include "predict_planner.hpp"
#include "wta_planner.hpp"

namespace fovea::planner {

void WtaConfig::validate() const {
  require_in_range("planner.wta.row_filter_sigma_deg", row_filter_sigma_deg, 0.0, 10.0);
  require_in_half_open("planner.wta.threshold", threshold, 0.0, 1.0);
  require_in_range("planner.wta.margin_deg", margin_deg, 0.0, 30.0);
  require_in_range("planner.wta.outside_share", outside_share, 0.0, 0.9);
}

void MultiConfig::validate() const {
  require_in_range("planner.multi.max_regions", max_regions, 1, 16);
  require_in_range("planner.multi.min_weight_share", min_weight_share, 0.0, 1.0);
  require_in_range("planner.multi.min_outside_share", min_outside_share, 0.0, 0.9);
}

void PredictConfig::validate() const {
  require_in_half_open("planner.predict.accel_sigma_deg_s2", accel_sigma_deg_s2, 0.0, 1e4);
  require_in_half_open("planner.predict.measurement_sigma_deg", measurement_sigma_deg, 0.0, 10.0);
  require_in_range("planner.predict.initial_rate_sigma_deg_s", initial_rate_sigma_deg_s, 0.0,
                   1e3);
  require_in_range("planner.predict.widen_sigmas", widen_sigmas, 0.0, 5.0);
  require_in_range("planner.predict.max_widen_deg", max_widen_deg, 0.0, 30.0);
  require_in_range("planner.predict.gate_deg", gate_deg, 0.0, 90.0);
  require_in_range("planner.predict.max_coast", max_coast, 0, 10);
}

double frame_mid_time_s(const ScanGeometry& geometry, std::uint64_t frame) {
  return geometry.line_start_s(frame, 0) +
         0.5 * geometry.lines_per_frame() * geometry.line_period_s();
}

namespace {
std::string algorithm_names() {
  std::string names;
  for (const auto& info : planner_algorithms()) {
    if (!names.empty()) names += ", ";
    names += info.name;
  }
  return names;
}
}  // namespace

void PlannerConfig::validate() const {
  const auto known = planner_algorithms();
  if (std::none_of(known.begin(), known.end(),
                   [&](const PlannerAlgorithmInfo& info) { return info.name == algorithm; })) {
    throw ConfigError("planner.algorithm", "unknown algorithm '" + algorithm +
                                               "', must be one of: " + algorithm_names());
  }
  wta.validate();
  multi.validate();
  predict.validate();
}

std::vector<PlannerAlgorithmInfo> planner_algorithms() {
  return {{"wta",
           "winner-takes-all (paper Section 4.1): the vertical band of rows with the highest "
           "total smoothed per-row maximum saliency gets the zoomed frame's lines"},
          {"multi",
           "multi-region (fovea): every salient band shares the lines in proportion to its total "
           "score, a minimum share of lines stays outside so that new objects are seen"}};
}

std::unique_ptr<Planner> make_planner(const PlannerConfig& config) {
  config.validate();
  // validate() admits only the names listed in planner_algorithms().
  std::unique_ptr<Planner> base =
      config.algorithm == "multi"
          ? std::make_unique<detail::WtaPlanner>(config.wta, config.multi)
          : std::make_unique<detail::WtaPlanner>(config.wta);
  if (!config.predict.enabled) return base;
  return std::make_unique<detail::PredictPlanner>(std::move(base), config);
}

std::vector<double> spread_lines(const std::vector<ElevationInterval>& intervals, int lines,
                                 double min_spacing_rad, double half_fov_rad) {
  return spread_lines(intervals, lines, min_spacing_rad,
                      ElevationInterval{half_fov_rad, -half_fov_rad});
}

std::vector<double> spread_lines(const std::vector<ElevationInterval>& intervals, int lines,
                                 double min_spacing_rad, const ElevationInterval& field) {
  std::vector<double> elevation_rad;
  if (lines <= 0 || !(field.top_rad > field.bottom_rad)) return elevation_rad;
  std::vector<ElevationInterval> clipped;
  clipped.reserve(intervals.size());
  for (const ElevationInterval& iv : intervals) {
    if (!std::isfinite(iv.top_rad) || !std::isfinite(iv.bottom_rad)) continue;
    const double top =
        std::clamp(std::max(iv.top_rad, iv.bottom_rad), field.bottom_rad, field.top_rad);
    const double bottom =
        std::clamp(std::min(iv.top_rad, iv.bottom_rad), field.bottom_rad, field.top_rad);
    clipped.push_back(ElevationInterval{top, bottom});
  }
  clipped = merge_intervals(std::move(clipped));
  if (clipped.empty()) clipped.push_back(field);

  std::vector<double> lengths;
  lengths.reserve(clipped.size());
  for (const ElevationInterval& iv : clipped) lengths.push_back(iv.extent_rad());
  std::vector<int> counts;
  detail::split_by_weight(lengths, lines, counts);

  std::vector<detail::Segment> segments;
  segments.reserve(clipped.size());
  for (std::size_t i = 0; i < clipped.size(); ++i) {
    segments.push_back(
        detail::Segment{clipped[i].top_rad, clipped[i].bottom_rad, counts[i], false});
  }
  const double spacing = std::min(std::max(min_spacing_rad, 0.0), field.extent_rad() / lines);
  detail::fit_segments(segments, spacing, field);
  elevation_rad.reserve(static_cast<std::size_t>(lines));
  detail::place_lines(segments, elevation_rad);
  return elevation_rad;
}

}  // namespace fovea::planner
