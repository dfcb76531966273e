#include "fovea/planner/edge_refiner.hpp"

#include <algorithm>
#include <cmath>

#include "fovea/core/errors.hpp"
#include "fovea/core/param_table.hpp"
#include "fovea/core/units.hpp"

namespace fovea::planner {
namespace {

constexpr std::size_t kReferencesKept = 4;  // pipeline depth up to 1 needs 2; a margin
// A zoomed line nearer an end row than this samples what the row did (the planner puts lines
// at band cells, not at rows, so a line can fall on a row by chance).
constexpr double kAtRowDeg = 0.01;

}  // namespace

ParamTable<RefineConfig> RefineConfig::params() {
  using C = RefineConfig;
  static const Param<C> table[] = {
      flag("enabled", &C::enabled, "the loop refines the planner's band ends"),
      real("range_tolerance_m", &C::range_tolerance_m, above(0, 10),
           "a zoomed sample this close to the object's range sees it, metres"),
      real("search_deg", &C::search_deg, closed(0, 20),
           "the end row's salient columns widened by this at each side, degrees"),
      real("min_column_share", &C::min_column_share, above(0, 1),
           "share of the end row's salient columns a line must see"),
      real("margin_deg", &C::margin_deg, closed(0, 5),
           "added beyond the first line off the object, degrees"),
      real("inward_min_rows", &C::inward_min_rows, closed(0, 10),
           "inward moves smaller than this are jitter, map rows"),
      real("probe_lines", &C::probe_lines, closed(0, 20), "the probe's reach, line spacings"),
  };
  return table;
}

void RefineConfig::validate() const { validate_all(params(), *this, "loop.refine."); }

EdgeRefiner::EdgeRefiner(const RefineConfig& config, double threshold)
    : config_((config.validate(), config)), threshold_(threshold) {
  require_in_half_open("planner.wta.threshold", threshold, 0.0, 1.0);
}

void EdgeRefiner::observe_uniform(const Frame& uniform, const SaliencyMap& map) {
  reaches_.clear();
  const int rows = map.saliency.rows, cols = map.saliency.cols;
  if (rows < 2 || cols < 1 || uniform.height() != rows || uniform.width() != cols ||
      map.row_elevation_rad.size() != static_cast<std::size_t>(rows) ||
      uniform.valid.size() != uniform.range_m.size()) {
    return;
  }
  const std::vector<double>& el = map.row_elevation_rad;
  Reference ref;
  ref.frame = map.frame;
  ref.width = cols;
  ref.row_spacing_rad = (el.front() - el.back()) / (rows - 1);
  if (!(ref.row_spacing_rad > 0.0)) return;

  std::vector<char> salient(static_cast<std::size_t>(rows));
  for (int r = 0; r < rows; ++r) {
    const float* s = map.saliency[r];
    bool any = false;
    for (int c = 0; c < cols && !any; ++c) any = s[c] >= threshold_;
    salient[static_cast<std::size_t>(r)] = any;
  }
  const double col_spacing =
      cols > 1 && uniform.col_azimuth_rad.size() == static_cast<std::size_t>(cols)
          ? std::abs(uniform.col_azimuth_rad.front() - uniform.col_azimuth_rad.back()) / (cols - 1)
          : 0.0;
  const int reach = col_spacing > 0.0
                        ? static_cast<int>(std::ceil(deg_to_rad(config_.search_deg) / col_spacing))
                        : 0;
  std::vector<float> ranges;
  const auto add_end = [&](int inner, int outer, bool top) {
    End end;
    end.inner_row_rad = el[static_cast<std::size_t>(inner)];
    end.outer_row_rad = el[static_cast<std::size_t>(outer)];
    end.top = top;
    const float* s = map.saliency[inner];
    const float* range = uniform.range_m[inner];
    const std::uint8_t* valid = uniform.valid[inner];
    ranges.clear();
    int first = cols, last = -1;
    for (int c = 0; c < cols; ++c) {
      if (s[c] >= threshold_ && valid[c] && range[c] > 0.0f && std::isfinite(range[c])) {
        ranges.push_back(range[c]);
        first = std::min(first, c);
        last = c;
      }
    }
    if (ranges.empty()) return;
    const auto mid = ranges.begin() + static_cast<std::ptrdiff_t>(ranges.size() / 2);
    std::nth_element(ranges.begin(), mid, ranges.end());
    end.range_m = *mid;
    end.need = std::max(1, static_cast<int>(std::ceil(config_.min_column_share * ranges.size())));
    end.first_col = std::max(0, first - reach);
    end.last_col = std::min(cols - 1, last + reach);
    end.seen_row_rad = end.inner_row_rad;
    end.limit_rad = end.outer_row_rad + (top ? 0.5 : -0.5) * ref.row_spacing_rad;
    // The edge can be told only where the outer row, by the same test, does not see the
    // object (a depth step; the floor under a robot's wheels does not make one). Where it does,
    // the object goes on there unsalient: how far, row by row, is the end's reach.
    if (count_object(uniform, outer, end) >= end.need) {
      const int step = top ? -1 : 1;
      int seen = outer;
      while (seen + step >= 0 && seen + step < rows &&
             count_object(uniform, seen + step, end) >= end.need) {
        seen += step;
      }
      const double cell = top ? 0.5 * ref.row_spacing_rad : -0.5 * ref.row_spacing_rad;
      reaches_.push_back(EdgeHint{end.inner_row_rad, end.outer_row_rad,
                                  el[static_cast<std::size_t>(seen)] + cell});
      // A top reach is walked on to its depth step; a bottom one is not (below a robot the
      // floor goes on at its range).
      if (!top) return;
      end.seen_row_rad = el[static_cast<std::size_t>(seen)];
      end.limit_rad = el[static_cast<std::size_t>(seen)] + cell;
    }
    ref.ends.push_back(end);
  };
  for (int r = 0; r < rows;) {
    if (!salient[static_cast<std::size_t>(r)]) {
      ++r;
      continue;
    }
    int last = r;
    while (last + 1 < rows && salient[static_cast<std::size_t>(last + 1)]) ++last;
    if (r > 0) add_end(r, r - 1, true);
    if (last + 1 < rows) add_end(last, last + 1, false);
    r = last + 1;
  }
  std::erase_if(references_, [&](const Reference& old) { return old.frame == ref.frame; });
  references_.push_back(std::move(ref));
  while (references_.size() > kReferencesKept) references_.pop_front();
}

int EdgeRefiner::count_object(const Frame& frame, int row, const End& end) const {
  const float* range = frame.range_m[row];
  const std::uint8_t* valid = frame.valid[row];
  int count = 0;
  for (int c = end.first_col; c <= end.last_col; ++c) {
    if (valid[c] && std::abs(range[c] - end.range_m) <= config_.range_tolerance_m) ++count;
  }
  return count;
}

void EdgeRefiner::observe_zoomed(const Frame& zoomed) {
  previous_.swap(measured_);
  measured_.clear();
  publish();
  if (zoomed.kind != FrameKind::zoomed || zoomed.plan_fallback ||
      zoomed.plan.source_uniform_frame < 0) {
    return;
  }
  const auto source = static_cast<std::uint64_t>(zoomed.plan.source_uniform_frame);
  const auto ref = std::find_if(references_.begin(), references_.end(),
                                [&](const Reference& r) { return r.frame == source; });
  const std::vector<double>& el = zoomed.row_elevation_rad;
  const int lines = zoomed.height();
  if (ref == references_.end() || zoomed.width() != ref->width || lines < 2 ||
      el.size() != static_cast<std::size_t>(lines) ||
      zoomed.valid.size() != zoomed.range_m.size()) {
    return;
  }
  const double spacing = ref->row_spacing_rad;
  const double margin = deg_to_rad(config_.margin_deg);
  const double measured_at = 0.5 * (zoomed.start_time_s + zoomed.end_time_s);
  for (const End& end : ref->ends) {
    // The line nearest the end row must still see the object.
    int j = 0;
    for (int i = 1; i < lines; ++i) {
      if (std::abs(el[static_cast<std::size_t>(i)] - end.inner_row_rad) <
          std::abs(el[static_cast<std::size_t>(j)] - end.inner_row_rad)) {
        j = i;
      }
    }
    const double near = 0.25 * spacing;
    if (std::abs(el[static_cast<std::size_t>(j)] - end.inner_row_rad) > near) continue;
    // The end row's beam can graze the edge and the nearest line pass just beyond it, off the
    // object: then the walk starts at the nearest line inwards that sees it, as near to the row.
    // Not when that line is at the row: it then saw what the row did, and does not see the
    // object (it moved, or the row's evidence was a stray sample).
    const int step = end.top ? -1 : 1;
    const double beyond_row = end.top ? el[static_cast<std::size_t>(j)] - end.inner_row_rad
                                      : end.inner_row_rad - el[static_cast<std::size_t>(j)];
    bool sees = count_object(zoomed, j, end) >= end.need;
    if (!sees && beyond_row > deg_to_rad(kAtRowDeg)) {
      for (int k = j - step; k >= 0 && k < lines &&
                             std::abs(el[static_cast<std::size_t>(k)] - end.inner_row_rad) <= near;
           k -= step) {
        if (count_object(zoomed, k, end) >= end.need) {
          j = k;
          sees = true;
          break;
        }
      }
    }
    if (!sees) continue;
    // Outwards (up the image for a top edge) while the lines see the object, no further than
    // half a row beyond the outer row (or the walked reach's last row), each step at most half
    // a row.
    int next = j + step;
    for (; next >= 0 && next < lines; next += step) {
      const double e_next = el[static_cast<std::size_t>(next)];
      const double e_here = el[static_cast<std::size_t>(next - step)];
      if (std::abs(e_next - e_here) > 0.5 * spacing) break;                  // too sparse to tell
      if (end.top ? e_next > end.limit_rad : e_next < end.limit_rad) break;  // beyond the next row
      if (count_object(zoomed, next, end) >= end.need) continue;
      // The uniform frame saw the object up to seen_row_rad: a first line off it there or
      // inside (the walk started inwards) says the row's evidence does not hold, not where the
      // edge is.
      if (end.top ? e_next <= end.seen_row_rad : e_next >= end.seen_row_rad) break;
      measured_.push_back(EdgeHint{end.inner_row_rad, end.outer_row_rad,
                                   end.top ? e_next + margin : e_next - margin, measured_at, 0.0});
      break;
    }
    // Out of lines with the object still seen beyond the end row: its edge lies further out.
    // A probe a little beyond the last line lets the next band's walk find it.
    const int last_line = next - step;
    if (next < 0 || next >= lines) {
      const double e_last = el[static_cast<std::size_t>(last_line)];
      const double beyond = end.top ? e_last - end.inner_row_rad : end.inner_row_rad - e_last;
      if (beyond > 0.0 && last_line - step >= 0 && last_line - step < lines) {
        const double line_spacing =
            std::abs(e_last - el[static_cast<std::size_t>(last_line - step)]);
        const double out = config_.probe_lines * line_spacing + margin;
        measured_.push_back(EdgeHint{end.inner_row_rad, end.outer_row_rad,
                                     end.top ? e_last + out : e_last - out, measured_at, 0.0});
      }
    }
  }
  publish();
}

// Each measured bound is a hint. Its rate is how fast it moved outwards since the zoomed frame
// before measured the same edge: the bound there of the same side (top or bottom) nearest to
// it, within one map row (on the same rows or, where the edge crossed a row, on others);
// negative where it moved inwards by at least inward_min_rows (when leading inwards), else 0
// for an inward move; 0 when none was measured. The planner moves the bound on by that rate to the
// time its plan is scanned (an edge that moves keeps moving).
void EdgeRefiner::publish() {
  hints_.clear();
  for (EdgeHint m : measured_) {
    const bool top = m.top();
    const double row = std::abs(m.outer_row_rad - m.inner_row_rad);
    const EdgeHint* before = nullptr;
    for (const EdgeHint& p : previous_) {
      if (p.top() != top || !(p.time_s < m.time_s)) continue;
      const double apart = std::abs(p.bound_rad - m.bound_rad);
      if (apart <= row && (!before || apart < std::abs(before->bound_rad - m.bound_rad))) {
        before = &p;
      }
    }
    if (before) {
      double outwards = top ? m.bound_rad - before->bound_rad : before->bound_rad - m.bound_rad;
      // Inwards only by more than the lines' jitter.
      if (outwards < 0.0 && -outwards < config_.inward_min_rows * row) {
        outwards = 0.0;
      }
      m.rate_rad_s = outwards / (m.time_s - before->time_s);
    }
    hints_.push_back(m);
  }
}

}  // namespace fovea::planner
