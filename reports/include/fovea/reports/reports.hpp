#pragma once
// Tables, JSON and figures from evaluations (the paper's Table 2, Figures 4 and 5).
// Figures are drawn by gnuplot (a Debian package, run as a child process with no shell);
// images are rendered with fovea::viz and written with OpenCV.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fovea/core/frame.hpp"
#include "fovea/core/saliency.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/eval/evaluation.hpp"

namespace fovea::reports {

using eval::RunScores;
using eval::SourceEvaluation;


/// The paper's Table 2 as Markdown: one row per source, object and background saliency
/// (mean (sd)), achieved increase (mean (sd)), maximum (mean), % of potential with and without
/// heuristics, plus IoU and guaranteed increase with heuristics.
std::string table2_markdown(const std::vector<SourceEvaluation>& sources);

/// What every source shows without labels (with heuristics, and the salient share and plan
/// share without): salient share of valid pixels, share of plans salient, band extent, lines
/// per degree on the band, line-density gain, plan fallbacks.
std::string unlabelled_markdown(const std::vector<SourceEvaluation>& sources);

/// Object recall of the with-heuristics runs by direction along the line of sight (range rate
/// from the sensor, and the object's own motion), mean over object-frame pairs with their
/// count; "-" where no pair is in a class (and for sources without per-object truth).
std::string direction_markdown(const std::vector<SourceEvaluation>& sources);

/// Per-stage times (median / p99 / max, ms) of the with-heuristics runs, against the paper's
/// Table 3 budgets.
std::string timing_markdown(const std::vector<SourceEvaluation>& sources);

/// The `fovea eval` JSON for one source (keys documented in docs/evaluation.md).
nlohmann::json to_json(const SourceEvaluation& source);

/// Thrown when gnuplot is missing or fails; what() says which figure.
class FigureError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Figure 5: per zoomed frame, maximum possible (red) and achieved (green) frame-rate increase.
/// Without scored zoomed frames (a source without labels): the planned line-density gain and
/// the band extent per salient plan; with neither, an empty plot saying so.
void write_figure5(const std::filesystem::path& png, const RunScores& run,
                   const std::string& title);

/// A mirror plan drawn as in Figure 4 (1) and (4): line elevation (deg) against time (ms).
void write_plan_plot(const std::filesystem::path& png, const MirrorPlan& plan,
                     const ScanGeometry& geometry, const std::string& title);

/// Everything Figure 4 shows for one uniform frame and the zoomed frame its plan steered.
struct Figure4Input {
  Frame uniform;
  SaliencyMap saliency;
  std::vector<float> density_per_deg;        ///< planner's line density per saliency row
  std::vector<ElevationInterval> regions;    ///< chosen region(s) of interest
  Frame zoomed;
  double max_range_m = 10.0;
};

/// Figure 4 as one PNG: (1) uniform plan, (2) uniform intensity and range, (3) saliency with
/// ground-truth outline (green, frames with truth only; the panel's title says which) and line
/// density (yellow), (4) zoomed plan, (5) zoomed
/// intensity and range as scanned (region of interest magnified). Intermediate plot PNGs are
/// written next to it (suffixes _plan_uniform.png, _plan_zoomed.png).
void write_figure4(const std::filesystem::path& png, const Figure4Input& input,
                   const ScanGeometry& geometry, const std::string& title);

/// Runs gnuplot on a script file (no shell). Throws FigureError.
void run_gnuplot(const std::filesystem::path& script);

}  // namespace fovea::reports
