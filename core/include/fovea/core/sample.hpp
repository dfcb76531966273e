#pragma once
// One measurement of the scanner, as it leaves the sensor.

#include <cstdint>
#include <optional>
#include <vector>

#include "fovea/core/geometry.hpp"
#include "fovea/core/mirror_plan.hpp"

namespace fovea {

/// Ground-truth object id meaning "the ray hit nothing".
constexpr std::int16_t kNoObject = -1;

struct Sample {
  double time_s = 0.0;          ///< sensor clock, seconds
  std::uint32_t frame = 0;      ///< sensor frame number
  std::uint16_t line = 0;       ///< scan line within the frame, 0 = first scanned (top)
  std::uint16_t index = 0;      ///< sample slot within the line, 0 .. samples_per_line - 1
  float azimuth_rad = 0.0f;     ///< mirror azimuth (sensor axes), as commanded
  float elevation_rad = 0.0f;   ///< mirror elevation (sensor axes), as commanded
  float range_m = 0.0f;         ///< Euclidean range; 0 when !valid
  float intensity = 0.0f;       ///< return strength in [0, 1]; 0 when !valid
  bool valid = false;           ///< false: no return (beyond range, grazing, dropout)
  bool has_truth = false;       ///< whether truth_object / truth_moving are known
  bool truth_moving = false;    ///< the ray hit an object that moves
  std::int16_t truth_object = kNoObject;  ///< id of the object the ray hit, kNoObject if none
};

/// What the sensor says about one frame it scans: the plan it used and why.
struct ScanInfo {
  std::uint64_t frame = 0;
  FrameKind kind = FrameKind::uniform;  ///< slot kind (even uniform, odd zoomed)
  MirrorPlan plan;                      ///< the plan actually scanned
  bool plan_fallback = false;  ///< a zoomed slot scanned uniform because no valid plan came in time
  /// The frame is one instant (a replayed recording: its format has no sample times), so its
  /// rows carry no times of their own; the samples' times are the slot's schedule only.
  bool instant = false;
  double start_time_s = 0.0;
  std::optional<StampedPose> odometry;  ///< reported world_from_sensor at the frame's mid time
};

/// All samples of one scanned frame, in time order, and its metadata.
struct ScannedFrame {
  ScanInfo info;
  std::vector<Sample> samples;
};

}  // namespace fovea
