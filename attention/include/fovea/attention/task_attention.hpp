#pragma once
// Task-driven attention (paper Section 1.1.3): saliency from the geometry of a single
// frame rather than from motion. Each is an Attention chosen by name through make_attention
// ("depth-edges", "normals"); docs/attention.md says when to use which and what each costs
// against the 50 ms budget.
//
// Neither keeps state between frames. Each answers a malformed frame (valid / missing / angle sizes not matching range_m, an empty
// range_m) with a zero map of range_m's size; nothing throws on the real-time path. Not thread-safe
// (one thread at a time); buffers are sized on the first frame of a size and reused.

#include <cstdint>
#include <string>

namespace fovea::attention {

/// "depth-edges": range discontinuities, the occluding contours of objects (where a gripper
/// closes around something, or an obstacle stands out of its background). On each axis
/// (columns, rows) the jump of log range across a pixel, |L(k+1) - L(k-1)|, minus half the
/// jump over twice that span, |L(k+2) - L(k-2)| / 2 (a surface whose range changes smoothly,
/// such as the floor at grazing incidence, cancels out; a step keeps half its size, whatever
/// a mixed pixel in the middle of it does). The larger of the two axes' excesses is ramped:
/// saliency = clamp((excess - min_excess) / (full_excess - min_excess), 0, 1). Only the near
/// side of an edge is salient (the occluding surface, not the background behind it): a pixel
/// whose log range exceeds the nearer of its two neighbours on that axis by half the jump or
/// more is on the far side (or mid-way, a mixed pixel) and gets nothing from that axis. Every
/// pixel of the 5-pixel span must be valid.
struct DepthEdgeConfig {
  /// Excess of log range (unitless, a relative range change) where saliency starts, default
  /// 0.02 (a step of 4%: 0.2 m at 5 m), allowed [0, 10].
  double min_excess = 0.02;
  /// Excess where saliency reaches 1, default 0.06 (a 12% step), allowed (min_excess, 10].
  double full_excess = 0.06;
  /// Throws ConfigError("attention.depth_edges.<field>", ...).
  void validate() const;
};

/// "normals": surface normals from the frame's 3D points (sensor axes), and saliency where they
/// change fast (mode "creases": the convex and concave edges of boxes, tables and parts, where
/// a gripper takes hold even without a range discontinuity) or where they point up (mode
/// "horizontal": surfaces to put things on or pick them from; the floor is one too).
///
/// Normals. The range is first smoothed along each row over 5 columns, each neighbour taking
/// part only when its range is within max_relative_jump of the pixel's (edge-aware box filter;
/// range noise 12 mm otherwise tilts a normal by about 25 deg at 5 m). The normal is the cross
/// product of the central differences of the smoothed 3D points, two columns and one row apart
/// (a baseline of 0.07 m across and 0.14 m down at 5 m on the default grid), normalised and
/// turned towards the sensor. A pixel has no normal when one of those four neighbours is
/// invalid or beyond max_relative_jump (a depth edge: not the same surface).
///
/// Creases: the largest angle between the pixel's normal and those two columns or one row
/// away, ramped from crease_min_deg (0) to crease_full_deg (1). Horizontal: the angle between
/// the normal and up (the world's +z through the frame's odometry rotation; the sensor's +z
/// without odometry), 1 within horizontal_full_deg, 0 beyond horizontal_min_deg, linear between.
struct NormalsConfig {
  std::string mode = "creases";  ///< "creases" or "horizontal"
  /// Relative range difference beyond which two neighbours are not the same surface. Unitless,
  /// default 0.25, allowed (0, 10]: floors at grazing incidence change by up to 18% per row.
  double max_relative_jump = 0.25;
  /// Creases: angle where saliency starts, degrees, default 25, allowed [0, 180].
  double crease_min_deg = 25.0;
  /// Creases: angle where saliency reaches 1, degrees, default 60, allowed (crease_min_deg,
  /// 180].
  double crease_full_deg = 60.0;
  /// Horizontal: tilt from up with full saliency, degrees, default 10, allowed [0, 90].
  double horizontal_full_deg = 10.0;
  /// Horizontal: tilt from up beyond which saliency is 0, degrees, default 20, allowed
  /// (horizontal_full_deg, 90].
  double horizontal_min_deg = 20.0;
  /// Throws ConfigError("attention.normals.<field>", ...).
  void validate() const;
};

}  // namespace fovea::attention
