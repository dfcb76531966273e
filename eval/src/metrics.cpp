#include "fovea/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "fovea/core/frame.hpp"

namespace fovea::eval {
namespace {

void require_same_size(const char* function, const cv::Mat1f& saliency, const cv::Mat1b& truth) {
  if (saliency.size() != truth.size()) {
    std::ostringstream why;
    why << function << ": saliency is " << saliency.cols << "x" << saliency.rows << " but truth is "
        << truth.cols << "x" << truth.rows;
    throw std::invalid_argument(why.str());
  }
}

// Saliency with NaN read as 0 (the planner's reading), as a separate buffer.
cv::Mat1f without_nans(const cv::Mat1f& saliency) {
  cv::Mat1f copy = saliency.clone();
  if (!copy.empty()) cv::patchNaNs(copy, 0.0);
  return copy;
}

std::optional<double> ratio(int numerator, int denominator) {
  if (denominator == 0) return std::nullopt;
  return static_cast<double>(numerator) / denominator;
}

}  // namespace

SaliencyScores saliency_scores(const cv::Mat1f& saliency, const cv::Mat1b& truth) {
  require_same_size("saliency_scores", saliency, truth);
  SaliencyScores scores;
  if (saliency.empty()) return scores;
  const cv::Mat1f s = without_nans(saliency);
  const cv::Mat1b object = truth == kTruthMoving;
  const cv::Mat1b background = truth == kTruthBackground;
  if (cv::countNonZero(object) > 0) scores.object = cv::mean(s, object)[0];
  if (cv::countNonZero(background) > 0) scores.background = cv::mean(s, background)[0];
  return scores;
}

SegmentationScores segmentation_scores(const cv::Mat1f& saliency, const cv::Mat1b& truth,
                                       double threshold) {
  require_same_size("segmentation_scores", saliency, truth);
  if (!std::isfinite(threshold)) {
    throw std::invalid_argument("segmentation_scores: threshold is not finite");
  }
  SegmentationScores scores;
  if (saliency.empty()) return scores;
  const cv::Mat1b predicted = without_nans(saliency) >= threshold;
  const cv::Mat1b object = truth == kTruthMoving;
  const cv::Mat1b background = truth == kTruthBackground;
  const int tp = cv::countNonZero(predicted & object);
  const int fp = cv::countNonZero(predicted & background);
  const int fn = cv::countNonZero(object) - tp;
  scores.precision = ratio(tp, tp + fp);
  scores.recall = ratio(tp, tp + fn);
  scores.iou = ratio(tp, tp + fp + fn);
  return scores;
}

std::optional<IncreaseScores> frame_rate_increase(const std::vector<double>& line_elevation_rad,
                                                  const std::vector<ElevationInterval>& extent,
                                                  double fov_v_rad) {
  return frame_rate_increase(line_elevation_rad, extent,
                             ElevationInterval{0.5 * fov_v_rad, -0.5 * fov_v_rad});
}

std::optional<IncreaseScores> frame_rate_increase(const std::vector<double>& line_elevation_rad,
                                                  const std::vector<ElevationInterval>& extent,
                                                  const ElevationInterval& field) {
  const double fov_v_rad = field.extent_rad();
  if (!(std::isfinite(field.top_rad) && std::isfinite(field.bottom_rad) && fov_v_rad > 0.0)) {
    throw std::invalid_argument(
        "frame_rate_increase: the field must be finite with top above bottom");
  }
  if (line_elevation_rad.empty()) {
    throw std::invalid_argument("frame_rate_increase: the plan has no lines");
  }
  for (std::size_t i = 0; i < line_elevation_rad.size(); ++i) {
    if (!std::isfinite(line_elevation_rad[i])) {
      throw std::invalid_argument("frame_rate_increase: line " + std::to_string(i) +
                                  " elevation is not finite");
    }
  }
  std::vector<ElevationInterval> clipped;
  clipped.reserve(extent.size());
  for (std::size_t i = 0; i < extent.size(); ++i) {
    const ElevationInterval& iv = extent[i];
    if (!std::isfinite(iv.top_rad) || !std::isfinite(iv.bottom_rad) || iv.top_rad < iv.bottom_rad) {
      throw std::invalid_argument("frame_rate_increase: extent interval " + std::to_string(i) +
                                  " is not finite or has top < bottom");
    }
    const ElevationInterval c{std::min(iv.top_rad, field.top_rad),
                              std::max(iv.bottom_rad, field.bottom_rad)};
    if (c.top_rad > c.bottom_rad) clipped.push_back(c);
  }
  const std::vector<ElevationInterval> e = merge_intervals(std::move(clipped));
  const double e_rad = total_extent_rad(e);
  if (!(e_rad > 0.0)) return std::nullopt;

  std::vector<double> lines = line_elevation_rad;
  std::sort(lines.begin(), lines.end(), std::greater<>());  // top first
  const auto n_total = static_cast<double>(lines.size());
  int on_object = 0;
  double largest_gap = 0.0;
  for (const ElevationInterval& iv : e) {
    // The lines in [bottom, top] form one run of the descending list.
    const auto first = std::lower_bound(lines.begin(), lines.end(), iv.top_rad, std::greater<>());
    const auto last = std::upper_bound(first, lines.end(), iv.bottom_rad, std::greater<>());
    on_object += static_cast<int>(last - first);
    double previous = iv.top_rad;
    for (auto it = first; it != last; ++it) {
      largest_gap = std::max(largest_gap, previous - *it);
      previous = *it;
    }
    largest_gap = std::max(largest_gap, previous - iv.bottom_rad);
  }

  IncreaseScores scores;
  scores.lines_on_object = on_object;
  scores.achieved = (on_object / e_rad) / (n_total / fov_v_rad);
  scores.maximum = fov_v_rad / e_rad;
  scores.share = on_object / n_total;
  scores.guaranteed = (fov_v_rad / n_total) / largest_gap;  // largest_gap >= |E| / (n + 1) > 0
  return scores;
}

Summary summarize(const std::vector<double>& values) {
  Summary summary;
  summary.count = values.size();
  if (values.empty()) return summary;
  double sum = 0.0;
  for (double v : values) sum += v;
  const double mean = sum / static_cast<double>(values.size());
  double squares = 0.0;
  for (double v : values) squares += (v - mean) * (v - mean);
  summary.mean = mean;
  summary.sd =
      values.size() > 1 ? std::sqrt(squares / static_cast<double>(values.size() - 1)) : 0.0;
  return summary;
}

TimeSummary summarize_times(std::vector<double> values) {
  TimeSummary summary;
  if (values.empty()) return summary;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  summary.median = n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
  const std::size_t rank = (99 * n + 99) / 100;  // ceil(0.99 n) in integers, 1-based
  summary.p99 = values[rank - 1];
  summary.max = values.back();
  return summary;
}

std::optional<double> salient_share(const cv::Mat1f& saliency, const cv::Mat1b& valid,
                                    double threshold) {
  if (saliency.size() != valid.size()) {
    throw std::invalid_argument("salient_share: saliency and valid mask differ in size");
  }
  if (!std::isfinite(threshold)) throw std::invalid_argument("salient_share: threshold not finite");
  std::size_t n_valid = 0, n_salient = 0;
  for (int r = 0; r < valid.rows; ++r) {
    const std::uint8_t* v = valid[r];
    const float* s = saliency[r];
    for (int c = 0; c < valid.cols; ++c) {
      if (v[c] == 0) continue;
      ++n_valid;
      if (s[c] >= threshold) ++n_salient;  // false for NaN
    }
  }
  if (n_valid == 0) return std::nullopt;
  return static_cast<double>(n_salient) / static_cast<double>(n_valid);
}

std::optional<BandScores> band_scores(const std::vector<double>& line_elevation_rad,
                                      const std::vector<ElevationInterval>& regions,
                                      const ElevationInterval& field) {
  const std::optional<IncreaseScores> inc =
      frame_rate_increase(line_elevation_rad, regions, field);
  if (!inc) return std::nullopt;
  BandScores b;
  b.extent_rad = field.extent_rad() / inc->maximum;  // maximum = V / |B|
  b.lines_on_band = inc->lines_on_object;
  b.lines_per_rad = inc->lines_on_object / b.extent_rad;
  b.density_gain = inc->achieved;
  return b;
}

std::vector<ObjectRecall> object_recalls(const cv::Mat1f& saliency, const cv::Mat1b& truth,
                                         const cv::Mat1s& truth_object,
                                         const std::vector<std::int16_t>& ids, double threshold) {
  require_same_size("object_recalls", saliency, truth);
  if (truth_object.size() != truth.size()) {
    std::ostringstream why;
    why << "object_recalls: truth is " << truth.cols << "x" << truth.rows
        << " but truth_object is " << truth_object.cols << "x" << truth_object.rows;
    throw std::invalid_argument(why.str());
  }
  if (!std::isfinite(threshold)) {
    throw std::invalid_argument("object_recalls: threshold is not finite");
  }
  std::vector<ObjectRecall> counts(ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k) counts[k].id = ids[k];
  for (int r = 0; r < truth.rows; ++r) {
    const std::uint8_t* t = truth[r];
    const std::int16_t* o = truth_object[r];
    const float* s = saliency[r];
    for (int c = 0; c < truth.cols; ++c) {
      if (t[c] != kTruthMoving) continue;
      const auto it = std::find(ids.begin(), ids.end(), o[c]);
      if (it == ids.end()) continue;
      ObjectRecall& n = counts[static_cast<std::size_t>(it - ids.begin())];
      ++n.pixels;
      n.salient += s[c] >= threshold;  // false for NaN
    }
  }
  std::vector<ObjectRecall> out;
  for (ObjectRecall& n : counts) {
    if (n.pixels == 0) continue;
    n.recall = static_cast<double>(n.salient) / n.pixels;
    out.push_back(n);
  }
  return out;
}

LineOfSight line_of_sight(double range_rate_mps, double min_rate_mps) {
  if (!std::isfinite(range_rate_mps) || !std::isfinite(min_rate_mps) || min_rate_mps < 0.0) {
    throw std::invalid_argument(
        "line_of_sight: range rate and min rate must be finite, min rate >= 0");
  }
  if (range_rate_mps > min_rate_mps) return LineOfSight::receding;
  if (range_rate_mps < -min_rate_mps) return LineOfSight::approaching;
  return LineOfSight::crossing;
}

const char* to_string(LineOfSight direction) noexcept {
  switch (direction) {
    case LineOfSight::receding:
      return "receding";
    case LineOfSight::approaching:
      return "approaching";
    case LineOfSight::crossing:
      return "crossing";
  }
  return "unknown";
}

DirectionRecall direction_recall(const std::vector<RecallAtRate>& pairs, double min_rate_mps) {
  std::vector<double> receding, approaching, crossing;
  for (const RecallAtRate& p : pairs) {
    switch (line_of_sight(p.range_rate_mps, min_rate_mps)) {
      case LineOfSight::receding:
        receding.push_back(p.recall);
        break;
      case LineOfSight::approaching:
        approaching.push_back(p.recall);
        break;
      case LineOfSight::crossing:
        crossing.push_back(p.recall);
        break;
    }
  }
  return {summarize(receding), summarize(approaching), summarize(crossing)};
}

}  // namespace fovea::eval
