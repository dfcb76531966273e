#pragma once
// Per-frame scores of one run of the loop over a source and their summaries: the numbers of
// the paper's Table 2 and the `fovea eval` JSON (docs/evaluation.md defines each).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fovea/eval/metrics.hpp"

namespace fovea::eval {

/// Range rates within +-this many m/s count as crossing, not receding or approaching
/// (line_of_sight in the direction recall).
inline constexpr double kLineOfSightMinRateMps = 0.5;

/// One moving object's recall in a scored uniform frame, with its motion along the line of
/// sight at the frame's mid time (World::moving_object_motion).
struct ObjectFrameRecall {
  std::string name;
  ObjectRecall recall;
  double range_rate_mps = 0.0;      ///< from the sensor (ObjectMotion::range_rate_mps)
  double own_range_rate_mps = 0.0;  ///< its own motion (ObjectMotion::own_range_rate_mps)
};

/// Scores of one uniform frame with ground truth and at least one moving-object pixel.
struct UniformFrameScore {
  std::uint64_t frame = 0;
  SaliencyScores saliency;
  SegmentationScores segmentation;
  /// Per moving object with truth pixels in the frame, when the frame carries truth_object and
  /// the world gives its objects' motion (built-in scenes); empty otherwise.
  std::vector<ObjectFrameRecall> objects;
};

/// One moving object's frame-rate increase in a zoomed frame (its own extent as E).
struct ObjectIncrease {
  std::string name;  ///< the world's name for it, e.g. "drone"
  IncreaseScores increase;
};

/// Scores of one zoomed frame whose scene shows a moving object.
struct ZoomedFrameScore {
  std::uint64_t frame = 0;
  bool plan_fallback = false;            ///< scanned uniform: no plan in time
  std::int64_t source_uniform_frame = -1;
  IncreaseScores increase;               ///< E = the union of every moving object's extent
  /// Per moving object in view, when the world can tell them apart (built-in scenes); empty
  /// otherwise.
  std::vector<ObjectIncrease> objects;
};

/// What one uniform frame and its plan show without labels (every source, truth or not).
struct UnlabelledFrameScore {
  std::uint64_t frame = 0;
  std::optional<double> salient_share;  ///< salient_share() of the frame's valid pixels
  bool plan_salient = false;            ///< the planner found a region of interest
  std::optional<BandScores> band;       ///< band_scores() of the plan (salient plans only)
};

/// Wall-clock times per frame, milliseconds.
struct StageSeries {
  std::vector<double> scan_ms;       ///< simulator (every frame)
  std::vector<double> receiver_ms;   ///< every frame
  std::vector<double> attention_ms;  ///< uniform frames
  std::vector<double> planner_ms;    ///< uniform frames
};

struct RunScores {
  std::vector<UniformFrameScore> uniform;
  std::vector<ZoomedFrameScore> zoomed;
  std::uint64_t zoomed_frames_total = 0;  ///< zoomed frames after warm-up, object in view or not
  std::uint64_t fallbacks = 0;            ///< zoomed slots scanned uniform (whole run)
  /// Immediate steering (loop::Steering): uniform-frame plans that made the window and steered
  /// the next zoomed frame, and plans that were late and pipelined (whole run; both 0 with
  /// pipelined steering).
  std::uint64_t immediate_plans = 0;
  std::uint64_t late_plans = 0;
  /// Every uniform frame after warm-up that attention ran on, truth or not.
  std::vector<UnlabelledFrameScore> unlabelled;
  StageSeries times;
};

/// One object's scores over a run (the zoomed frames it was in view in).
struct ObjectSummary {
  std::string name;
  Summary increase, share_of_potential, guaranteed_increase;
};

struct RunSummary {
  Summary object_saliency, background_saliency, precision, recall, iou;
  Summary increase, max_increase, share_of_potential, guaranteed_increase;
  /// Per zoomed frame with per-object scores, the smallest over the objects in view of each
  /// object's achieved increase, share and guaranteed increase; summarised over the run.
  Summary min_object_increase, min_object_share, min_object_guaranteed;
  std::vector<ObjectSummary> objects;  ///< in order of first appearance
  /// Without labels: salient share of valid pixels; share of plans that were salient (0/1 per
  /// uniform frame); band extent (deg), lines per degree on the band and line-density gain
  /// over the uniform frame, over the salient plans.
  Summary salient_share, plan_salient, band_extent_deg, band_lines_per_deg, band_density_gain;
  /// Object recall over the object-frame pairs of the scored uniform frames, split by the range
  /// rate from the sensor and by the object's own motion along the line of sight
  /// (direction_recall with kLineOfSightMinRateMps); every count 0 without per-object truth.
  DirectionRecall recall_by_range_rate, recall_by_own_motion;
  /// Per object with per-object truth, in order of first appearance: its recall, range rate
  /// and own range rate over the scored uniform frames it has pixels in.
  struct ObjectRecallSummary {
    std::string name;
    Summary recall, range_rate_mps, own_range_rate_mps;
  };
  std::vector<ObjectRecallSummary> object_recalls;
  TimeSummary scan_ms, receiver_ms, attention_ms, planner_ms;
};
RunSummary summarize_run(const RunScores& run);

/// One source run with and without heuristics (the paper's Table 2 columns).
struct SourceEvaluation {
  std::string name;
  std::string attention;     ///< algorithm name
  std::string planner;       ///< algorithm name
  std::uint64_t frames = 0;  ///< sensor frames run
  int warmup_frames = 0;     ///< sensor frames left out of the scores at the start
  bool has_truth = false;
  RunScores with_heuristics;
  RunScores without_heuristics;
};

}  // namespace fovea::eval
