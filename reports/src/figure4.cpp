// Figure 4: what the loop does with one uniform frame (paper Section 6.1).

#include <algorithm>
#include <cmath>

#include <opencv2/imgcodecs.hpp>

#include "fovea/reports/reports.hpp"
#include "fovea/viz/render.hpp"

namespace fovea::reports {
namespace {

constexpr int kColFactor = 2;

// A frame image as scanned (aspect-corrected for a uniform frame, magnified ROI for a zoomed
// one), with the ground-truth outline when the frame has truth.
cv::Mat3b frame_panel(const cv::Mat3b& image, const Frame& frame, const ScanGeometry& g) {
  cv::Mat3b view = viz::as_scanned(image, g.fov_h_rad(), g.fov_v_rad(), kColFactor);
  if (frame.has_truth()) viz::draw_truth_outline(view, frame.truth);
  return view;
}

cv::Mat3b read_plot(const std::filesystem::path& png) {
  cv::Mat3b plot = cv::imread(png.string(), cv::IMREAD_COLOR);
  if (plot.empty()) throw FigureError("gnuplot wrote no readable image " + png.string());
  return plot;
}

std::filesystem::path with_suffix(const std::filesystem::path& png, const std::string& suffix) {
  std::filesystem::path p = png;
  p.replace_filename(png.stem().string() + suffix);
  return p;
}

}  // namespace

void write_figure4(const std::filesystem::path& png, const Figure4Input& in,
                   const ScanGeometry& g, const std::string& title) {
  const auto uniform_plot = with_suffix(png, "_plan_uniform.png");
  const auto zoomed_plot = with_suffix(png, "_plan_zoomed.png");
  write_plan_plot(uniform_plot, in.uniform.plan, g, "(1) uniform mirror plan");
  write_plan_plot(zoomed_plot, in.zoomed.plan, g, "(4) zoomed mirror plan");

  const Frame& u = in.uniform;
  const Frame& z = in.zoomed;
  const cv::Mat3b u_int = frame_panel(viz::colorize_intensity(u.intensity, u.valid), u, g);
  const cv::Mat3b u_rng =
      frame_panel(viz::colorize_range(u.range_m, u.valid, in.max_range_m), u, g);

  // Saliency with the ground truth (green, when the frame has truth), the chosen region (cyan)
  // and the line density (yellow profile on the right), as in Figure 4 (3).
  cv::Mat3b sal = frame_panel(viz::colorize_saliency(in.saliency.saliency), u, g);
  const int row_factor = sal.rows / std::max(1, u.height());
  for (const auto& region : in.regions) {
    const cv::Range rows = viz::rows_in_interval(u.row_elevation_rad, region);
    if (!rows.empty()) {
      viz::draw_band(sal, cv::Range(rows.start * row_factor, rows.end * row_factor));
    }
  }
  std::vector<double> density(in.density_per_deg.begin(), in.density_per_deg.end());
  if (!density.empty()) sal = viz::with_profile(sal, density, 80);

  const cv::Mat3b z_int = frame_panel(viz::colorize_intensity(z.intensity, z.valid), z, g);
  const cv::Mat3b z_rng =
      frame_panel(viz::colorize_range(z.range_m, z.valid, in.max_range_m), z, g);
  // The in-field view is laid out about the field's centre (an off-centre field included).
  std::vector<double> z_rows_rel = z.row_elevation_rad;
  for (double& e : z_rows_rel) e -= g.el_center_rad();
  cv::Mat3b z_field = viz::upscale(
      viz::in_field(viz::colorize_range(z.range_m, z.valid, in.max_range_m), z_rows_rel,
                    g.fov_v_rad(), u_rng.rows),
      kColFactor, 1);
  // Output rows further than half a uniform spacing from every scanned line were not scanned:
  // show them blank rather than repeating the nearest line across the gap.
  const std::vector<double> field_el = viz::field_row_elevations(g.fov_v_rad(), z_field.rows);
  for (int r = 0; r < z_field.rows; ++r) {
    double nearest = g.fov_v_rad();
    for (double e : z_rows_rel) nearest = std::min(nearest, std::abs(e - field_el[r]));
    if (nearest > 0.5 * g.uniform_spacing_rad()) z_field.row(r).setTo(viz::kBackground);
  }

  const cv::Mat3b top = viz::hconcat_padded(
      {viz::label(read_plot(uniform_plot), "(1) uniform plan"),
       viz::label(u_int, "(2) uniform intensity, frame " + std::to_string(u.number)),
       viz::label(u_rng, "(2) uniform range")});
  // The title names only what the panel draws: no truth outline on an unlabelled frame.
  const std::string sal_title = std::string("(3) saliency, ") +
                                (u.has_truth() ? "truth (green), " : "") +
                                "region (cyan), line density (yellow)";
  const cv::Mat3b middle = viz::hconcat_padded({viz::label(sal, sal_title)});
  const cv::Mat3b bottom = viz::hconcat_padded(
      {viz::label(read_plot(zoomed_plot), "(4) zoomed plan"),
       viz::label(z_int, "(5) zoomed intensity as scanned, frame " + std::to_string(z.number)),
       viz::label(z_rng, "(5) zoomed range as scanned"),
       viz::label(z_field, "zoomed range at true elevations")});
  const cv::Mat3b figure = viz::label(viz::vconcat_padded({top, middle, bottom}, 8), title);
  if (!cv::imwrite(png.string(), figure)) throw FigureError("cannot write " + png.string());
}

}  // namespace fovea::reports
