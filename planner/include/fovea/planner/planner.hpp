#pragma once
// Planners (paper Section 4.1): a saliency map in, a mirror plan for the next zoomed frame out.
// Chosen by name. Every plan a planner returns passes check_plan() for the geometry it was
// given, and no two of its lines are closer than the scanner's optical resolution (lines
// closer than the beam add no detail).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fovea/core/mirror_plan.hpp"
#include "fovea/core/param_table.hpp"
#include "fovea/core/saliency.hpp"
#include "fovea/core/scan_geometry.hpp"

namespace fovea::planner {

/// Winner-takes-all (the paper's planner). Per-row maximum saliency, smoothed and thresholded;
/// the vertical connected region with the highest total saliency wins; the lines are spread
/// over it, widened by a margin.
///
/// Steps (planner/src/wta_planner.cpp follows them):
///  1. per row, the maximum saliency (NaN and values below 0 count as 0, above 1 as 1);
///  2. smoothed along the rows by a Gaussian of row_filter_sigma_deg, converted to rows by the
///     map's mean row spacing (reflecting border: the edge of the field is not taken as
///     "not salient");
///  3. rows scoring >= threshold are salient; each vertical run of salient rows is a candidate
///     and the one with the largest sum of smoothed scores wins (ties: the topmost);
///     with merge_runs (fovea's addition, off in the paper's planner), the winner and its
///     neighbouring runs may then be served by one band: among the spans over consecutive runs
///     that include the winner, the one with the most salient mass per degree wins, each span
///     taken as steps 4-5 will lay it out (its cells grown by the margin, widened about its
///     centre to what its lines need at the optical resolution) and its mass the sum over the
///     rows it covers of each row's unsmoothed maximum (rows below the threshold count 0). A
///     winner that fills its own band is never merged (a gap adds degrees without mass); one
///     too short for its lines is, when a neighbour close enough fills the degrees the
///     widening would spend on nothing;
///  4. the band is the winning rows' span (each row covers half the distance to its neighbours
///     above and below), trimmed at both ends to the first and last rows whose UNSMOOTHED
///     maximum reaches the threshold (smoothing decides which region wins, but it
///     spreads the score onto neighbouring rows the object does not reach), then grown by
///     margin_deg at both ends and clipped to the field;
///  5. round((1 - outside_share) N) lines go uniformly into the band, the rest uniformly into
///     the field above and below it (split in proportion to the two lengths), each group at the
///     centres of equal cells. Optical resolution: as spread_lines (the band is widened about
///     its centre until its lines are that far apart). With max_line_step_deg = s > 0, an
///     outside group of length L that has lines gets at least ceil(L / s) of them, taken from
///     the band (the fewest that keep every step <= s); if the band would then be left too few
///     lines for s itself, all N lines go into the band instead.
///     PlanResult::regions holds the band as the lines were finally spread over it (after any
///     widening for the optical resolution).
/// Nothing salient (or an empty map): the uniform plan, kind uniform, salient false.
///
/// Why outside_share defaults to 0: the paper alternates a full uniform frame with every zoomed
/// one (Figure 3), so the whole field is already scanned every second frame (every 80 ms at
/// 25 Hz), and every zoomed line spent outside the region of interest lowers the achieved share
/// of the potential frame-rate increase (Table 2, docs/evaluation.md). Set outside_share > 0 to
/// keep the paper's "the full field-of-view is kept" within the zoomed frame itself.
struct WtaConfig {
  double row_filter_sigma_deg = 0.8;  ///< Gaussian smoothing of the per-row maximum, degrees of
                                      ///< elevation, [0, 10]; 0 = no smoothing
  double threshold = 0.3;             ///< per-row score below this is not salient, (0, 1]
  /// Band grown by this much at each end, degrees, [0, 30]. Default: about half the uniform
  /// line spacing (0.78 deg / 2), so that an object edge anywhere between the last salient row
  /// and the first non-salient one is still covered.
  double margin_deg = 0.4;
  double outside_share = 0.0;  ///< share of lines spread evenly outside the band, [0, 0.9]
  /// Step 3: one band over the winner and neighbouring runs when it holds more salient mass
  /// per degree (off: the paper's winner alone; the default method turns it on).
  bool merge_runs = false;
  /// The parameters: names, ranges and meanings (validate(), --set and the docs list).
  static ParamTable<WtaConfig> params();
  void validate() const;  ///< throws ConfigError("planner.wta.<field>", ...)
};

/// Multi-region planner ("multi", fovea's addition beyond the paper). Steps 1-4 of the
/// winner-takes-all planner (WtaConfig: smoothing, threshold, trim, margin) find every salient
/// run instead of the winner; then:
///  5. the runs are ordered by their total smoothed score (saliency times size); at most
///     max_regions are kept, and a run whose total is below min_weight_share of the strongest
///     one is dropped (noise);
///  6. round(min_outside_share N) lines (at least wta.outside_share's, whichever is larger) are
///     spread over the rest of the field in proportion to the lengths of its gaps, so that a new
///     object anywhere is still seen by the zoomed frame; the other lines go to the regions in
///     proportion to each region's total score, so regions of equal saliency get equal line
///     density;
///  7. optical resolution: each group is widened until its lines are that far apart, a region
///     first along its reach and from an end no edge hint placed (PlanContext), as the
///     winner-takes-all band, then about its centre (overlapping groups merged; as
///     spread_lines). Step limit max_line_step_deg = s > 0: a gap of length L between two
///     regions, or a gap at the field's end that has lines, gets at least ceil(L / s) lines,
///     taken from the regions; if that is impossible or the plan still breaks a mirror check,
///     all N lines are spread evenly over the span from the top region's top to the bottom
///     region's bottom (valid whenever the uniform plan is).
/// PlanResult::regions lists every region as its lines were finally spread (top first).
struct MultiConfig {
  int max_regions = 4;             ///< regions served at most, [1, 16]
  double min_weight_share = 0.15;  ///< runs weaker than this share of the strongest dropped, [0, 1]
  double min_outside_share = 0.05; ///< share of lines kept outside the regions, [0, 0.9]
  /// The parameters: names, ranges and meanings (validate(), --set and the docs list).
  static ParamTable<MultiConfig> params();
  void validate() const;  ///< throws ConfigError("planner.multi.<field>", ...)
};

/// Prediction (fovea's addition): a wrapper around the chosen planner ("wta" or "multi") that
/// tracks each region of interest over uniform frames and moves it to where the object will be
/// when the target zoomed frame is scanned (PlanContext::target_time_s).
///  1. the base planner plans the map; each region it returns, shrunk by wta.margin_deg at both
///     ends, is a measurement of an object's vertical centre c and extent e (radians);
///  2. tracks: one constant-velocity Kalman filter per region for c and one for e (state value
///     and rate; white-acceleration process noise accel_sigma_deg_s2; measurement noise
///     measurement_sigma_deg). A measurement updates the track whose predicted band, grown by
///     gate_deg, overlaps it (nearest centre first); one without a track starts a new track at
///     rate 0 with rate sigma initial_rate_sigma_deg_s; a track without a measurement for
///     more than max_coast maps is dropped;
///  3. each updated track is predicted to the target time dt = target_time_s - map_time_s: the
///     band c' +- e'/2, grown at both ends by widen_sigmas * sqrt(growth of var c + var e / 4
///     from the map's time to the target time), at most max_widen_deg (the growth only: the
///     planner's margin already covers the measurement's own row quantisation);
///  4. the map is rewritten: rows inside a predicted band take the saliency of the region's row
///     they came from (mapped back through the band's shift and scale; at least
///     min(1, wta.threshold / 0.6), so that the smoothed edge rows stay salient), rows inside a
///     measured region but outside every predicted band become 0, the rest keep their values;
///     the base planner plans the rewritten map (so margins, outside lines, optical resolution
///     and the step limit are handled exactly as without prediction).
/// Without a target time (the three-argument plan()), the target is the paper's: the zoomed
/// frame map.frame + 3 (pipeline depth 1), times from the geometry's frame timing (the frame's
/// mid-time). Not thread-safe (the tracks are state); a new map older than the last one resets
/// the tracks.
struct PredictConfig {
  bool enabled = false;                  ///< wrap the planner in the predictor
  double accel_sigma_deg_s2 = 10.0;      ///< process noise, degrees / s^2, (0, 1e4]
  double measurement_sigma_deg = 0.35;   ///< row quantisation and edge noise, degrees, (0, 10]
  double initial_rate_sigma_deg_s = 10.0;  ///< a new track's rate uncertainty, deg / s, [0, 1e3]
  double widen_sigmas = 1.0;             ///< band grown by this many sigmas, [0, 5]
  double max_widen_deg = 2.0;            ///< at most this much at each end, degrees, [0, 30]
  double gate_deg = 4.0;                 ///< association distance, degrees, [0, 90]
  int max_coast = 1;                     ///< maps a track survives unmeasured, [0, 10]
  /// The parameters: names, ranges and meanings (validate(), --set and the docs list).
  static ParamTable<PredictConfig> params();
  void validate() const;  ///< throws ConfigError("planner.predict.<field>", ...)
};

struct PlannerConfig {
  std::string algorithm = "wta";  ///< one of planner_algorithms()
  WtaConfig wta;
  MultiConfig multi;      ///< used by "multi"
  PredictConfig predict;  ///< predict.enabled wraps the planner in the predictor
  /// Throws ConfigError("planner.algorithm", ...) for an unknown name, else the sections'
  /// validate().
  void validate() const;
};

/// An object edge located more finely than the map's rows (fovea's zoom refinement,
/// fovea/planner/edge_refiner.hpp): the edge lay between the map rows at inner_row_rad (the
/// last salient row) and outer_row_rad (its neighbour beyond the edge), and the band should end
/// at bound_rad, which covers it. A top edge has outer_row_rad > inner_row_rad, a bottom edge
/// outer_row_rad < inner_row_rad.
struct EdgeHint {
  double inner_row_rad = 0.0;
  double outer_row_rad = 0.0;
  double bound_rad = 0.0;
  /// When bound_rad was measured (sensor clock, seconds: the zoomed frame's mid-time) and how
  /// fast the edge moves outwards (radians per second; negative when it moves inwards, 0 when
  /// it does not or nobody knows). A plan for a later time (PlanContext::target_time_s) takes
  /// the bound rate_rad_s x (target - time_s) further out (further in for a negative rate).
  /// Reaches (PlanContext::reach_hints) ignore both.
  double time_s = 0.0;
  double rate_rad_s = 0.0;
  /// A top edge (outer_row_rad > inner_row_rad), else a bottom edge.
  bool top() const noexcept { return outer_row_rad > inner_row_rad; }
};

/// When the plan will be used (the loop knows both). Times on the sensor's clock, seconds
/// (ScanGeometry's frame timing). Empty fields: derived as PredictConfig says.
struct PlanContext {
  std::optional<double> map_time_s;     ///< when the uniform frame of the map was scanned (mid)
  std::optional<double> target_time_s;  ///< when the target zoomed frame will be scanned (mid)
  /// "wta" and "multi" (also behind the predictor): a band end takes a hint's bound, moved on
  /// to target_time_s by its rate (EdgeHint), instead of the end row's cell boundary plus
  /// wta.margin_deg (the default end), never beyond that default end:
  ///  - a hint for the same rows (its inner row the end row, its outer row the next map row
  ///    beyond it) ends the band at its bound, never inside the end row's own elevation;
  ///  - otherwise, a hint for the same side (top or bottom) measured on other rows, as when the
  ///    edge has since crossed a row, whose bound lies between the end row and the default end
  ///    (the map agrees: the edge is beyond the end row); the outermost such bound.
  /// Other hints are ignored. When a band is too short for its lines at the optical resolution
  /// and one end was placed by a hint, that end stays and the other end takes the widening
  /// (after any reach; "multi": up to the room its neighbours and the gaps' lines leave).
  std::vector<EdgeHint> edge_hints;
  /// "wta" and "multi" (also behind the predictor): where the object goes on beyond a band end
  /// without being salient (EdgeRefiner::reaches(): the map rows beyond the end row that still
  /// see the object's range, e.g. a manipulator's turret under its moving arm), matched to the
  /// band's ends as edge_hints are; bound_rad is as far as the object reaches. A band too short
  /// for its lines at the optical resolution grows towards these first, at most to bound_rad,
  /// and only the rest about its centre. They never move an end of a band that is long enough.
  std::vector<EdgeHint> reach_hints;
};

/// Mid-time of sensor frame `frame` (its lines' middle): frame start + flyback + N lines / 2.
double frame_mid_time_s(const ScanGeometry& geometry, std::uint64_t frame);

struct PlanResult {
  MirrorPlan plan;                         ///< kind zoomed (uniform when nothing is salient)
  bool salient = false;                    ///< a region of interest was found
  std::vector<ElevationInterval> regions;  ///< the chosen region(s) of interest
  std::vector<float> row_score;            ///< filtered per-row saliency, one per map row
  /// Line density: lines per degree at each map row's elevation (what Figure 4 draws in yellow).
  std::vector<float> density_per_deg;
  double compute_ms = 0.0;  ///< wall time of plan(), steady_clock, milliseconds
  int refined_ends = 0;     ///< band ends placed by an edge hint (PlanContext::edge_hints)
  /// Empty when the map was usable. Otherwise why it was not (row count differing from
  /// row_elevation_rad, elevations not finite or not strictly decreasing); the plan is then the
  /// uniform one, salient false, row_score and density_per_deg empty. plan() never throws.
  std::string error;
};

class Planner {
 public:
  virtual ~Planner() = default;
  virtual std::string_view name() const = 0;
  /// Plans the zoomed frame for `map`. plan.sequence = sequence, plan.source_uniform_frame =
  /// map.frame. Pure function of its inputs for "wta" and "multi" (the predictor keeps tracks
  /// over the maps it is given, see PredictConfig; all of them keep scratch
  /// buffers between calls, so one instance must not be used from two threads at once).
  /// Preconditions of the "every plan passes check_plan" promise: max_line_step_deg is 0 or at
  /// least the uniform spacing V / N (otherwise the uniform plan itself breaks it), and not
  /// below the optical resolution.
  virtual PlanResult plan(const SaliencyMap& map, const ScanGeometry& geometry,
                          std::uint64_t sequence) = 0;
  /// As plan(map, geometry, sequence), told when the plan will be scanned. Planners that do
  /// not predict ignore the context (this default).
  virtual PlanResult plan(const SaliencyMap& map, const ScanGeometry& geometry,
                          std::uint64_t sequence, const PlanContext& context) {
    (void)context;
    return plan(map, geometry, sequence);
  }
  /// As plan(map, geometry, sequence, context), into `out`, whose vectors' capacity is reused:
  /// a caller that keeps one PlanResult for the loop's lifetime gets plans without heap
  /// allocation in steady state ("wta" and "multi" without prediction: tests/planner's
  /// allocation test). Every field of `out` is overwritten. This default calls plan().
  virtual void plan_into(const SaliencyMap& map, const ScanGeometry& geometry,
                         std::uint64_t sequence, const PlanContext& context, PlanResult& out) {
    out = plan(map, geometry, sequence, context);
  }
};

struct PlannerAlgorithmInfo {
  std::string name;
  std::string description;
};
std::vector<PlannerAlgorithmInfo> planner_algorithms();

/// Throws ConfigError("planner.algorithm", ...) listing the valid names when unknown.
std::unique_ptr<Planner> make_planner(const PlannerConfig& config);

/// Spreads `lines` over the disjoint intervals (top first) so that the density is uniform inside
/// them, keeping every pair of lines at least `min_spacing_rad` apart (an interval too short for
/// its lines is widened about its centre, within `field`). Returns elevations top
/// first. Shared by planners.
/// Details: intervals are clipped to the field and merged first (non-finite ones dropped, an
/// inverted one taken as the span between its ends); the lines are split between intervals in
/// proportion to their lengths (largest remainder, ties to the upper interval; equally when all
/// have zero length; over the whole field when no interval is left); each interval's k lines
/// sit at the centres of k equal cells. An interval widened into a neighbour is merged with it
/// (their lines pooled) and the check repeated. When lines * min_spacing exceeds the field, the
/// spacing is the field / lines instead. Returns an empty vector for lines <= 0 or a
/// non-positive field. Does not throw (other than std::bad_alloc).
std::vector<double> spread_lines(const std::vector<ElevationInterval>& intervals, int lines,
                                 double min_spacing_rad, const ElevationInterval& field);
/// spread_lines in the centred field +-half_fov_rad.
std::vector<double> spread_lines(const std::vector<ElevationInterval>& intervals, int lines,
                                 double min_spacing_rad, double half_fov_rad);

}  // namespace fovea::planner
