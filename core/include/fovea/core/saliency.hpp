#pragma once
// Saliency maps (attention's output, the planner's input) and elevation intervals.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "fovea/core/field.hpp"

namespace fovea {

/// Saliency in [0, 1] on a frame's grid: the confidence that each pixel belongs to something the
/// task cares about (for motion attention: a moving object). Paper Section 4, last step.
struct SaliencyMap {
  std::uint64_t frame = 0;                ///< number of the uniform frame it was computed from
  cv::Mat1f saliency;                     ///< height x width, [0, 1]
  std::vector<double> row_elevation_rad;  ///< per row, as in the frame, top first
  double compute_ms = 0.0;                ///< the algorithm's own compute time for this frame
};

/// Sorts and merges overlapping intervals into a disjoint union (top first).
std::vector<ElevationInterval> merge_intervals(std::vector<ElevationInterval> intervals);
/// Total length of a disjoint union, radians.
double total_extent_rad(const std::vector<ElevationInterval>& disjoint);

}  // namespace fovea
