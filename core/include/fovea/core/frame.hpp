#pragma once
// A received frame: one frame's samples turned into images on a regular azimuth grid, one row
// per scan line (paper Figure 4's "uniform" and "zoomed" images). Produced by fovea::receiver
// or read from a range sequence; consumed by attention, planner, eval and I/O.

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "fovea/core/geometry.hpp"
#include "fovea/core/mirror_plan.hpp"

namespace fovea {

/// CDnet ground-truth values used in Frame::truth and range-sequence masks.
constexpr std::uint8_t kTruthBackground = 0;
constexpr std::uint8_t kTruthUnknown = 170;
constexpr std::uint8_t kTruthMoving = 255;

struct Frame {
  std::uint64_t number = 0;              ///< sensor frame number
  FrameKind kind = FrameKind::uniform;
  MirrorPlan plan;                       ///< plan the frame was scanned with
  bool plan_fallback = false;            ///< zoomed slot scanned uniform (no plan in time)
  /// One instant (ScanInfo::instant): nothing moved between the rows, whatever the slot's times.
  bool instant = false;
  double start_time_s = 0.0;             ///< the slot's schedule (sensor clock)
  double end_time_s = 0.0;

  /// Per row (top first, non-increasing): the line's elevation, radians. size() == height.
  std::vector<double> row_elevation_rad;
  /// Per column (left first, decreasing): the grid azimuth, radians. size() == width.
  std::vector<double> col_azimuth_rad;

  cv::Mat1f range_m;     ///< height x width, metres; 0 where invalid
  cv::Mat1f intensity;   ///< height x width, [0, 1]; 0 where invalid
  cv::Mat1b valid;       ///< 255 where a return was measured, 0 otherwise
  cv::Mat1b truth;       ///< CDnet values (0/170/255); empty when the source has no truth
  /// Ground-truth id of the object each cell's sample hit (-1: nothing, or unknown); filled
  /// with `truth` by the receiver from the samples, empty where the source gives none.
  cv::Mat1s truth_object;

  bool complete = true;               ///< false when samples were missing
  std::size_t missing_samples = 0;    ///< grid cells with no sample at all (not "no return")
  cv::Mat1b missing;                  ///< 255 where no sample arrived; empty when complete

  std::optional<StampedPose> odometry;  ///< reported sensor pose at the frame's mid time

  int width() const noexcept { return range_m.cols; }
  int height() const noexcept { return range_m.rows; }
  bool has_truth() const noexcept { return !truth.empty(); }
};

/// A copy that shares no pixel buffers with `frame` (cv::Mat copies are shallow).
Frame deep_copy(const Frame& frame);

/// Points in sensor coordinates of every valid grid cell, row-major.
std::vector<Eigen::Vector3f> frame_points(const Frame& frame);

}  // namespace fovea
