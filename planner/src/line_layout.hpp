#pragma once
// Private helpers shared by the planners: laying lines out in elevation segments under the
// optical-resolution rule. Not part of the public API.

#include <vector>

#include "fovea/core/field.hpp"

namespace fovea::planner::detail {

/// An elevation segment (radians, top >= bottom) that receives `lines` lines.
struct Segment {
  double top_rad = 0.0;
  double bottom_rad = 0.0;
  int lines = 0;
  bool marked = false;  ///< carried through merges (the winner-takes-all band)
};

/// Makes every segment long enough for its lines at `min_spacing_rad` and keeps them disjoint:
/// segments without lines are dropped; a segment shorter than lines * min_spacing is widened
/// symmetrically about its centre (shifted inward where it would leave `field`;
/// capped at the whole field); a marked segment overlapping an unmarked one (a region widened
/// into the gap beside it) shortens the unmarked one to the rest when that still holds its
/// lines; other overlapping segments are merged (lines pooled, marks OR-ed);
/// repeated until nothing changes. Input: segments top first, possibly touching or
/// overlapping. Output: disjoint (possibly touching) segments, top first.
void fit_segments(std::vector<Segment>& segments, double min_spacing_rad,
                  const ElevationInterval& field);

/// Grows [bottom_rad, top_rad] by up to `shortfall` (<= 0: nothing) towards top_limit (>= top)
/// and bottom_limit (<= bottom): half of it at each end, what one end cannot take going to the
/// other. Where the limits leave too little room, it grows by what they allow.
void grow_towards(double& top_rad, double& bottom_rad, double shortfall, double top_limit,
                  double bottom_limit);

/// Appends each segment's lines at the centres of `lines` equal cells, top first. With
/// fit_segments applied first, neighbouring lines are at least min_spacing apart: within a
/// segment the step is its cell size, across two touching segments half of each cell size.
void place_lines(const std::vector<Segment>& segments, std::vector<double>& elevation_rad);

/// Splits `total` into counts proportional to `weights` (largest remainder; ties go to the
/// lower index; equal weights when they sum to zero). `counts` is resized to weights.size().
void split_by_weight(const std::vector<double>& weights, int total, std::vector<int>& counts);

}  // namespace fovea::planner::detail
