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
struct WtaConfig {
  double row_filter_sigma_deg = 0.8;  ///< Gaussian smoothing of the per-row maximum, degrees
  double threshold = 0.3;             ///< per-row score below this is not salient, (0, 1]
  double margin_deg = 1.5;            ///< band grown by this much at each end, degrees
  double outside_share = 0.0;         ///< share of lines spread evenly outside the band, [0, 0.9]
  void validate() const;              ///< throws ConfigError("planner.wta.<field>", ...)
};

struct PlannerConfig {
  std::string algorithm = "wta";  ///< one of planner_algorithms()
  WtaConfig wta;
  void validate() const;
};

struct PlanResult {
  MirrorPlan plan;                          ///< kind zoomed (uniform when nothing is salient)
  bool salient = false;                     ///< a region of interest was found
  std::vector<ElevationInterval> regions;   ///< the chosen region(s) of interest
  std::vector<float> row_score;             ///< filtered per-row saliency, one per map row
  /// Line density: lines per degree at each map row's elevation (what Figure 4 draws in yellow).
  std::vector<float> density_per_deg;
  double compute_ms = 0.0;
};

class Planner {
 public:
  virtual ~Planner() = default;
  virtual std::string_view name() const = 0;
  /// Plans the zoomed frame for `map`. plan.sequence = sequence, plan.source_uniform_frame =
  /// map.frame. Pure function of its inputs for the built-in planners.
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
std::vector<double> spread_lines(const std::vector<ElevationInterval>& intervals, int lines,
                                 double min_spacing_rad, double half_fov_rad);

}  // namespace fovea::planner
