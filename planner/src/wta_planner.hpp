#pragma once
// Winner-takes-all planner (paper Section 4.1). Private: created by make_planner("wta").

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fovea/planner/planner.hpp"
#include "line_layout.hpp"

namespace fovea::planner::detail {

/// See WtaConfig for the steps; with a MultiConfig, the multi-region planner (MultiConfig's
/// steps replace step 5). Keeps its scratch buffers between calls (no allocation in them once
/// sized); not thread-safe per instance.
class WtaPlanner final : public Planner {
 public:
  explicit WtaPlanner(const WtaConfig& config,
                      std::optional<MultiConfig> multi = std::nullopt);  // validates
  std::string_view name() const override { return multi_ ? "multi" : "wta"; }
  using Planner::plan;
  PlanResult plan(const SaliencyMap& map, const ScanGeometry& geometry,
                  std::uint64_t sequence) override;
  PlanResult plan(const SaliencyMap& map, const ScanGeometry& geometry, std::uint64_t sequence,
                  const PlanContext& context) override;
  void plan_into(const SaliencyMap& map, const ScanGeometry& geometry, std::uint64_t sequence,
                 const PlanContext& context, PlanResult& out) override;

 private:
  struct Run {
    int first = 0, last = 0;
    double total = 0.0;  ///< sum of the smoothed row scores
  };

  void row_bounds(const std::vector<double>& elevation_rad, double fov_v_rad);
  void row_maxima(const cv::Mat1f& saliency);
  void smooth_rows(double sigma_rows);
  /// Step 3: the index in runs_ (scratch, filled here: every run, top first) of the run with
  /// the largest total, the upper one on ties; nullopt without a run.
  std::optional<std::size_t> winning_run();
  /// Step 5's lines in one band: (1 - outside_share) N, at least one, and the extent they need
  /// at the optical resolution (the lines' spacing, at most the uniform V / N), at most V.
  struct BandNeed {
    int lines = 0;
    double min_spacing_rad = 0.0;
    double extent_rad = 0.0;
  };
  BandNeed band_need(const ScanGeometry& geometry) const;
  /// Step 3's merge (WtaConfig::merge_runs): the span over consecutive runs of runs_ that
  /// includes runs_[winner] with the most salient mass per degree of its band, trimmed.
  Run merged_run(std::size_t winner, const ElevationInterval& field, double margin,
                 double needed_rad) const;
  /// Sum over the rows' cells of their overlap with [bottom, top] times the row's unsmoothed
  /// maximum (0 below the threshold), radians.
  double salient_mass(double top_rad, double bottom_rad) const;
  void all_runs(std::vector<Run>& runs) const;
  void trim_to_raw(Run& run) const;
  /// Which ends of a band an edge hint placed.
  struct HintedEnds {
    bool top = false, bottom = false;
  };
  void lay_out_multi(const std::vector<ElevationInterval>& bands,
                     const std::vector<ElevationInterval>& reaches,
                     const std::vector<HintedEnds>& hinted, const std::vector<double>& weights,
                     const ScanGeometry& geometry, PlanResult& result);
  /// Grows `band` towards `needed_rad`: along the object first (up to `reach`), then, when an
  /// edge hint placed one end only, from the other end; never beyond `limit`. What is still
  /// missing is left to fit_segments (about the centre).
  static void grow_band(ElevationInterval& band, double needed_rad, const ElevationInterval& reach,
                        HintedEnds hinted, const ElevationInterval& limit);
  /// Step 4's band of a run, its ends placed by the edge hints (PlanContext::edge_hints, moved
  /// on to target_time_s) where they match; `refined` counts the ends a hint placed, `hinted`
  /// says which.
  ElevationInterval band_of(const Run& run, const std::vector<double>& el, double margin,
                            const ElevationInterval& field, const std::vector<EdgeHint>& hints,
                            std::optional<double> target_time_s, int& refined,
                            HintedEnds& hinted) const;
  /// How far a run's ends may grow along the object when the band is widened
  /// (PlanContext::reach_hints): each end's hint bound, or the band's own end without one.
  ElevationInterval reach_of(const Run& run, const std::vector<double>& el,
                             const ElevationInterval& band,
                             const std::vector<EdgeHint>& reaches) const;
  void lay_out_lines(ElevationInterval band, const ElevationInterval& reach, HintedEnds hinted,
                     const ScanGeometry& geometry, PlanResult& result);
  void line_density(PlanResult& result) const;

  WtaConfig config_;
  std::optional<MultiConfig> multi_;
  std::vector<Run> runs_;
  std::vector<ElevationInterval> bands_;       ///< multi: the kept runs' bands (scratch)
  std::vector<ElevationInterval> band_reach_;  ///< multi: their reaches (scratch)
  std::vector<HintedEnds> band_hinted_;        ///< multi: their hinted ends (scratch)
  std::vector<double> weights_;                ///< multi: their totals (scratch)
  // lay_out_multi's scratch: merged bands, reaches, hinted ends and weights, gap lengths, lines
  // per gap and band.
  std::vector<ElevationInterval> merged_bands_, merged_reaches_;
  std::vector<HintedEnds> merged_hinted_;
  std::vector<double> merged_weights_, gap_length_;
  std::vector<int> gap_lines_, band_lines_;
  // Scratch, one entry per map row unless noted.
  std::vector<double> bound_rad_;  // rows + 1 cell boundaries: row i covers [b[i+1], b[i]]
  std::vector<double> row_max_, score_;
  std::vector<double> padded_;       // rows + 2 radius, reflected border
  std::vector<double> kernel_;       // Gaussian taps, 2 radius + 1
  double kernel_sigma_rows_ = -1.0;  // sigma kernel_ was made for
  std::vector<Segment> segments_;
};

}  // namespace fovea::planner::detail
