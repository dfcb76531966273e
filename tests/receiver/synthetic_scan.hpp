#pragma once
// Test helper: a ScannedFrame built straight from the scan geometry, every active sample at the
// mirror's true azimuth, in time order, with a scene given as a function of (azimuth,
// elevation).

#include <cstdint>
#include <functional>

#include "fovea/core/mirror_plan.hpp"
#include "fovea/core/sample.hpp"
#include "fovea/core/scan_geometry.hpp"

namespace fovea::test {

struct SceneValue {
  float range_m = 0.0f;
  float intensity = 0.0f;
  bool valid = true;
  bool moving = false;  ///< the ray hits a moving object (truth)
};
using Scene = std::function<SceneValue(double azimuth_rad, double elevation_rad)>;

inline ScannedFrame synthetic_scan(const ScanGeometry& g, std::uint64_t frame,
                                   const MirrorPlan& plan, const Scene& scene,
                                   bool with_truth = false) {
  ScannedFrame out;
  out.info.frame = frame;
  out.info.kind = plan.kind;
  out.info.plan = plan;
  out.info.start_time_s = g.frame_start_s(frame);
  const int first = g.first_active_sample();
  const int lines = static_cast<int>(plan.elevation_rad.size());
  for (int l = 0; l < lines; ++l) {
    const bool ltr = g.sweeps_left_to_right(frame, l);
    const double el = plan.elevation_rad[static_cast<std::size_t>(l)];
    for (int k = first; k < first + g.active_samples_per_line(); ++k) {
      const double az = g.sample_azimuth_rad(k, ltr);
      const SceneValue v = scene(az, el);
      Sample s;
      s.time_s = g.sample_time_s(frame, l, k);
      s.frame = static_cast<std::uint32_t>(frame);
      s.line = static_cast<std::uint16_t>(l);
      s.index = static_cast<std::uint16_t>(k);
      s.azimuth_rad = static_cast<float>(az);
      s.elevation_rad = static_cast<float>(el);
      s.valid = v.valid;
      s.range_m = v.valid ? v.range_m : 0.0f;
      s.intensity = v.valid ? v.intensity : 0.0f;
      s.has_truth = with_truth;
      s.truth_moving = with_truth && v.moving;
      s.truth_object = with_truth && v.moving ? 1 : kNoObject;
      out.samples.push_back(s);
    }
  }
  return out;
}

/// Range 5 + azimuth (radians): each cell's range says which sample it came from.
inline SceneValue azimuth_scene(double az, double /*el*/) {
  return {static_cast<float>(5.0 + az), 0.5f, true, false};
}

}  // namespace fovea::test
