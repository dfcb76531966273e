#include "line_layout.hpp"

#include <algorithm>
#include <cmath>

namespace fovea::planner::detail {
namespace {

// Relative slack on "too short": a segment widened to exactly lines * spacing may come out a
// few ulps short after the centre arithmetic; without the slack it would be widened forever.
constexpr double kShortSlack = 1e-12;

// Widens `s` to `needed` about its centre, kept inside the field. Returns true if changed.
// A segment needing more than the whole field gets the whole field.
bool widen(Segment& s, double needed, const ElevationInterval& field) {
  const double top_limit = field.top_rad, bottom_limit = field.bottom_rad;
  needed = std::min(needed, field.extent_rad());
  if (s.top_rad - s.bottom_rad >= needed * (1.0 - kShortSlack)) return false;
  const double centre = 0.5 * (s.top_rad + s.bottom_rad);
  double top = centre + 0.5 * needed;
  double bottom = centre - 0.5 * needed;
  if (top > top_limit) {
    bottom -= top - top_limit;
    top = top_limit;
  }
  if (bottom < bottom_limit) {
    top += bottom_limit - bottom;
    bottom = bottom_limit;
  }
  s.top_rad = std::min(top, top_limit);
  s.bottom_rad = std::max(bottom, bottom_limit);
  return true;
}

}  // namespace

void fit_segments(std::vector<Segment>& segments, double min_spacing_rad,
                  const ElevationInterval& field) {
  std::erase_if(segments, [](const Segment& s) { return s.lines <= 0; });
  std::sort(segments.begin(), segments.end(),
            [](const Segment& a, const Segment& b) { return a.top_rad > b.top_rad; });
  bool changed = true;
  while (changed) {
    changed = false;
    for (Segment& s : segments) {
      changed |= widen(s, s.lines * std::max(min_spacing_rad, 0.0), field);
    }
    // Merge overlaps in one sweep (widening keeps each segment's centre, so the order by top
    // can change only where two segments overlap, and those are merged here).
    std::sort(segments.begin(), segments.end(),
              [](const Segment& a, const Segment& b) { return a.top_rad > b.top_rad; });
    // A marked segment widened into an unmarked neighbour (a region into the gap beside it)
    // takes the overlap from the gap when the rest still holds the gap's lines.
    std::size_t out = 0;
    for (std::size_t i = 1; i < segments.size(); ++i) {
      Segment& last = segments[out];
      Segment next = segments[i];
      if (next.top_rad > last.bottom_rad && last.marked != next.marked) {
        Segment& gap = last.marked ? next : last;
        const double top = last.marked ? last.bottom_rad : gap.top_rad;
        const double bottom = last.marked ? gap.bottom_rad : next.top_rad;
        if (top - bottom >= gap.lines * std::max(min_spacing_rad, 0.0) * (1.0 + kShortSlack) &&
            top > bottom) {
          gap.top_rad = top;
          gap.bottom_rad = bottom;
          changed = true;
        }
      }
      if (next.top_rad > last.bottom_rad) {  // strict: touching segments stay apart
        last.bottom_rad = std::min(last.bottom_rad, next.bottom_rad);
        last.lines += next.lines;
        last.marked = last.marked || next.marked;
        changed = true;
      } else {
        segments[++out] = next;
      }
    }
    if (!segments.empty()) segments.resize(out + 1);
  }
}

void grow_towards(double& top_rad, double& bottom_rad, double shortfall, double top_limit,
                  double bottom_limit) {
  if (!(shortfall > 0.0)) return;
  const double up = std::max(0.0, top_limit - top_rad);
  const double down = std::max(0.0, bottom_rad - bottom_limit);
  const double grow_down = std::min(down, 0.5 * shortfall);
  const double grow_up = std::min(up, shortfall - grow_down);
  top_rad += grow_up;
  bottom_rad -= std::min(down, shortfall - grow_up);
}

void place_lines(const std::vector<Segment>& segments, std::vector<double>& elevation_rad) {
  for (const Segment& s : segments) {
    if (s.lines <= 0) continue;
    const double cell = (s.top_rad - s.bottom_rad) / s.lines;
    for (int j = 0; j < s.lines; ++j) elevation_rad.push_back(s.top_rad - (j + 0.5) * cell);
  }
}

void split_by_weight(const std::vector<double>& weights, int total, std::vector<int>& counts) {
  const std::size_t n = weights.size();
  counts.assign(n, 0);
  if (n == 0 || total <= 0) return;
  double sum = 0.0;
  for (double w : weights) sum += std::max(w, 0.0);
  int given = 0;
  // Remainders, kept small: at most a handful of intervals in practice, so a quadratic pick of
  // the largest remainders costs nothing and needs no scratch buffer.
  auto share = [&](std::size_t i) {
    return sum > 0.0 ? total * std::max(weights[i], 0.0) / sum
                     : static_cast<double>(total) / static_cast<double>(n);
  };
  for (std::size_t i = 0; i < n; ++i) {
    counts[i] = static_cast<int>(std::floor(share(i)));
    given += counts[i];
  }
  for (int left = total - given; left > 0; --left) {
    std::size_t best = 0;
    double best_rem = -1.0;
    for (std::size_t i = 0; i < n; ++i) {
      // Each interval receives at most one extra line (its remainder is then spent).
      const double rem = share(i) - counts[i];
      if (rem > best_rem && rem > 0.0) {
        best_rem = rem;
        best = i;
      }
    }
    ++counts[best];
  }
}

}  // namespace fovea::planner::detail
