// Two-pass 8-connected labelling with union-find (see components.hpp).

#include "fovea/attention/components.hpp"

#include <algorithm>

namespace fovea::attention {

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
  const std::size_t capacity = static_cast<std::size_t>(std::max(rows, 0)) *
                                   static_cast<std::size_t>(std::max(cols, 0)) +
                               1;
  if (parent_.size() < capacity) parent_.resize(capacity);
}

int ComponentLabeller::label(const cv::Mat1b& mask, cv::Mat1i& labels,
                             std::vector<ComponentStats>& stats) {
  const int rows = mask.rows, cols = mask.cols;
  if (labels.rows != rows || labels.cols != cols) labels.create(rows, cols);
  // At most one provisional label per pixel of a checkerboard's "new" positions: a pixel gets a
  // new label only when none of W, NW, N, NE is foreground; bounded by the pixel count.
  const std::size_t capacity = static_cast<std::size_t>(rows) * cols + 1;
  if (parent_.size() < capacity) parent_.resize(capacity);

  // Pass 1: provisional labels, equivalences recorded in parent_.
  int next = 1;
  for (int y = 0; y < rows; ++y) {
    const std::uint8_t* m = mask[y];
    int* l = labels[y];
    const int* up = y > 0 ? labels[y - 1] : nullptr;
    for (int x = 0; x < cols; ++x) {
      if (m[x] == 0) {
        l[x] = 0;
        continue;
      }
      int lab = 0;
      const auto take = [&](int n) {
        if (n == 0) return;
        if (lab == 0) {
          lab = n;
        } else if (n != lab) {
          unite(lab, n);
        }
      };
      if (x > 0) take(l[x - 1]);
      if (up != nullptr) {
        if (x > 0) take(up[x - 1]);
        take(up[x]);
        if (x + 1 < cols) take(up[x + 1]);
      }
      if (lab == 0) {
        lab = next;
        parent_[static_cast<std::size_t>(next)] = next;
        ++next;
      }
      l[x] = lab;
    }
  }

  // Flatten: roots (the smallest label of each set) become 1..n-1 in increasing order, which is
  // the raster order of the components' first pixels. A parent is never larger than its child
  // (unite hangs the larger root under the smaller, compression points at roots), so when k is
  // reached its parent p < k already holds the final label of their set.
  int count = 1;
  for (int k = 1; k < next; ++k) {
    const int p = parent_[static_cast<std::size_t>(k)];
    parent_[static_cast<std::size_t>(k)] = p == k ? count++ : parent_[static_cast<std::size_t>(p)];
  }

  if (stats.size() < static_cast<std::size_t>(count)) stats.resize(static_cast<std::size_t>(count));
  for (int c = 0; c < count; ++c) {
    // (width and height hold the right and bottom edges until the end)
    stats[static_cast<std::size_t>(c)] = ComponentStats{0, cols, rows, -1, -1};
  }
  // Pass 2: final labels and statistics.
  for (int y = 0; y < rows; ++y) {
    int* l = labels[y];
    for (int x = 0; x < cols; ++x) {
      const int f = l[x] == 0 ? 0 : parent_[static_cast<std::size_t>(l[x])];
      l[x] = f;
      ComponentStats& s = stats[static_cast<std::size_t>(f)];
      ++s.area;
      s.left = std::min(s.left, x);
      s.top = std::min(s.top, y);
      s.width = std::max(s.width, x);
      s.height = std::max(s.height, y);
    }
  }
  for (int c = 0; c < count; ++c) {
    ComponentStats& s = stats[static_cast<std::size_t>(c)];
    if (s.area == 0) {
      s = ComponentStats{};
      continue;
    }
    s.width = s.width - s.left + 1;
    s.height = s.height - s.top + 1;
  }
  return count;
}

}  // namespace fovea::attention
