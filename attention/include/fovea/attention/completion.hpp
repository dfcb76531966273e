#pragma once
// Surface completion: a salient region grown over the surface it belongs to.
//
// Motion attention marks the pixels whose range changed. Parts of a moving object whose range
// does not change are not marked: a cylinder turning about its own axis (the manipulator's
// turret), the lowest rows of a robot where it meets the floor at the floor's range, the
// inside of a large flat side that slid along itself. The planner then puts the band on the
// part of the object that moved, and the rest of it is sampled at the uniform density.
//
// Completion grows the salient components at least min_seed_rows tall (pixels with saliency
// >= min_seed_saliency; a horizontal depth edge flickering under vibration is one row high)
// into their 4-neighbours on the same smooth surface. A neighbour q of a pixel p is taken when
//   - the step is a surface's: |r_q - r_p| <= max_slope * r_p * dtheta + step_noise_m (r the
//     ranges, dtheta the angle between the two rays along that axis);
//   - q itself lies on a surface that faces the sensor: vertically, the range changes across
//     q (between its neighbours above and below, those within 25% of q's range: a neighbour
//     across a depth edge does not count) by no more than the same bound per step;
//     horizontally, towards at least one usable neighbour (an object's side column has the
//     wall or the floor beside it);
//   - its range is within max_range_spread_m of the seed pixel the growth started from;
//   - its column is within the seed component's columns, widened by column_pad each side.
// A surface that faces the sensor changes range slowly from row to row (a vertical one at
// elevation e by r * tan(e) * dtheta); a floor or a table top seen at a grazing angle g changes
// by r * dtheta / tan(g), several times more (at 5 m, 0.82 deg rows, a floor 1 m below: 0.36 m
// per row), so the growth stops where an object stands on one (the floor pixel touching a
// wheel fails the second test), and at every depth edge. A grown pixel takes the saliency of
// the pixel it grew from (never lowers one). The growth is breadth-first from every seed at
// once and stops after max_growth times the seeds' count of pixels, so a false positive cannot
// flood a wall.
//
// It keeps no state and runs after any attention algorithm (AttentionConfig::completion);
// compute_ms includes it. Invalid and missing pixels are never grown into or through.

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "fovea/attention/components.hpp"
#include "fovea/core/frame.hpp"
#include "fovea/core/param_table.hpp"

namespace fovea::attention {

struct CompletionConfig {
  /// Off by default (the paper's attention is unchanged).
  bool enabled = false;
  /// Pixels at least this salient seed the growth. Unitless, default 0.2, allowed (0, 1].
  double min_seed_saliency = 0.2;
  /// Largest range change per radian of ray angle, relative to range (the tangent of the
  /// angle between the surface and the line of sight's normal plane). Unitless, default 1
  /// (surfaces inclined more than 45 deg to the line of sight stop the growth), allowed
  /// [0, 100].
  double max_slope = 1.0;
  /// Range noise allowance of a step between neighbours, metres, default 0.03 (about 1.8
  /// sigma of the difference of two readings with the scenes' 12 mm noise), allowed [0, 10].
  double step_noise_m = 0.03;
  /// A grown pixel's range is within this of its seed's, metres, default 0.5, allowed
  /// (0, 100].
  double max_range_spread_m = 0.5;
  /// Pixels grown at most, as a multiple of the seeds' count. Unitless, default 2 (an object
  /// two thirds of which did not move), allowed [0, 100].
  double max_growth = 2.0;
  /// Seeds come from 8-connected salient components at least this many rows tall. Rows,
  /// default 2, allowed [1, 1e6].
  int min_seed_rows = 2;
  /// A pixel grows only within its seed component's columns, widened by this many on each
  /// side. Columns, default 2, allowed [0, 1e6].
  int column_pad = 2;
  /// The parameters: names, ranges and meanings (validate(), --set and the docs list).
  static ParamTable<CompletionConfig> params();
  /// Throws ConfigError("attention.completion.<field>", ...).
  void validate() const;
};

/// The growth itself, reusable buffers; SurfaceCompletion::apply() grows `saliency` (the map
/// of `frame`, same size) in place and returns the number of pixels it grew. A frame whose
/// valid / missing / angle sizes do not match range_m, or a map of another size, grows nothing.
class SurfaceCompletion {
 public:
  explicit SurfaceCompletion(const CompletionConfig& config);
  int apply(const Frame& frame, cv::Mat1f& saliency);

 private:
  CompletionConfig config_;
  std::vector<int> queue_;
  cv::Mat1f seed_range_;
  cv::Mat1b usable_, valid_, seed_mask_;
  cv::Mat1i labels_;
  std::vector<ComponentStats> stats_;
  ComponentLabeller labeller_;
};

}  // namespace fovea::attention
