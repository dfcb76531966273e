#pragma once
// The paper's performance indicators (Section 5.2), defined exactly (see docs/evaluation.md).
// Pure functions of their arguments; thread-safe. Inputs of the wrong shape throw
// std::invalid_argument naming the function and what was wrong (evaluation runs offline, not
// in the control loop).

#include <cstdint>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "fovea/core/saliency.hpp"

namespace fovea::eval {

/// Mean saliency over ground-truth moving-object pixels (truth 255) and over background pixels
/// (truth 0); unknown pixels (any other value) are left out. nullopt where there are none.
/// A NaN saliency pixel counts as 0 (not salient), as the planner reads it.
/// Throws std::invalid_argument when saliency and truth differ in size.
struct SaliencyScores {
  std::optional<double> object;
  std::optional<double> background;
};
SaliencyScores saliency_scores(const cv::Mat1f& saliency, const cv::Mat1b& truth);

/// Thresholding saliency at `threshold`: precision, recall and IoU of moving-object pixels
/// (unknown pixels left out). Each nullopt when its denominator is zero.
/// A pixel is predicted moving when saliency >= threshold (NaN counts as 0). With TP, FP, FN
/// counted over truth-255 (TP, FN) and truth-0 (FP) pixels: precision = TP / (TP + FP),
/// recall = TP / (TP + FN), IoU = TP / (TP + FP + FN).
/// Throws std::invalid_argument when the sizes differ or threshold is not finite.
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
/// E is the union of `extent` clipped to the field [bottom, top], V = top - bottom (overlapping or touching intervals merged,
/// intervals of zero length after clipping dropped); a line lies in E when it is inside one of
/// E's closed intervals. The largest gap is taken over every interval of E, from its top through
/// its lines (sorted) to its bottom; an interval holding no line contributes its whole length.
/// Radians throughout. Throws std::invalid_argument when there are no lines, a line elevation
/// or an interval end is not finite, an interval has top < bottom, or the field is not finite
/// with top > bottom. The overload taking fov_v_rad is the centred field +-fov_v_rad / 2.
struct IncreaseScores {
  double achieved = 0.0;
  double maximum = 0.0;
  double share = 0.0;
  double guaranteed = 0.0;
  int lines_on_object = 0;  ///< n
};
std::optional<IncreaseScores> frame_rate_increase(const std::vector<double>& line_elevation_rad,
                                                  const std::vector<ElevationInterval>& extent,
                                                  const ElevationInterval& field);
std::optional<IncreaseScores> frame_rate_increase(const std::vector<double>& line_elevation_rad,
                                                  const std::vector<ElevationInterval>& extent,
                                                  double fov_v_rad);

/// Share of the valid pixels (valid != 0) whose saliency is >= threshold (NaN counts as 0):
/// what attention marks, measurable without labels. nullopt when no pixel is valid. Throws
/// std::invalid_argument when the sizes differ or threshold is not finite.
std::optional<double> salient_share(const cv::Mat1f& saliency, const cv::Mat1b& valid,
                                    double threshold = 0.5);

/// A plan measured against its own band (the planner's chosen regions), without labels:
/// extent_rad = |B| of the regions clipped to the field and merged, lines_on_band the plan's
/// lines inside B, lines_per_rad = lines_on_band / |B|, density_gain = lines_per_rad / (N / V)
/// (the uniform frame's density is N / V). frame_rate_increase with B as E; nullopt when B is
/// empty. Throws as frame_rate_increase.
struct BandScores {
  double extent_rad = 0.0;
  int lines_on_band = 0;
  double lines_per_rad = 0.0;
  double density_gain = 0.0;
};
std::optional<BandScores> band_scores(const std::vector<double>& line_elevation_rad,
                                      const std::vector<ElevationInterval>& regions,
                                      const ElevationInterval& field);

/// One moving object's recall in one frame: of the pixels with truth 255 (moving) and
/// truth_object == id, how many have saliency >= threshold (NaN counts as 0).
struct ObjectRecall {
  std::int16_t id = -1;
  int pixels = 0;   ///< the object's moving truth pixels in the frame (> 0)
  int salient = 0;  ///< of them, salient
  double recall = 0.0;  ///< salient / pixels
};
/// object_recall for each of `ids` (in that order), leaving out an id with no pixel in the
/// frame. Throws std::invalid_argument when the three images differ in size or threshold is
/// not finite.
std::vector<ObjectRecall> object_recalls(const cv::Mat1f& saliency, const cv::Mat1b& truth,
                                         const cv::Mat1s& truth_object,
                                         const std::vector<std::int16_t>& ids,
                                         double threshold = 0.5);

/// How an object moves along the line of sight: range rate > min_rate_mps recedes,
/// < -min_rate_mps approaches, anything in between crosses (moves across the line of sight, or
/// stands). Throws std::invalid_argument when min_rate_mps is negative or either is not finite.
enum class LineOfSight { receding, approaching, crossing };
LineOfSight line_of_sight(double range_rate_mps, double min_rate_mps);
const char* to_string(LineOfSight direction) noexcept;

/// One object in one frame: its recall and its range rate (an object-frame pair).
struct RecallAtRate {
  double range_rate_mps = 0.0;
  double recall = 0.0;
};
/// Mean and sample standard deviation of a series (sd 0 for one value; both nullopt if empty).
/// sd = sqrt(sum (x - mean)^2 / (count - 1)). Values are used as given (a NaN propagates).
struct Summary {
  std::optional<double> mean;
  std::optional<double> sd;
  std::size_t count = 0;
};
Summary summarize(const std::vector<double>& values);

/// Recall split by direction: per class, the mean (and sample sd) over the object-frame pairs
/// whose range rate puts them in that class (line_of_sight); each pair counts once, whatever
/// its size. Throws as line_of_sight.
struct DirectionRecall {
  Summary receding, approaching, crossing;
};
DirectionRecall direction_recall(const std::vector<RecallAtRate>& pairs, double min_rate_mps);

/// Median and 99th percentile (nearest rank) of a series of durations.
/// median: the middle value of the sorted series, the mean of the two middle ones for an even
/// count; p99: the value of rank ceil(0.99 count) (1-based) in the sorted series; max: the
/// largest. All nullopt for an empty series.
struct TimeSummary {
  std::optional<double> median;
  std::optional<double> p99;
  std::optional<double> max;
};
TimeSummary summarize_times(std::vector<double> values);

}  // namespace fovea::eval
