#include "wta_planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "fovea/core/units.hpp"

namespace fovea::planner::detail {
namespace {

// Hint rows come from the same geometry as the map's rows; the tolerance only absorbs rounding.
bool same_row(double a, double b) { return std::abs(a - b) <= 1e-9; }

// Which end of the run of map rows [first, last] a hint (an edge hint or a reach) is for: the
// end whose row is the hint's inner row, with the hint's outer row the next map row beyond it.
enum class HintEnd { none, top, bottom };
HintEnd hint_end(const EdgeHint& h, std::size_t first, std::size_t last,
                 const std::vector<double>& el) {
  if (!std::isfinite(h.bound_rad)) return HintEnd::none;
  if (first > 0 && same_row(h.inner_row_rad, el[first]) &&
      same_row(h.outer_row_rad, el[first - 1])) {
    return HintEnd::top;
  }
  if (last + 1 < el.size() && same_row(h.inner_row_rad, el[last]) &&
      same_row(h.outer_row_rad, el[last + 1])) {
    return HintEnd::bottom;
  }
  return HintEnd::none;
}

// A hint's bound at the plan's target time: moved at its rate (outwards, or inwards for a
// negative rate) over the time since it was measured (not when either time is unknown, nor
// backwards in time). The band's clamps keep an inward move from ending it inside its end row.
double bound_at(const EdgeHint& h, std::optional<double> target_time_s) {
  if (!target_time_s || !std::isfinite(*target_time_s) || !std::isfinite(h.time_s) ||
      h.rate_rad_s == 0.0 || !std::isfinite(h.rate_rad_s)) {
    return h.bound_rad;
  }
  const double outwards = h.rate_rad_s * std::max(0.0, *target_time_s - h.time_s);
  return h.top() ? h.bound_rad + outwards : h.bound_rad - outwards;
}

// Why a map cannot be planned from, or nullopt. Only called for a non-empty map.
std::optional<std::string> map_problem(const SaliencyMap& map) {
  const auto rows = static_cast<std::size_t>(map.saliency.rows);
  const auto& el = map.row_elevation_rad;
  std::ostringstream why;
  if (el.size() != rows) {
    why << "saliency map has " << rows << " rows but " << el.size() << " row elevations";
    return why.str();
  }
  for (std::size_t i = 0; i < rows; ++i) {
    if (!std::isfinite(el[i])) {
      why << "row " << i << " elevation is not finite";
      return why.str();
    }
    if (i > 0 && !(el[i] < el[i - 1])) {
      why << "row elevations must strictly decrease (top first): row " << i << " ("
          << rad_to_deg(el[i]) << " deg) is not below row " << i - 1 << " ("
          << rad_to_deg(el[i - 1]) << " deg)";
      return why.str();
    }
  }
  return std::nullopt;
}

// The optical resolution as the least spacing of neighbouring lines, capped at the uniform
// spacing V / N (the most N lines can get).
double min_line_spacing(const ScanGeometry& geometry) {
  return std::min(deg_to_rad(geometry.config().optical_resolution_deg),
                  geometry.fov_v_rad() / geometry.lines_per_frame());
}

// The fewest lines over `length` that keep consecutive lines at most `step` (> 0) apart; the
// slack keeps a length of exactly k steps at k lines.
int lines_within_step(double length, double step) {
  return static_cast<int>(std::ceil(length / step * (1.0 - 1e-12)));
}

void use_uniform_plan(const ScanGeometry& geometry, PlanResult& result) {
  result.plan.kind = FrameKind::uniform;
  const int n = geometry.lines_per_frame();
  result.plan.elevation_rad.resize(static_cast<std::size_t>(n));  // capacity reused
  for (int i = 0; i < n; ++i) {
    result.plan.elevation_rad[static_cast<std::size_t>(i)] = geometry.uniform_elevation_rad(i, n);
  }
  result.salient = false;
  result.regions.clear();
}

}  // namespace

WtaPlanner::WtaPlanner(const WtaConfig& config, std::optional<MultiConfig> multi)
    : config_(config), multi_(multi) {
  config_.validate();
  if (multi_) multi_->validate();
}

PlanResult WtaPlanner::plan(const SaliencyMap& map, const ScanGeometry& geometry,
                            std::uint64_t sequence) {
  PlanResult result;
  plan_into(map, geometry, sequence, PlanContext{}, result);
  return result;
}

PlanResult WtaPlanner::plan(const SaliencyMap& map, const ScanGeometry& geometry,
                            std::uint64_t sequence, const PlanContext& context) {
  PlanResult result;
  plan_into(map, geometry, sequence, context, result);
  return result;
}

// Step 4's band of a (trimmed) run: each end at its row's cell boundary grown by the margin,
// unless an edge hint locates that end more finely (PlanContext::edge_hints): one for the same
// rows, else one for the same side whose bound the map agrees with (beyond the end row, inside
// the default end).
ElevationInterval WtaPlanner::band_of(const Run& run, const std::vector<double>& el, double margin,
                                      const ElevationInterval& field,
                                      const std::vector<EdgeHint>& hints,
                                      std::optional<double> target_time_s, int& refined,
                                      HintedEnds& hinted) const {
  const auto first = static_cast<std::size_t>(run.first);
  const auto last = static_cast<std::size_t>(run.last);
  const ElevationInterval fallback{bound_rad_[first] + margin, bound_rad_[last + 1] - margin};
  ElevationInterval band = fallback;
  hinted = HintedEnds{};
  for (const EdgeHint& h : hints) {
    switch (hint_end(h, first, last, el)) {
      case HintEnd::top:
        band.top_rad = std::clamp(bound_at(h, target_time_s), el[first], fallback.top_rad);
        hinted.top = true;
        break;
      case HintEnd::bottom:
        band.bottom_rad = std::clamp(bound_at(h, target_time_s), fallback.bottom_rad, el[last]);
        hinted.bottom = true;
        break;
      case HintEnd::none:
        break;
    }
  }
  // No hint for these rows: one measured on other rows (the edge crossed a row since) that
  // this map agrees with.
  std::optional<double> other_top, other_bottom;
  for (const EdgeHint& h : hints) {
    if (hinted.top && hinted.bottom) break;
    if (!std::isfinite(h.bound_rad)) continue;
    const double bound = bound_at(h, target_time_s);
    if (h.top()) {
      if (first > 0 && bound >= el[first] && bound < fallback.top_rad) {
        other_top = std::max(other_top.value_or(bound), bound);
      }
    } else if (last + 1 < el.size() && bound <= el[last] && bound > fallback.bottom_rad) {
      other_bottom = std::min(other_bottom.value_or(bound), bound);
    }
  }
  if (!hinted.top && other_top) {
    band.top_rad = *other_top;
    hinted.top = true;
  }
  if (!hinted.bottom && other_bottom) {
    band.bottom_rad = *other_bottom;
    hinted.bottom = true;
  }
  refined += static_cast<int>(hinted.top) + static_cast<int>(hinted.bottom);
  band.top_rad = std::clamp(band.top_rad, field.bottom_rad, field.top_rad);
  band.bottom_rad = std::clamp(band.bottom_rad, field.bottom_rad, field.top_rad);
  return band;
}

ElevationInterval WtaPlanner::reach_of(const Run& run, const std::vector<double>& el,
                                       const ElevationInterval& band,
                                       const std::vector<EdgeHint>& reaches) const {
  const auto first = static_cast<std::size_t>(run.first);
  const auto last = static_cast<std::size_t>(run.last);
  ElevationInterval reach = band;
  for (const EdgeHint& h : reaches) {
    switch (hint_end(h, first, last, el)) {
      case HintEnd::top:
        reach.top_rad = std::max(reach.top_rad, h.bound_rad);
        break;
      case HintEnd::bottom:
        reach.bottom_rad = std::min(reach.bottom_rad, h.bound_rad);
        break;
      case HintEnd::none:
        break;
    }
  }
  return reach;
}

void WtaPlanner::plan_into(const SaliencyMap& map, const ScanGeometry& geometry,
                           std::uint64_t sequence, const PlanContext& context, PlanResult& result) {
  const auto start = std::chrono::steady_clock::now();
  // Every field is overwritten below; the vectors and the error string keep their capacity.
  result.salient = false;
  result.regions.clear();
  result.row_score.clear();
  result.density_per_deg.clear();
  result.error.clear();
  result.compute_ms = 0.0;
  result.refined_ends = 0;
  result.plan.sequence = sequence;
  result.plan.source_uniform_frame = static_cast<std::int64_t>(map.frame);
  const auto finish = [&] {
    result.compute_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  };

  if (map.saliency.empty()) {
    use_uniform_plan(geometry, result);
    finish();
    return;
  }
  if (auto problem = map_problem(map)) {
    result.error = std::move(*problem);
    use_uniform_plan(geometry, result);
    finish();
    return;
  }

  // Steps 1-2: per-row maximum, smoothed with sigma converted to rows by the mean row spacing.
  const int rows = map.saliency.rows;
  const auto& el = map.row_elevation_rad;
  row_bounds(el, geometry.fov_v_rad());
  row_maxima(map.saliency);
  const double spacing_deg =
      rows > 1 ? rad_to_deg(el.front() - el.back()) / (rows - 1) : rad_to_deg(geometry.fov_v_rad());
  smooth_rows(config_.row_filter_sigma_deg / spacing_deg);
  result.row_score.assign(score_.begin(), score_.end());

  // Multi-region: every run (MultiConfig's steps 5-7).
  if (multi_) {
    all_runs(runs_);
    std::sort(runs_.begin(), runs_.end(),
              [](const Run& a, const Run& b) { return a.total > b.total; });
    if (!runs_.empty()) {
      const double floor_total = multi_->min_weight_share * runs_.front().total;
      std::erase_if(runs_, [&](const Run& r) { return r.total < floor_total; });
      if (runs_.size() > static_cast<std::size_t>(multi_->max_regions)) {
        runs_.resize(static_cast<std::size_t>(multi_->max_regions));
      }
    }
    if (runs_.empty()) {
      use_uniform_plan(geometry, result);
    } else {
      std::sort(runs_.begin(), runs_.end(),
                [](const Run& a, const Run& b) { return a.first < b.first; });  // top first
      const ElevationInterval field = geometry.field_band();
      const double margin = deg_to_rad(config_.margin_deg);
      bands_.clear();
      band_reach_.clear();
      band_hinted_.clear();
      weights_.clear();
      for (Run& run : runs_) {
        trim_to_raw(run);
        HintedEnds hinted;
        bands_.push_back(band_of(run, el, margin, field, context.edge_hints, context.target_time_s,
                                 result.refined_ends, hinted));
        band_reach_.push_back(reach_of(run, el, bands_.back(), context.reach_hints));
        band_hinted_.push_back(hinted);
        weights_.push_back(run.total);
      }
      lay_out_multi(bands_, band_reach_, band_hinted_, weights_, geometry, result);
    }
  } else if (const std::optional<std::size_t> winner = winning_run()) {
    // Steps 3-5: the winning run (or the span over it and its neighbours), its band, the lines.
    Run run = runs_[*winner];
    trim_to_raw(run);
    const ElevationInterval field = geometry.field_band();
    const double margin = deg_to_rad(config_.margin_deg);
    if (config_.merge_runs && runs_.size() > 1) {
      run = merged_run(*winner, field, margin, band_need(geometry).extent_rad);
    }
    HintedEnds hinted;
    const ElevationInterval band = band_of(run, el, margin, field, context.edge_hints,
                                           context.target_time_s, result.refined_ends, hinted);
    lay_out_lines(band, reach_of(run, el, band, context.reach_hints), hinted, geometry, result);
  } else {
    use_uniform_plan(geometry, result);
  }
  line_density(result);

  // Defensive: the layout above is built to pass check_plan (the tests hold it to that, with
  // error empty); should it ever not, send the uniform plan and say why rather than a plan the
  // mirror would reject.
  if (auto why = check_plan(result.plan, geometry)) {
    result.error = "planner made an invalid plan (" + *why + "); uniform plan used instead";
    use_uniform_plan(geometry, result);
    result.refined_ends = 0;
    line_density(result);
  }
  finish();
}

void WtaPlanner::row_bounds(const std::vector<double>& el, double fov_v_rad) {
  const std::size_t n = el.size();
  bound_rad_.resize(n + 1);
  // The outermost rows cover as far beyond their centre as to their only neighbour's midpoint;
  // a single row covers a whole field's height around itself.
  const double first_gap = n > 1 ? el[0] - el[1] : fov_v_rad;
  const double last_gap = n > 1 ? el[n - 2] - el[n - 1] : fov_v_rad;
  bound_rad_[0] = el[0] + 0.5 * first_gap;
  for (std::size_t i = 1; i < n; ++i) bound_rad_[i] = 0.5 * (el[i - 1] + el[i]);
  bound_rad_[n] = el[n - 1] - 0.5 * last_gap;
}

void WtaPlanner::row_maxima(const cv::Mat1f& saliency) {
  row_max_.resize(static_cast<std::size_t>(saliency.rows));
  for (int r = 0; r < saliency.rows; ++r) {
    const float* p = saliency[r];
    // `v > m` is false for NaN, so NaN (and anything below 0) counts as 0.
    float m = 0.0f;
    for (int c = 0; c < saliency.cols; ++c) {
      if (p[c] > m) m = p[c];
    }
    row_max_[static_cast<std::size_t>(r)] = std::min(static_cast<double>(m), 1.0);
  }
}

void WtaPlanner::smooth_rows(double sigma_rows) {
  const int n = static_cast<int>(row_max_.size());
  score_.resize(row_max_.size());
  if (!(sigma_rows > 0.0)) {
    std::copy(row_max_.begin(), row_max_.end(), score_.begin());
    return;
  }
  // OpenCV's Gaussian taps, cached per sigma; the 1-D convolution itself is a few lines here
  // because cv::GaussianBlur would rebuild its kernel and filter engine (allocating) per call.
  if (sigma_rows != kernel_sigma_rows_) {
    const int radius = std::max(1, static_cast<int>(std::ceil(3.0 * sigma_rows)));
    const cv::Mat taps = cv::getGaussianKernel(2 * radius + 1, sigma_rows, CV_64F);
    kernel_.assign(taps.ptr<double>(), taps.ptr<double>() + taps.total());
    kernel_sigma_rows_ = sigma_rows;
  }
  const int radius = static_cast<int>(kernel_.size() / 2);
  padded_.resize(static_cast<std::size_t>(n + 2 * radius));
  for (int j = 0; j < n + 2 * radius; ++j) {
    padded_[static_cast<std::size_t>(j)] = row_max_[static_cast<std::size_t>(
        cv::borderInterpolate(j - radius, n, cv::BORDER_REFLECT))];
  }
  for (int i = 0; i < n; ++i) {
    double sum = 0.0;
    for (std::size_t k = 0; k < kernel_.size(); ++k) {
      sum += kernel_[k] * padded_[static_cast<std::size_t>(i) + k];
    }
    score_[static_cast<std::size_t>(i)] = sum;
  }
}

std::optional<std::size_t> WtaPlanner::winning_run() {
  all_runs(runs_);
  std::optional<std::size_t> best;
  for (std::size_t i = 0; i < runs_.size(); ++i) {
    if (!best || runs_[i].total > runs_[*best].total) best = i;  // ties: the upper run
  }
  return best;
}

WtaPlanner::BandNeed WtaPlanner::band_need(const ScanGeometry& geometry) const {
  const int n_lines = geometry.lines_per_frame();
  BandNeed need;
  need.lines = std::clamp(static_cast<int>(std::lround((1.0 - config_.outside_share) * n_lines)), 1,
                          n_lines);
  need.min_spacing_rad = min_line_spacing(geometry);
  need.extent_rad = std::min(need.lines * need.min_spacing_rad, geometry.fov_v_rad());
  return need;
}

// Step 3's merge: every span runs_[i..j] with i <= winner <= j, its band as steps 4-5 lay it
// out without hints (cells grown by the margin, widened about the centre to `needed_rad`,
// shifted inwards at the field's edges); the most salient mass per degree wins, the winner
// alone on ties. O(runs^2 rows), with a handful of runs in practice.
WtaPlanner::Run WtaPlanner::merged_run(std::size_t winner, const ElevationInterval& field,
                                       double margin, double needed_rad) const {
  const auto density = [&](Run span) {
    trim_to_raw(span);
    double top = std::clamp(bound_rad_[static_cast<std::size_t>(span.first)] + margin,
                            field.bottom_rad, field.top_rad);
    double bottom = std::clamp(bound_rad_[static_cast<std::size_t>(span.last) + 1] - margin,
                               field.bottom_rad, field.top_rad);
    grow_towards(top, bottom, std::min(needed_rad, field.extent_rad()) - (top - bottom),
                 field.top_rad, field.bottom_rad);
    return std::pair{span, top > bottom ? salient_mass(top, bottom) / (top - bottom) : 0.0};
  };
  auto [best, best_density] = density(runs_[winner]);
  for (std::size_t i = 0; i <= winner; ++i) {
    double total = 0.0;  // the span's runs' totals (its gaps score below the threshold)
    for (std::size_t k = i; k < winner; ++k) total += runs_[k].total;
    for (std::size_t j = winner; j < runs_.size(); ++j) {
      total += runs_[j].total;
      if (i == winner && j == winner) continue;
      const auto [trimmed, d] = density(Run{runs_[i].first, runs_[j].last, total});
      // Slack: spans widened to the same band (as at the field's edge) tie but for rounding.
      if (d > best_density * (1.0 + 1e-12)) {
        best = trimmed;
        best_density = d;
      }
    }
  }
  return best;
}

double WtaPlanner::salient_mass(double top_rad, double bottom_rad) const {
  double mass = 0.0;
  for (std::size_t i = 0; i < row_max_.size(); ++i) {
    if (row_max_[i] < config_.threshold) continue;
    const double overlap =
        std::min(top_rad, bound_rad_[i]) - std::max(bottom_rad, bound_rad_[i + 1]);
    if (overlap > 0.0) mass += overlap * row_max_[i];
  }
  return mass;
}

// Every salient run, top first.
void WtaPlanner::all_runs(std::vector<Run>& runs) const {
  runs.clear();
  Run current;
  bool inside = false;
  for (int i = 0; i < static_cast<int>(score_.size()); ++i) {
    const double s = score_[static_cast<std::size_t>(i)];
    if (s >= config_.threshold) {
      if (!inside) current = Run{i, i, 0.0};
      inside = true;
      current.last = i;
      current.total += s;
    } else if (inside) {
      runs.push_back(current);
      inside = false;
    }
  }
  if (inside) runs.push_back(current);
}

// MultiConfig's steps 6-7. `bands_in` (top first) may overlap: two runs separated by one
// non-salient row overlap once grown by the margin; they are merged first.
void WtaPlanner::lay_out_multi(const std::vector<ElevationInterval>& bands_in,
                               const std::vector<ElevationInterval>& reaches_in,
                               const std::vector<HintedEnds>& hinted_in,
                               const std::vector<double>& weights_in, const ScanGeometry& geometry,
                               PlanResult& result) {
  const int n_lines = geometry.lines_per_frame();
  const double fov = geometry.fov_v_rad();
  const ElevationInterval field = geometry.field_band();
  const double top_limit = field.top_rad, bottom_limit = field.bottom_rad;
  const double min_spacing = min_line_spacing(geometry);
  const double step = deg_to_rad(geometry.config().max_line_step_deg);

  // Merge overlapping bands (top first on input), pooling their weights.
  // Scratch members (capacity reused: no allocation per plan in steady state).
  std::vector<ElevationInterval>& bands = merged_bands_;
  bands.clear();
  std::vector<ElevationInterval>& reaches = merged_reaches_;
  reaches.clear();
  std::vector<HintedEnds>& hinted = merged_hinted_;
  hinted.clear();
  std::vector<double>& weights = merged_weights_;
  weights.clear();
  for (std::size_t i = 0; i < bands_in.size(); ++i) {
    if (!bands.empty() && bands_in[i].top_rad >= bands.back().bottom_rad) {
      if (bands_in[i].bottom_rad < bands.back().bottom_rad) {  // the merged band ends with it
        bands.back().bottom_rad = bands_in[i].bottom_rad;
        hinted.back().bottom = hinted_in[i].bottom;
      }
      reaches.back().bottom_rad = std::min(reaches.back().bottom_rad, reaches_in[i].bottom_rad);
      weights.back() += weights_in[i];
    } else {
      bands.push_back(bands_in[i]);
      reaches.push_back(reaches_in[i]);
      hinted.push_back(hinted_in[i]);
      weights.push_back(weights_in[i]);
    }
  }

  // Gaps: above the first band, between bands, below the last (length may be 0).
  std::vector<double>& gap_length = gap_length_;
  gap_length.clear();
  gap_length.push_back(top_limit - bands.front().top_rad);
  for (std::size_t i = 1; i < bands.size(); ++i) {
    gap_length.push_back(bands[i - 1].bottom_rad - bands[i].top_rad);
  }
  gap_length.push_back(bands.back().bottom_rad - bottom_limit);
  double gaps_total = 0.0;
  for (double& g : gap_length) {
    g = std::max(g, 0.0);
    gaps_total += g;
  }

  const double share = std::max(multi_->min_outside_share, config_.outside_share);
  int outside = gaps_total > 1e-12 * fov ? static_cast<int>(std::lround(share * n_lines)) : 0;
  outside = std::clamp(outside, 0, n_lines - static_cast<int>(bands.size()));
  std::vector<int>& gap_lines = gap_lines_;
  gap_lines.clear();
  split_by_weight(gap_length, outside, gap_lines);
  if (step > 0.0) {
    for (std::size_t g = 0; g < gap_lines.size(); ++g) {
      const bool inner = g > 0 && g + 1 < gap_lines.size();
      if (inner || gap_lines[g] > 0)
        gap_lines[g] = std::max(gap_lines[g], lines_within_step(gap_length[g], step));
    }
  }
  int used_outside = 0;
  for (int k : gap_lines) used_outside += k;
  std::vector<int>& band_lines = band_lines_;
  band_lines.clear();
  const int inside = n_lines - used_outside;
  bool fallback = inside < static_cast<int>(bands.size());
  if (!fallback) {
    split_by_weight(weights, inside, band_lines);
    for (std::size_t i = 0; i < bands.size(); ++i) {
      if (band_lines[i] < 1) fallback = true;  // every region keeps a line
      if (step > 0.0 && band_lines[i] > 0 && bands[i].extent_rad() / band_lines[i] > step) {
        fallback = true;
      }
    }
  }

  // Widening as for one band (along the object, then from the end no edge hint placed): a
  // band too short for its lines grows, but not into its neighbours nor into the room the gaps
  // beside it need for their own lines.
  if (!fallback) {
    for (std::size_t i = 0; i < bands.size(); ++i) {
      const ElevationInterval limit{
          (i == 0 ? top_limit : bands[i - 1].bottom_rad) - gap_lines[i] * min_spacing,
          (i + 1 == bands.size() ? bottom_limit : bands[i + 1].top_rad) +
              gap_lines[i + 1] * min_spacing};
      grow_band(bands[i], std::min(band_lines[i] * min_spacing, fov), reaches[i], hinted[i], limit);
    }
  }

  const auto lay_out = [&] {
    segments_.clear();
    for (std::size_t i = 0; i <= bands.size(); ++i) {
      const double top = i == 0 ? top_limit : bands[i - 1].bottom_rad;
      const double bottom = i == bands.size() ? bottom_limit : bands[i].top_rad;
      if (gap_lines[i] > 0 && top > bottom) {
        segments_.push_back(Segment{top, bottom, gap_lines[i], false});
      }
      if (i < bands.size()) {
        segments_.push_back(Segment{bands[i].top_rad, bands[i].bottom_rad, band_lines[i], true});
      }
    }
    fit_segments(segments_, min_spacing, field);
    result.plan.kind = FrameKind::zoomed;
    result.plan.elevation_rad.clear();
    result.plan.elevation_rad.reserve(static_cast<std::size_t>(n_lines));
    place_lines(segments_, result.plan.elevation_rad);
  };
  if (!fallback) {
    lay_out();
    fallback = check_plan(result.plan, geometry).has_value();
  }
  if (fallback) {  // all lines over the regions' span: valid whenever the uniform plan is
    const ElevationInterval span{bands.front().top_rad, bands.back().bottom_rad};
    bands.assign(1, span);
    band_lines.assign(1, n_lines);
    gap_lines.assign(2, 0);
    lay_out();
  }
  result.salient = true;
  result.regions.clear();
  for (const Segment& s : segments_) {
    if (s.marked) result.regions.push_back(ElevationInterval{s.top_rad, s.bottom_rad});
  }
}

// Step 4's trim: drop rows at either end of the run whose own maximum is below the threshold
// (they are in the run only because smoothing spread a neighbour's score onto them). A run
// without any such row keeps its span.
void WtaPlanner::trim_to_raw(Run& run) const {
  int first = run.first, last = run.last;
  while (first <= last && row_max_[static_cast<std::size_t>(first)] < config_.threshold) ++first;
  while (last >= first && row_max_[static_cast<std::size_t>(last)] < config_.threshold) --last;
  if (first <= last) {
    run.first = first;
    run.last = last;
  }
}

// Lines for a salient band. N lines in total: `inside` in the band, the rest above and below it
// in proportion to the two lengths, each group at the centres of equal cells (line_layout.hpp).
//
// Optical resolution r: the band is widened (fit_segments) until its lines are >= r apart; r is
// capped at the uniform spacing V / N, the most any N lines can get.
// Step limit s = max_line_step_deg (when > 0): consecutive lines must be <= s apart. Band lines
// are (from the steps below) <= s apart; an outside group of k lines over a length L steps L / k,
// so it needs k >= ceil(L / s): it takes the lines it lacks from the band (the minimum number
// that satisfies the limit). Across a group boundary the step is half of each cell, so it
// holds too. If the band is then left with too few lines for its own step limit (possible only
// with a large band and s near V / N), the outside lines are dropped: N lines over any band fit
// the limit whenever the uniform plan does. A group without lines at either end of the field
// is not crossed, so it needs none.
void WtaPlanner::lay_out_lines(ElevationInterval band, const ElevationInterval& reach,
                               HintedEnds hinted, const ScanGeometry& geometry,
                               PlanResult& result) {
  const int n_lines = geometry.lines_per_frame();
  const double fov = geometry.fov_v_rad();
  const ElevationInterval field = geometry.field_band();
  const double top_limit = field.top_rad, bottom_limit = field.bottom_rad;
  const BandNeed need = band_need(geometry);
  const double step = deg_to_rad(geometry.config().max_line_step_deg);

  // A step limit below V / N cannot stretch N lines over more than N s: shrink the band about
  // its centre. (The uniform plan breaks such a limit too; see Planner::plan.)
  if (step > 0.0 && band.extent_rad() > n_lines * step) {
    const double centre = 0.5 * (band.top_rad + band.bottom_rad);
    band.top_rad = centre + 0.5 * n_lines * step;
    band.bottom_rad = centre - 0.5 * n_lines * step;
  }

  int inside = need.lines;
  grow_band(band, need.extent_rad, reach, hinted, field);
  segments_.assign(1, Segment{band.top_rad, band.bottom_rad, inside, true});
  fit_segments(segments_, need.min_spacing_rad, field);
  const double top = segments_.front().top_rad;
  const double bottom = segments_.front().bottom_rad;

  const double above = top_limit - top;
  const double below = bottom - bottom_limit;
  int outside = n_lines - inside;
  if (above + below <= 1e-12 * fov) outside = 0;  // the band is the whole field
  int n_above = outside > 0 ? static_cast<int>(std::lround(outside * above / (above + below))) : 0;
  int n_below = outside - n_above;
  if (step > 0.0 && outside > 0) {
    if (n_above > 0) n_above = std::max(n_above, lines_within_step(above, step));
    if (n_below > 0) n_below = std::max(n_below, lines_within_step(below, step));
    if (n_lines - n_above - n_below < 1 || (top - bottom) / (n_lines - n_above - n_below) > step) {
      n_above = n_below = 0;
    }
  }
  inside = n_lines - n_above - n_below;

  segments_.clear();
  if (n_above > 0) segments_.push_back(Segment{top_limit, top, n_above, false});
  segments_.push_back(Segment{top, bottom, inside, true});
  if (n_below > 0) segments_.push_back(Segment{bottom, bottom_limit, n_below, false});
  fit_segments(segments_, need.min_spacing_rad, field);  // the band again if it gained lines

  result.plan.kind = FrameKind::zoomed;
  result.plan.elevation_rad.clear();
  result.plan.elevation_rad.reserve(static_cast<std::size_t>(n_lines));
  place_lines(segments_, result.plan.elevation_rad);
  result.salient = true;
  result.regions.clear();
  for (const Segment& s : segments_) {
    if (s.marked) result.regions.push_back(ElevationInterval{s.top_rad, s.bottom_rad});
  }
}

// Along the object (PlanContext::reach_hints): a band too short for its lines at the optical
// resolution grows first where the object goes on, at most as far as it reaches (half the
// shortfall at each end, what one end cannot take going to the other). An end an edge hint
// placed is where the object ends: what is still missing goes to the other end (both ends or
// neither placed: fit_segments widens about the centre).
void WtaPlanner::grow_band(ElevationInterval& band, double needed_rad,
                           const ElevationInterval& reach, HintedEnds hinted,
                           const ElevationInterval& limit) {
  grow_towards(band.top_rad, band.bottom_rad, needed_rad - band.extent_rad(),
               std::min(reach.top_rad, limit.top_rad),
               std::max(reach.bottom_rad, limit.bottom_rad));
  if (hinted.top != hinted.bottom) {
    grow_towards(band.top_rad, band.bottom_rad, needed_rad - band.extent_rad(),
                 hinted.top ? band.top_rad : limit.top_rad,
                 hinted.bottom ? band.bottom_rad : limit.bottom_rad);
  }
}

// Lines per degree in each row's cell (b[i+1], b[i]] (the last row's cell closed below): both
// the cells and the lines run top first, so one merge-like pass counts them.
void WtaPlanner::line_density(PlanResult& result) const {
  const auto& lines = result.plan.elevation_rad;
  const std::size_t rows = bound_rad_.size() - 1;
  result.density_per_deg.assign(rows, 0.0f);
  std::size_t j = 0;
  while (j < lines.size() && lines[j] > bound_rad_[0]) ++j;
  for (std::size_t i = 0; i < rows; ++i) {
    const double lo = bound_rad_[i + 1];
    const bool last = i + 1 == rows;
    int count = 0;
    while (j < lines.size() && (lines[j] > lo || (last && lines[j] >= lo))) {
      ++count;
      ++j;
    }
    result.density_per_deg[i] = static_cast<float>(count / rad_to_deg(bound_rad_[i] - lo));
  }
}

}  // namespace fovea::planner::detail
