#pragma once
// Timing statistics of the real-time programs (paper Section 6.2, Table 3): median, p99 and
// maximum of a stage's durations, and counters.

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace fovea::runtime {

/// Median, 99th percentile and maximum of a set of durations, milliseconds. Percentiles are
/// nearest-rank (p99 = the value at rank ceil(0.99 n)); all empty when count == 0.
struct DurationSummary {
  std::size_t count = 0;
  std::optional<double> median_ms;
  std::optional<double> p99_ms;
  std::optional<double> max_ms;
  std::optional<double> mean_ms;
};

/// Summarises `values_ms` (any order; copied and sorted).
DurationSummary summarize_durations(std::vector<double> values_ms);

/// A thread-safe recorder of durations. Keeps at most `capacity` values (the most recent ones:
/// a ring), so memory stays bounded on endless runs; count() is the total ever recorded.
class DurationRecorder {
 public:
  explicit DurationRecorder(std::size_t capacity = 1u << 16);
  void record(double value_ms);
  DurationSummary summary() const;
  std::uint64_t count() const;
  void clear();

 private:
  mutable std::mutex mutex_;
  std::size_t capacity_;
  std::vector<double> values_;
  std::size_t next_ = 0;
  std::uint64_t total_ = 0;
};

/// "median 1.23 / p99 4.56 / max 7.89 ms (n = 500)", or "- (n = 0)".
std::string format_summary(const DurationSummary& summary);

}  // namespace fovea::runtime
