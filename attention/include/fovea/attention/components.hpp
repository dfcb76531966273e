#pragma once
// 8-connected component labelling with statistics, without heap allocation per frame (step 5
// of the background model runs it on every frame with foreground candidates).
//
// Why not cv::connectedComponentsWithStats: it gives the same answer (tests/attention/
// test_components.cpp checks the partition and every statistic against it on random and
// structured masks), but allocates its scratch on every call, 12 blocks in the calling thread
// and more in OpenCV's worker threads for a 450 x 80 mask, and the real-time path must not
// allocate. This is the classic two-pass algorithm (Rosenfeld and Pfaltz) with a union-find
// over provisional labels (roots are the smallest label, so final labels follow the raster
// order of each component's first pixel), in buffers sized once per mask size.
//
// Thread safety: an instance is not thread-safe; distinct instances share nothing.

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace fovea::attention {

/// One component's statistics (as OpenCV's CC_STAT_*): pixel count and bounding box, pixels.
struct ComponentStats {
  int area = 0;
  int left = 0, top = 0, width = 0, height = 0;
};

class ComponentLabeller {
 public:
  /// Labels the nonzero pixels of `mask` (CV_8UC1, continuous or not) by 8-connectivity:
  /// `labels` (resized to the mask's size when it differs; CV_32S) gets 0 for background and
  /// 1..n-1 for the components; `stats[c]` for c in [1, n) describes component c (stats[0] is
  /// the background pixels' count and box; all zero when there are none).
  /// Returns n = components + 1, as OpenCV does. Allocates only when the mask is larger than
  /// any before (and `labels` / `stats` when they are too small).
  int label(const cv::Mat1b& mask, cv::Mat1i& labels, std::vector<ComponentStats>& stats);
  /// Sizes the internal buffers for masks of up to rows x cols pixels (label() then allocates
  /// nothing of its own for them).
  void reserve(int rows, int cols);

 private:
  int find(int x) noexcept;
  void unite(int a, int b) noexcept;
  std::vector<int> parent_;  ///< provisional label -> parent; then -> final label
};

}  // namespace fovea::attention
