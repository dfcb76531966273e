#pragma once
// Motion compensation of a per-pixel range model: carries a model learnt on a frame's
// grid into the viewpoint of the next frame, given the sensor's motion between them
// (current_from_previous, from odometry). Used by the "background" algorithm when
// BackgroundModelConfig::motion_compensation is on ("background-mc"); public so that its
// mechanism can be tested on its own.
//
// Mechanism. Each model pixel (row i, column j) with a model (samples > 0) is the 3D point
// p = mean * ray(col_azimuth_rad[j], row_elevation_rad[i]) in the previous sensor frame. It is
// moved, p' = current_from_previous * p, and projected into the same grid seen from the new
// viewpoint: its azimuth gives a fractional column u, its elevation a fractional row v (by
// linear interpolation of the grid's angles, which must be strictly monotonic). It covers the
// 2 x 2 pixels (i, j) around it, |j - u| < 1 and |i - v| < 1 (so the near side of a depth edge
// reaches every pixel its surface may now cover); points outside the grid or behind the sensor
// are dropped. Its range at each is |p'| corrected to the pixel's centre by the model's local
// range gradient: r = |p'| + (|p'| / mean) (g_col (j - u) + g_row (i - v)), g_col and
// g_row in metres per pixel from the neighbouring model pixels (central difference when the two
// one-sided differences agree, within 0.05 m + 25% of the larger; otherwise the smaller one-
// sided difference, which is the side of the depth edge the pixel belongs to; 0 without a
// modelled neighbour). Without that correction, a sub-pixel shift on a steep surface (the floor
// seen at grazing incidence changes range by 0.3-1.5 m per row) would be taught to the model as
// a range change every frame. When several points cover one pixel, the nearest surface wins
// (z-buffer); points on one surface (ranges within 1% + 0.02 m) go by their distance to the
// pixel's centre, the nearest point winning. The winner's variance, sample count and label move
// with it. Misregistration at an edge thus leaves the near surface a pixel too wide: the far
// surface's pixels next to it are "farther" than the model (relearnt, never salient) rather
// than a false "closer" line along the edge.
//
// Pixels that no point reached: a crack (both horizontal or both vertical neighbours reached,
// which a slight magnification of the image leaves) is filled from that pair (the pair with
// the nearer surface when both are): their mean range, larger variance and fewer samples when
// they are one surface (ranges within 10%), otherwise the nearer one's model; the rest are
// uncovered (the motion revealed them, or they entered the field): no model (mean, variance,
// samples 0, label 0), so they relearn without being called motion.
//
// Ownership and threads: a ModelWarp owns its output and scratch planes, sized by set_grid
// (which allocates); warp() allocates nothing. Not thread-safe (one thread at a time).

#include <cstdint>
#include <vector>

#include "fovea/core/geometry.hpp"

namespace fovea::attention {

/// What one warp() did, in pixels.
struct ModelWarpCounts {
  int projected = 0;  ///< model pixels (samples > 0) projected
  int outside = 0;    ///< of those, landing outside the grid or behind the sensor
  int occluded = 0;   ///< of those, losing their pixel to a nearer surface (z-buffer)
  int reached = 0;    ///< grid pixels that received a model point
  int cracks = 0;     ///< grid pixels filled from a neighbour (crack between reached pixels)
  int uncovered = 0;  ///< grid pixels left without a model
};

class ModelWarp {
 public:
  /// Prepares for a grid (rows top first, columns left first, as in fovea::Frame) and sizes
  /// the planes. Throws std::invalid_argument when either list is empty, holds a non-finite
  /// angle, or (with two or more entries) is not strictly monotonic.
  void set_grid(const std::vector<double>& row_elevation_rad,
                const std::vector<double>& col_azimuth_rad);
  int width() const noexcept { return width_; }
  int height() const noexcept { return height_; }

  /// Warps a model on the grid by `current_from_previous` (the sensor's motion: a point in the
  /// previous sensor frame times it is the point in the current one; must be a valid rigid
  /// transform, which the caller checks). Each input plane holds width() * height() values,
  /// row-major: mean range (metres), variance (m^2), samples learnt (0: no model) and a label
  /// byte carried opaquely. The result is in model() and label(); the inputs are not changed.
  ModelWarpCounts warp(const Pose& current_from_previous, const float* mean, const float* variance,
                       const float* samples, const std::uint8_t* label);

  /// The warped model: [mean | variance | samples], each width() * height() floats (the layout
  /// of the background model, so a caller may swap it with its own).
  std::vector<float>& model() noexcept { return model_; }
  /// The warped labels, width() * height() bytes.
  std::vector<std::uint8_t>& label() noexcept { return label_; }

  /// The build warp() runs: the same code compiled for the baseline ISA or, on x86-64 with
  /// GCC, for AVX2 or AVX-512 (without fused multiply-adds, so all give the same bits). By
  /// default the widest the CPU runs; `wide` = false forces the baseline (tests compare the
  /// two). Returns whether a wider build than the baseline is now in use.
  bool use_wide_build(bool wide) noexcept;
  /// The build in use: "baseline", "avx2" or "avx512".
  const char* build_name() const noexcept;

 private:
  enum class Build { baseline, avx2, avx512 };
  static Build widest_build() noexcept;
  ModelWarpCounts warp_body(const Pose& current_from_previous, const float* mean,
                            const float* variance, const float* samples, const std::uint8_t* label);
  ModelWarpCounts warp_avx2(const Pose& current_from_previous, const float* mean,
                            const float* variance, const float* samples, const std::uint8_t* label);
  ModelWarpCounts warp_avx512(const Pose& current_from_previous, const float* mean,
                              const float* variance, const float* samples,
                              const std::uint8_t* label);

  Build build_ = widest_build();
  int width_ = 0;
  int height_ = 0;
  std::vector<double> row_elevation_rad_, col_azimuth_rad_;
  // Angle -> fractional index: (angle - first) * inv_pitch when evenly spaced, otherwise by
  // search in the angle lists.
  bool rows_uniform_ = true, cols_uniform_ = true;
  float row_first_ = 0.0f, row_inv_pitch_ = 0.0f, col_first_ = 0.0f, col_inv_pitch_ = 0.0f;
  std::vector<float> row_cos_, row_sin_, col_cos_, col_sin_;
  std::vector<float> model_;
  std::vector<std::uint8_t> label_;
  std::vector<float> grad_col_, grad_row_;  // per column of the row: metres per pixel
  // The z-buffer, per grid pixel: the winner's corrected range, distance to the pixel's
  // centre and index (-1: none). Planes, so that a point's two candidate columns are adjacent.
  std::vector<float> depth_, offset_;
  std::vector<int> source_;
  std::vector<float> u_, v_, range_;          // per column of the row: fractional column, row, |p'|
  std::vector<std::uint64_t> won_;  // a bit per model pixel: won a pixel in this warp
  std::vector<float> ray_x_, ray_y_, ray_z_;  // per column: R (cos az, sin az, 0)
};

}  // namespace fovea::attention
