#pragma once
// 8-connected component labelling with statistics, without heap allocation per frame (step 5
// of the background model runs it on every frame with foreground candidates).
//
// Why not cv::connectedComponentsWithStats: it gives the same answer (tests/attention/
// test_components.cpp checks the partition and every statistic against it on random and
// structured masks), but allocates its scratch on every call, 12 blocks in the calling thread
// and more in OpenCV's worker threads for a 450 x 80 mask, and the real-time path must not
// allocate. It labels runs, not pixels: each row's runs of nonzero pixels are found eight bytes
// at a time, a run is united (union-find, the smallest root wins) with every run of the row
// above that touches it 8-connectedly, and statistics are summed per run (He, Chao and Suzuki's
// run-based two-scan scheme). Roots are the smallest provisional label, so final labels follow
// the raster order of each component's first pixel. Work is proportional to the mask's bytes /
// 8 plus its runs, not to its pixels; buffers are sized once per mask size. (A pixel-by-pixel
// two-pass labeller, the previous implementation, cost 0.07 ms per frame more on the attention
// benchmark than this; tests/attention/test_components.cpp keeps it as a second reference.)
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

/// One run of a labelling: pixels [begin, end) of `row` (relative to the mask), all in
/// component `component` (1..n-1).
struct ComponentRun {
  int row = 0;
  int begin = 0, end = 0;
  int component = 0;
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
  /// As label(), without writing a label image: the partition is in runs() (the cheaper form
  /// when the caller walks the components' pixels run by run). Same return value and stats.
  int label_runs(const cv::Mat1b& mask, std::vector<ComponentStats>& stats);
  /// The runs of nonzero pixels of the last label() / label_runs() call, in raster order, each
  /// with its final component. Valid until the next call.
  const std::vector<ComponentRun>& runs() const noexcept { return runs_; }
  /// Sizes the internal buffers for masks of up to rows x cols pixels (label() then allocates
  /// nothing of its own for them).
  void reserve(int rows, int cols);

 private:
  int find(int x) noexcept;
  void unite(int a, int b) noexcept;
  std::vector<int> parent_;          ///< provisional label (run index + 1) -> parent; then final
  std::vector<ComponentRun> runs_;   ///< the last labelling's runs
};

}  // namespace fovea::attention
