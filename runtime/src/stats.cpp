#include "fovea/runtime/stats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

namespace fovea::runtime {

DurationSummary summarize_durations(std::vector<double> values_ms) {
  DurationSummary s;
  s.count = values_ms.size();
  if (values_ms.empty()) return s;
  std::sort(values_ms.begin(), values_ms.end());
  const std::size_t n = values_ms.size();
  // Nearest rank: the smallest value with at least p * n values at or below it.
  auto rank = [&](double p) {
    const auto r = static_cast<std::size_t>(std::ceil(p * static_cast<double>(n)));
    return values_ms[std::clamp<std::size_t>(r, 1, n) - 1];
  };
  s.median_ms = rank(0.5);
  s.p99_ms = rank(0.99);
  s.max_ms = values_ms.back();
  s.mean_ms = std::accumulate(values_ms.begin(), values_ms.end(), 0.0) / static_cast<double>(n);
  return s;
}

DurationRecorder::DurationRecorder(std::size_t capacity)
    : capacity_(std::max<std::size_t>(1, capacity)) {}

void DurationRecorder::record(double value_ms) {
  std::lock_guard lock(mutex_);
  if (values_.size() < capacity_) {
    values_.push_back(value_ms);
  } else {
    values_[next_] = value_ms;
    next_ = (next_ + 1) % capacity_;
  }
  ++total_;
}

DurationSummary DurationRecorder::summary() const {
  std::vector<double> copy;
  {
    std::lock_guard lock(mutex_);
    copy = values_;
  }
  return summarize_durations(std::move(copy));
}

std::uint64_t DurationRecorder::count() const {
  std::lock_guard lock(mutex_);
  return total_;
}

void DurationRecorder::clear() {
  std::lock_guard lock(mutex_);
  values_.clear();
  next_ = 0;
  total_ = 0;
}

std::string format_summary(const DurationSummary& s) {
  char buf[160];
  if (s.count == 0) {
    std::snprintf(buf, sizeof buf, "- (n = 0)");
  } else {
    std::snprintf(buf, sizeof buf, "median %.3f / p99 %.3f / max %.3f ms (n = %zu)", *s.median_ms,
                  *s.p99_ms, *s.max_ms, s.count);
  }
  return buf;
}

}  // namespace fovea::runtime
