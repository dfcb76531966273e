#pragma once
// Planners (paper Section 4.1): a saliency map in, a mirror plan for the next zoomed frame out.
// Chosen by name. Every plan a planner returns passes check_plan() for the geometry it was
// given, and no two of its lines are closer than the scanner's optical resolution (lines
// closer than the beam add no detail).

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "fovea/core/mirror_plan.hpp"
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
///  4. the band is the winning rows' span (each row covers half the distance to its neighbours
///     above and below), trimmed at both ends to the first and last rows whose UNSMOOTHED
///     maximum reaches the threshold (trim_to_raw: smoothing decides which region wins, but it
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
  bool trim_to_raw = true;            ///< step 4's trim (false: the smoothed run's span)
  double outside_share = 0.0;         ///< share of lines spread evenly outside the band, [0, 0.9]
  void validate() const;              ///< throws ConfigError("planner.wta.<field>", ...)
};

struct PlannerConfig {
  std::string algorithm = "wta";  ///< one of planner_algorithms()
  WtaConfig wta;
  /// Throws ConfigError("planner.algorithm", ...) for an unknown name, else wta.validate().
  void validate() const;
};

struct PlanResult {
  MirrorPlan plan;                         ///< kind zoomed (uniform when nothing is salient)
  bool salient = false;                    ///< a region of interest was found
  std::vector<ElevationInterval> regions;  ///< the chosen region(s) of interest
  std::vector<float> row_score;            ///< filtered per-row saliency, one per map row
  /// Line density: lines per degree at each map row's elevation (what Figure 4 draws in yellow).
  std::vector<float> density_per_deg;
  double compute_ms = 0.0;  ///< wall time of plan(), steady_clock, milliseconds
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
  /// map.frame. Pure function of its inputs for the built-in planners (they keep scratch
  /// buffers between calls, so one instance must not be used from two threads at once).
  /// Preconditions of the "every plan passes check_plan" promise: max_line_step_deg is 0 or at
  /// least the uniform spacing V / N (otherwise the uniform plan itself breaks it), and not
  /// below the optical resolution.
  virtual PlanResult plan(const SaliencyMap& map, const ScanGeometry& geometry,
                          std::uint64_t sequence) = 0;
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
/// its lines is widened about its centre, within [-half_fov, half_fov]). Returns elevations top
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
                                 double min_spacing_rad, double half_fov_rad);

}  // namespace fovea::planner
