// Run-based 8-connected labelling with union-find (see components.hpp).

#include "fovea/attention/components.hpp"

#include <algorithm>
#include <bit>

#include "byte_scan.hpp"

namespace fovea::attention {
namespace {

using detail::kLittleEndian;
using detail::load8;

// First x' >= x with m[x'] != 0, or cols. Eight bytes at a time: on a little-endian machine
// the lowest set bit of a word lies in its first nonzero byte.
inline int next_nonzero(const std::uint8_t* m, int x, int cols) noexcept {
  if constexpr (kLittleEndian) {
    for (; x + 8 <= cols; x += 8) {
      const std::uint64_t w = load8(m + x);
      if (w != 0) return x + std::countr_zero(w) / 8;
    }
  }
  while (x < cols && m[x] == 0) ++x;
  return x;
}

// First x' >= x with m[x'] == 0, or cols (detail::zero_byte_flags).
inline int next_zero(const std::uint8_t* m, int x, int cols) noexcept {
  if constexpr (kLittleEndian) {
    for (; x + 8 <= cols; x += 8) {
      const std::uint64_t w = load8(m + x);
      const std::uint64_t zero = detail::zero_byte_flags(w);
      if (zero != 0) return x + std::countr_zero(zero) / 8;
    }
  }
  while (x < cols && m[x] != 0) ++x;
  return x;
}

}  // namespace

int ComponentLabeller::find(int x) noexcept {
  int root = x;
  while (parent_[static_cast<std::size_t>(root)] != root) {
    root = parent_[static_cast<std::size_t>(root)];
  }
  while (parent_[static_cast<std::size_t>(x)] != root) {  // path compression
    const int next = parent_[static_cast<std::size_t>(x)];
    parent_[static_cast<std::size_t>(x)] = root;
    x = next;
  }
  return root;
}

void ComponentLabeller::unite(int a, int b) noexcept {
  a = find(a);
  b = find(b);
  if (a < b) {
    parent_[static_cast<std::size_t>(b)] = a;
  } else if (b < a) {
    parent_[static_cast<std::size_t>(a)] = b;
  }
}

void ComponentLabeller::reserve(int rows, int cols) {
  // At most one run per two columns of a row (a run is followed by a zero), plus label 0.
  const std::size_t most_runs = static_cast<std::size_t>(std::max(rows, 0)) *
                                ((static_cast<std::size_t>(std::max(cols, 0)) + 1) / 2);
  if (runs_.capacity() < most_runs) runs_.reserve(most_runs);
  if (parent_.size() < most_runs + 1) parent_.resize(most_runs + 1);
}

int ComponentLabeller::label_runs(const cv::Mat1b& mask, std::vector<ComponentStats>& stats) {
  const int rows = mask.rows, cols = mask.cols;
  reserve(rows, cols);
  runs_.clear();

  // Pass 1: the runs of each row, provisional label = run index + 1, united with every run of
  // the row above that touches it (8-connected: the run above ends at or after begin - 1 and
  // starts at or before end, both inclusive pixel columns). Both rows' runs are sorted, so one
  // pointer walks the row above. Background statistics (component 0) are kept per row.
  std::size_t above_begin = 0, above_end = 0;  // the previous row's runs in runs_
  ComponentStats background{0, cols, rows, -1, -1};  // right / bottom edges until the end
  int foreground_pixels = 0;
  for (int y = 0; y < rows; ++y) {
    const std::uint8_t* m = mask[y];
    const std::size_t row_begin = runs_.size();
    std::size_t above = above_begin;
    int covered = 0;
    for (int x = next_nonzero(m, 0, cols); x < cols; x = next_nonzero(m, x, cols)) {
      const int end = next_zero(m, x, cols);
      const int id = static_cast<int>(runs_.size()) + 1;
      parent_[static_cast<std::size_t>(id)] = id;
      while (above < above_end && runs_[above].end < x) ++above;  // ends left of x - 1
      for (std::size_t k = above; k < above_end && runs_[k].begin <= end; ++k) {
        unite(id, static_cast<int>(k) + 1);
      }
      // The last run above that touched may touch the next run too: `above` stays on it.
      runs_.push_back(ComponentRun{y, x, end, id});
      covered += end - x;
      x = end;
    }
    foreground_pixels += covered;
    if (covered < cols) {  // the row holds background: its leftmost and rightmost zero
      const bool runs_here = runs_.size() > row_begin;
      const int first_zero = runs_here && runs_[row_begin].begin == 0 ? runs_[row_begin].end : 0;
      const int last_zero =
          runs_here && runs_.back().end == cols ? runs_.back().begin - 1 : cols - 1;
      background.left = std::min(background.left, first_zero);
      background.width = std::max(background.width, last_zero);
      background.top = std::min(background.top, y);
      background.height = std::max(background.height, y);
    }
    above_begin = row_begin;
    above_end = runs_.size();
  }

  // Flatten: roots (the smallest label of each set) become 1..n-1 in increasing order, which is
  // the raster order of the components' first pixels. A parent is never larger than its child
  // (unite hangs the larger root under the smaller, compression points at roots), so when k is
  // reached its parent p < k already holds the final label of their set.
  const int provisional = static_cast<int>(runs_.size());
  int count = 1;
  for (int k = 1; k <= provisional; ++k) {
    const int p = parent_[static_cast<std::size_t>(k)];
    parent_[static_cast<std::size_t>(k)] = p == k ? count++ : parent_[static_cast<std::size_t>(p)];
  }

  if (stats.size() < static_cast<std::size_t>(count)) stats.resize(static_cast<std::size_t>(count));
  background.area = rows * cols - foreground_pixels;
  if (background.area == 0) {
    background = ComponentStats{};
  } else {
    background.width = background.width - background.left + 1;
    background.height = background.height - background.top + 1;
  }
  stats[0] = background;
  for (int c = 1; c < count; ++c) {
    stats[static_cast<std::size_t>(c)] = ComponentStats{0, cols, rows, -1, -1};
  }
  // Pass 2 over the runs only: final labels and statistics.
  for (ComponentRun& run : runs_) {
    run.component = parent_[static_cast<std::size_t>(run.component)];
    ComponentStats& s = stats[static_cast<std::size_t>(run.component)];
    s.area += run.end - run.begin;
    s.left = std::min(s.left, run.begin);
    s.top = std::min(s.top, run.row);
    s.width = std::max(s.width, run.end - 1);
    s.height = std::max(s.height, run.row);
  }
  for (int c = 1; c < count; ++c) {
    ComponentStats& s = stats[static_cast<std::size_t>(c)];
    s.width = s.width - s.left + 1;
    s.height = s.height - s.top + 1;
  }
  return count;
}

int ComponentLabeller::label(const cv::Mat1b& mask, cv::Mat1i& labels,
                             std::vector<ComponentStats>& stats) {
  const int count = label_runs(mask, stats);
  if (labels.rows != mask.rows || labels.cols != mask.cols) labels.create(mask.rows, mask.cols);
  std::size_t k = 0;
  for (int y = 0; y < mask.rows; ++y) {
    int* l = labels[y];
    std::fill(l, l + mask.cols, 0);
    for (; k < runs_.size() && runs_[k].row == y; ++k) {
      std::fill(l + runs_[k].begin, l + runs_[k].end, runs_[k].component);
    }
  }
  return count;
}

}  // namespace fovea::attention
