#pragma once
// Zoom refinement (fovea's addition beyond the paper): the zoomed frame sees the object's
// vertical edges at its own, several times finer, line spacing; the next plan uses that.
//
// A uniform frame only says that an edge lies somewhere between the last salient row and the
// next row (0.8 deg apart with 76 lines), so the planner's band ends at that cell's boundary
// plus a margin of about half a row: on average half a row of the band at each end lies off the
// object. The zoomed frame planned from that uniform frame scans the margin too, densely.
//
// For each end of a run of salient rows (a row is salient when its maximum saliency reaches
// the planner's threshold), EdgeRefiner remembers the object's range there (the median over the
// end row's salient columns) and a window of columns (those columns widened by search_deg at
// each side: the object may move sideways by the zoomed frame). A line "sees the object" when
// at least min_column_share times as many samples as the end row had salient columns lie in the
// window within range_tolerance_m of that range. An end is kept only when the next row beyond
// it, in the same uniform frame, does not see the object by that test (a depth step at the
// edge: the floor under a robot's wheels makes none, so a bottom edge standing on the floor
// keeps the planner's margin). In the zoomed frame planned from that uniform frame
// (plan.source_uniform_frame), the walk starts at the line nearest the end row, which must
// see the object (or, when that line lies beyond the row and does not, as where the row's beam
// grazed the edge, at the nearest line inwards that does, within a quarter row), and goes
// outwards line by line while the lines see it; the first line that
// does not, plus margin_deg, is the bound, measured at the zoomed frame's mid-time. Its rate is
// how fast it moved since the zoomed frame before (see hints(); outwards, or inwards by at least
// inward_min_rows); the planner moves it on by that rate to the time its plan is scanned. The next
// plan whose band ends at the same row pair ends there instead of at the cell boundary plus
// wta.margin_deg; where the edge has crossed a row since, a plan whose end row it is now beyond
// still takes it (PlanContext::edge_hints says exactly when), and a band too short for the optical
// resolution keeps a hinted end and grows at the other.
//
// No hint is made when the zoomed frame cannot tell: it was scanned uniform (a fallback), its
// source map is not among the last four remembered, its image is not the map's width, the line
// nearest the end row is more than a quarter row away or does not see the object (it moved)
// and no line inwards within a quarter row does (or that line is at the row), the walk meets a
// step of more than half a row (the lines there are too sparse to locate the edge better than
// the uniform rows), or goes more than half a row beyond the next row (beyond the reach's last
// row, for a walked top reach). A walk that runs out of lines beyond the end row makes a probe
// hint (probe_lines beyond the last line).
//
// Widening along the object: an end whose next row beyond does see the object (no depth step:
// the object goes on there, unsalient, as a manipulator's turret does under its moving arm)
// is not refined (a top end is walked past its reach); the rows
// on from it that see the object are its reach (reaches(), PlanContext::reach_hints). When the band
// is too short for its lines at the optical resolution, it grows into the reach first rather than
// about its centre.
//
// Not thread-safe (keeps the last frames' references); observe_uniform allocates (it is called
// once per uniform frame, before the plan made from it, which uses its reaches).

#include <cstdint>
#include <deque>
#include <vector>

#include "fovea/core/frame.hpp"
#include "fovea/core/saliency.hpp"
#include "fovea/planner/planner.hpp"

namespace fovea::planner {

struct RefineConfig {
  bool enabled = false;  ///< the loop refines the planner's band ends
  /// A zoomed sample within this of the object's range (the median over the end row's salient
  /// columns) sees the object, (0, 10].
  double range_tolerance_m = 0.25;
  /// The end row's salient columns widened by this at each side, degrees of azimuth: where the
  /// object can have moved to by the zoomed frame, [0, 20].
  double search_deg = 3.0;
  /// A line sees the object when this share of the end row's salient-column count is found in
  /// the window, (0, 1]. Low, because an end row's salient columns count the pixels an object
  /// left as well as those it reached, and an arm narrows towards its tip.
  double min_column_share = 0.1;
  double margin_deg = 0.05;  ///< added beyond the first line off the object, [0, 5]
  /// A bound that moved inwards since the zoomed frame before by at least this many map rows
  /// gets a negative rate (a lowering arm's top); a smaller inward change is the lines' jitter.
  double inward_min_rows = 0.3;  ///< [0, 10]
  /// When the walk runs out of lines (the object seen up to the band's last line), the hint is
  /// that line plus this many of the frame's line spacings plus margin_deg: a probe beyond.
  double probe_lines = 1.0;  ///< [0, 20]
  // Always on: a band too short for the optical resolution grows along the object first
  // (reaches()); a grazed end row starts the walk at the nearest inward line that sees the
  // object; a top end with a reach is walked up to half a row beyond the reach's last row.
  /// The parameters: names, ranges and meanings (validate(), --set and the docs list).
  static ParamTable<RefineConfig> params();
  void validate() const;  ///< throws ConfigError("loop.refine.<field>", ...)
};

class EdgeRefiner {
 public:
  /// `threshold`: the planner's per-row threshold (wta.threshold): a row is salient when its
  /// maximum saliency reaches it. Throws ConfigError on a bad config.
  EdgeRefiner(const RefineConfig& config, double threshold);

  /// Remembers the run ends of a uniform frame's map (keyed by map.frame) and their object
  /// ranges from `uniform`. A map that does not match the frame's size is not remembered.
  void observe_uniform(const Frame& uniform, const SaliencyMap& map);
  /// Measures the edges in a zoomed frame scanned with a plan made from a remembered map
  /// (plan.source_uniform_frame) and makes them the hints; otherwise the hints are cleared.
  void observe_zoomed(const Frame& zoomed);
  /// The hints from the last zoomed frame observed: each measured bound with its time
  /// (EdgeHint::time_s, the zoomed frame's mid-time) and rate: its outward change since the
  /// zoomed frame before, over the time between them, when that one measured a bound on the
  /// same side (top or bottom) within one map row of it (the nearest; on the same rows or, where
  /// the edge crossed a row, on others); negative when it moved inwards by at least
  /// RefineConfig::inward_min_rows, else 0 for an inward move; 0 when nothing was measured.
  const std::vector<EdgeHint>& hints() const noexcept { return hints_; }
  /// The reaches of the last uniform frame observed (PlanContext::reach_hints): for each run
  /// end whose next row beyond still sees the object, the outer cell boundary of the last row
  /// on from there that sees it (same test as the zoomed lines, on the uniform rows). They are
  /// for the plan made from that same frame, so observe_uniform comes before that plan.
  const std::vector<EdgeHint>& reaches() const noexcept { return reaches_; }

 private:
  struct End {
    double inner_row_rad = 0.0, outer_row_rad = 0.0;
    bool top = true;
    int first_col = 0, last_col = 0;  ///< the search window
    float range_m = 0.0f;             ///< the object's range at the end row (median)
    int need = 1;                     ///< samples a line needs to see the object
    /// The uniform frame saw the object up to this row (the end row, or a walked reach's last
    /// row): a first line off it there or inside makes no hint.
    double seen_row_rad = 0.0;
    double limit_rad = 0.0;  ///< the walk goes no further out than this
  };
  struct Reference {
    std::uint64_t frame = 0;
    int width = 0;
    double row_spacing_rad = 0.0;  ///< mean spacing of the map's rows
    std::vector<End> ends;
  };
  /// Samples of `row` in the end's window within range_tolerance_m of its range.
  int count_object(const Frame& frame, int row, const End& end) const;
  void publish();  ///< hints_ from measured_ and previous_

  RefineConfig config_;
  double threshold_;
  std::deque<Reference> references_;  ///< the last few uniform frames, oldest first

  std::vector<EdgeHint> measured_, previous_;  ///< bounds from the last two zoomed frames
  std::vector<EdgeHint> hints_;
  std::vector<EdgeHint> reaches_;  ///< of the last uniform frame
};

}  // namespace fovea::planner
