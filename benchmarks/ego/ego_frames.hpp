#pragma once
// Shared by the ego-motion benchmarks: a built-in scene's uniform frames as the receiver
// assembles them, the sensor's true pose at each frame's mid time, and the relative pose error.

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "fovea/core/frame.hpp"
#include "fovea/loop/source.hpp"
#include "fovea/receiver/receiver.hpp"
#include "fovea/sensor/scenes.hpp"

namespace fovea::bench {

struct PosedFrames {
  std::vector<Frame> frames;  ///< uniform frames, odometry as the scene reports it
  std::vector<Pose> truth;    ///< true world_from_sensor at each frame's mid time
};

/// A built-in scene's or a range-sequence folder's uniform frames as `fovea eval` scans them
/// (`flyback_s` >= 0: with that vertical flyback, as `--flyback-ms`; < 0: the source's).
/// With `need_truth` (RPE), frames without a true pose are left out; otherwise they are all
/// kept and `truth` is empty.
inline PosedFrames uniform_frames(const std::string& scene_or_folder, bool need_truth = true,
                                  double flyback_s = -1.0) {
  loop::SourceSpec spec = loop::resolve_source(scene_or_folder);
  if (flyback_s >= 0.0) spec.scanner.flyback_s = flyback_s;
  sensor::SimulatedScanner scanner(spec.world, spec.scanner, spec.noise, spec.odometry);
  receiver::FrameAssembler assembler(scanner.geometry());
  PosedFrames out;
  const std::uint64_t n = scanner.frames().value_or(80);
  for (std::uint64_t f = 0; f < n; f += 2) {
    const ScannedFrame scanned = scanner.scan(f, nullptr);
    assembler.begin(scanned.info);
    assembler.add(scanned.samples);
    Frame frame = assembler.finish();
    if (need_truth) {
      const double mid = 0.5 * (frame.start_time_s + frame.end_time_s);
      const auto pose = spec.world->true_pose(mid, static_cast<std::uint32_t>(f));
      if (!pose) continue;
      out.truth.push_back(*pose);
    }
    out.frames.push_back(std::move(frame));
  }
  return out;
}

/// Relative pose error of one step: translation (mm) and rotation (deg) of
/// (truth_a^-1 truth_b)^-1 (estimate_a^-1 estimate_b).
struct StepError {
  double translation_mm = 0.0;
  double rotation_deg = 0.0;
  /// The error's rotation vector about the sensor's x (roll), y (pitch) and z (yaw) axes, deg.
  Eigen::Vector3d axes_deg = Eigen::Vector3d::Zero();
};
inline StepError relative_pose_error(const Pose& truth_a, const Pose& truth_b, const Pose& est_a,
                                     const Pose& est_b) {
  const Pose e = (truth_a.inverse() * truth_b).inverse() * (est_a.inverse() * est_b);
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  const Eigen::AngleAxisd r(e.rotation());
  return {1e3 * e.translation().norm(), r.angle() * kDeg, r.angle() * kDeg * r.axis()};
}

/// Mean, RMS and max of a list.
struct Summary {
  double mean = 0.0, rms = 0.0, max = 0.0;
  std::size_t n = 0;
};
inline Summary summarise(const std::vector<double>& v) {
  Summary s;
  s.n = v.size();
  for (double x : v) {
    s.mean += x;
    s.rms += x * x;
    s.max = std::max(s.max, x);
  }
  if (!v.empty()) {
    s.mean /= static_cast<double>(v.size());
    s.rms = std::sqrt(s.rms / static_cast<double>(v.size()));
  }
  return s;
}

}  // namespace fovea::bench
