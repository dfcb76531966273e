#include "fovea/planner/planner.hpp"

#include <algorithm>
#include <cmath>

#include "fovea/core/errors.hpp"
#include "fovea/core/param_table.hpp"
#include "line_layout.hpp"
#include "predict_planner.hpp"
#include "wta_planner.hpp"

namespace fovea::planner {

ParamTable<WtaConfig> WtaConfig::params() {
  using C = WtaConfig;
  static const Param<C> table[] = {
      real("row_filter_sigma_deg", &C::row_filter_sigma_deg, closed(0, 10),
           "Gaussian smoothing of the per-row maximum, degrees (0: none)"),
      real("threshold", &C::threshold, above(0, 1), "a row scoring below this is not salient"),
      real("margin_deg", &C::margin_deg, closed(0, 30), "band grown by this at each end, degrees"),
      real("outside_share", &C::outside_share, closed(0, 0.9),
           "share of lines spread evenly outside the band"),
      flag("merge_runs", &C::merge_runs,
           "one band over the winner and nearby runs when that has more salient mass per degree "
           "(method motion: 1)"),
  };
  return table;
}
void WtaConfig::validate() const { validate_all(params(), *this, "planner.wta."); }

ParamTable<MultiConfig> MultiConfig::params() {
  using C = MultiConfig;
  static const Param<C> table[] = {
      integer("max_regions", &C::max_regions, closed(1, 16), "regions served at most"),
      real("min_weight_share", &C::min_weight_share, closed(0, 1),
           "runs weaker than this share of the strongest are dropped"),
      real("min_outside_share", &C::min_outside_share, closed(0, 0.9),
           "share of lines kept outside the regions"),
  };
  return table;
}
void MultiConfig::validate() const { validate_all(params(), *this, "planner.multi."); }

ParamTable<PredictConfig> PredictConfig::params() {
  using C = PredictConfig;
  static const Param<C> table[] = {
      flag("enabled", &C::enabled, "regions tracked and predicted to the zoomed frame"),
      real("accel_sigma_deg_s2", &C::accel_sigma_deg_s2, above(0, 1e4),
           "process noise, degrees / s^2"),
      real("measurement_sigma_deg", &C::measurement_sigma_deg, above(0, 10),
           "row quantisation and edge noise, degrees"),
      real("initial_rate_sigma_deg_s", &C::initial_rate_sigma_deg_s, closed(0, 1e3),
           "a new track's rate uncertainty, degrees / s"),
      real("widen_sigmas", &C::widen_sigmas, closed(0, 5), "band grown by this many sigmas"),
      real("max_widen_deg", &C::max_widen_deg, closed(0, 30),
           "widening at most this much at each end, degrees"),
      real("gate_deg", &C::gate_deg, closed(0, 90), "track association distance, degrees"),
      integer("max_coast", &C::max_coast, closed(0, 10), "maps a track survives unmeasured"),
  };
  return table;
}
void PredictConfig::validate() const { validate_all(params(), *this, "planner.predict."); }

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
