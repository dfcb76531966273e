#include "fovea/core/saliency.hpp"

#include <algorithm>

namespace fovea {

std::vector<ElevationInterval> merge_intervals(std::vector<ElevationInterval> intervals) {
  std::sort(intervals.begin(), intervals.end(),
            [](const auto& a, const auto& b) { return a.top_rad > b.top_rad; });
  std::vector<ElevationInterval> merged;
  for (const auto& iv : intervals) {
    if (!merged.empty() && iv.top_rad >= merged.back().bottom_rad) {
      merged.back().bottom_rad = std::min(merged.back().bottom_rad, iv.bottom_rad);
    } else {
      merged.push_back(iv);
    }
  }
  return merged;
}

double total_extent_rad(const std::vector<ElevationInterval>& disjoint) {
  double total = 0.0;
  for (const auto& iv : disjoint) total += iv.extent_rad();
  return total;
}

}  // namespace fovea
