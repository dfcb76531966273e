#pragma once
// The paper's performance indicators (Section 5.2), defined exactly (see docs/evaluation.md).

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "fovea/core/saliency.hpp"

namespace fovea::eval {

/// Mean saliency over ground-truth moving-object pixels (truth 255) and over background pixels
/// (truth 0); unknown pixels (any other value) are left out. nullopt where there are none.
struct SaliencyScores {
  std::optional<double> object;
  std::optional<double> background;
};
SaliencyScores saliency_scores(const cv::Mat1f& saliency, const cv::Mat1b& truth);

/// Thresholding saliency at `threshold`: precision, recall and IoU of moving-object pixels
/// (unknown pixels left out). Each nullopt when its denominator is zero.
struct SegmentationScores {
  std::optional<double> precision;
  std::optional<double> recall;
  std::optional<double> iou;
};
SegmentationScores segmentation_scores(const cv::Mat1f& saliency, const cv::Mat1b& truth,
                                       double threshold = 0.5);

/// Frame-rate increase of one zoomed frame. N lines per frame, V vertical field, E the union of
/// the moving objects' vertical extents, n the zoomed lines whose elevation lies in E:
///   achieved   = (n / |E|) / (N / V)
///   maximum    = V / |E|
///   share      = achieved / maximum  (= n / N)
///   guaranteed = (V / N) / (largest gap between neighbouring lines inside E, E's ends counted)
/// nullopt when E is empty (no object in view).
struct IncreaseScores {
  double achieved = 0.0;
  double maximum = 0.0;
  double share = 0.0;
  double guaranteed = 0.0;
  int lines_on_object = 0;
};
std::optional<IncreaseScores> frame_rate_increase(const std::vector<double>& line_elevation_rad,
                                                  const std::vector<ElevationInterval>& extent,
                                                  double fov_v_rad);

/// Mean and sample standard deviation of a series (sd 0 for one value; both nullopt if empty).
struct Summary {
  std::optional<double> mean;
  std::optional<double> sd;
  std::size_t count = 0;
};
Summary summarize(const std::vector<double>& values);

/// Median and 99th percentile (nearest rank) of a series of durations.
struct TimeSummary {
  std::optional<double> median;
  std::optional<double> p99;
  std::optional<double> max;
};
TimeSummary summarize_times(std::vector<double> values);

}  // namespace fovea::eval
