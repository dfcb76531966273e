#pragma once
// The benchmark workload: the same frames for fovea and for every peer. Used by
// benchmarks/bench_fovea.cpp and `fovea bench`; pure (no files, no threads).
//
//  - record_scene(): runs the shipped loop (loop::FoveationLoop with the given config, the
//    simulator's ray casting included) over a built-in scene and keeps every scanned frame's
//    samples and every received uniform frame (with ground truth), and the wall time of each
//    step. Zoomed frames were steered by the plans of that run.
//  - ReplayPipeline: one loop step on pre-rendered samples (receiver, then loop::FoveationStep)
//    as FoveationLoop::step does it minus the scan. Replayed samples cannot be steered: a
//    replayed zoomed frame keeps the plan it was recorded with.
//  - upscale_frame(): a received frame on a finer grid (nearest neighbour for range, validity,
//    truth and missing, so no range is blended across a depth edge; row elevations and column
//    azimuths interpolated linearly over the same field), for the cost at 366 x 254 and ~1 Mpx.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fovea/attention/attention.hpp"
#include "fovea/core/frame.hpp"
#include "fovea/core/saliency.hpp"
#include "fovea/core/sample.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/loop/foveation_loop.hpp"
#include "fovea/loop/foveation_step.hpp"
#include "fovea/planner/planner.hpp"
#include "fovea/receiver/receiver.hpp"

namespace fovea::peers {

struct SceneRecording {
  std::string scene;  ///< the source's name
  ScanGeometry geometry;
  std::vector<ScannedFrame> scanned;  ///< every sensor frame, in order, as scanned
  std::vector<Frame> uniform;         ///< the received uniform frames, in order (deep copies)
  std::vector<double> step_ms;        ///< wall time of each FoveationLoop::step(), ms
  std::vector<double> scan_ms;        ///< of which the simulator (ray casting), ms
};

/// Runs `frames` sensor frames (default: the scene's length) of built-in scene `scene` (name or
/// number) through loop::FoveationLoop with `config`. Throws ConfigError for an unknown scene
/// or a bad config.
SceneRecording record_scene(const std::string& scene, const loop::LoopConfig& config,
                            std::optional<std::uint64_t> frames = std::nullopt);

/// `frame` on a width x height grid over the same field (see the file comment). Throws
/// std::invalid_argument when width or height is < 1 or the frame is empty.
Frame upscale_frame(const Frame& frame, int width, int height);

/// One control-loop step on pre-rendered samples. Not thread-safe.
class ReplayPipeline {
 public:
  /// reuse_buffers true: attention writes into one SaliencyMap and the received frame's images
  /// are handed back to the receiver; false: as FoveationLoop::step() (a new map and frame
  /// each frame). Throws ConfigError on a bad config.
  ReplayPipeline(const ScanGeometry& geometry, const loop::LoopConfig& config,
                 bool reuse_buffers = true);
  /// Receives `scanned` and runs the foveation step on it. Returns whether the frame was
  /// uniform (and so planned from).
  bool step(const ScannedFrame& scanned);
  const Frame& frame() const noexcept { return frame_; }
  const SaliencyMap& saliency() const noexcept { return map_; }
  const planner::PlanResult& plan() const noexcept { return plan_; }
  /// Forgets the attention's state (a new pass over a recording).
  void reset() { foveation_.reset_attention(); }

 private:
  ScanGeometry geometry_;
  bool reuse_;
  receiver::FrameAssembler assembler_;
  loop::FoveationStep foveation_;
  Frame frame_;
  SaliencyMap map_;
  planner::PlanResult plan_;
};

}  // namespace fovea::peers
