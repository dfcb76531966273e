#pragma once
// Pictures of frames for people (paper Figure 4): colour images of range, intensity and
// saliency, overlays (ground-truth outline, region-of-interest band, the 1-D sampling-density
// profile), the two views of a zoomed frame, and panel layout.
//
// Pure: cv::Mat in, cv::Mat out; nothing is read or written to files (apps use cv::imwrite).
// Image orientation everywhere: row 0 at the top (the first scanned line, highest elevation),
// column 0 on the left (largest azimuth), as in fovea::Frame. Colour images are CV_8UC3 BGR.
//
// The views of a frame whose rows are unevenly spaced in elevation (a zoomed frame):
//   as_scanned  rows stacked as scanned, each drawn as tall as a uniform line, so the region of
//               interest, sampled by more lines, appears magnified (Figure 4's zoomed image);
//   in_field    rows placed at their true elevation (each output row shows the scanned row
//               nearest in elevation), so the frame has the field's true geometry and the dense
//               band shows as finer detail.
// Both views work on any image type (colour images, masks), so an image and its truth mask
// transformed by the same view stay aligned and overlays can be drawn after the view.
//
// Default frame: 450 columns x 80 rows over 90 x 62.5 deg, a pixel 0.2 deg wide and 0.78 deg
// high: as_scanned(image, fov_h, fov_v, 2) gives 900 x 640 (rows stretched 8x, columns 2x);
// upscale(in_field(image, elevations, fov_v, 640), 2, 1) gives the in-field view at the same
// size.
//
// Errors: bad arguments (mismatched sizes, wrong types, non-positive factors or ranges) throw
// std::invalid_argument naming the function and the argument. Thread-safe (no shared state).

#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "fovea/core/saliency.hpp"

namespace fovea::viz {

/// BGR colours of the Figure 4 overlays.
inline const cv::Scalar kTruthColour{0, 255, 0};      ///< ground-truth outline: green
inline const cv::Scalar kProfileColour{0, 255, 255};  ///< density/score profile: yellow
inline const cv::Scalar kBandColour{255, 255, 0};     ///< region-of-interest band: cyan
inline const cv::Scalar kBackground{32, 32, 32};      ///< padding and caption bars: dark grey

// ---- Colour images (output has the input's size) -------------------------------------------

/// Maps `values` linearly from [lo, hi] to the colormap's ends (values outside are clamped);
/// pixels where `valid` is 0 are black. `valid` may be empty (every pixel valid) or the size
/// of `values`. Throws when hi <= lo or the sizes differ.
cv::Mat3b colorize(const cv::Mat1f& values, double lo, double hi, cv::ColormapTypes colormap,
                   const cv::Mat1b& valid = {});

/// Range through TURBO with near = warm (0 m red, max_range_m and beyond dark blue); pixels
/// where `valid` is 0 black (`valid` empty: pixels with range_m > 0 are valid). Throws when
/// max_range_m <= 0 or the sizes differ.
cv::Mat3b colorize_range(const cv::Mat1f& range_m, const cv::Mat1b& valid, double max_range_m);

/// A range colour scale's far end for one image: the 98th percentile of its valid ranges,
/// clamped to [1, max_range_m] (max_range_m when nothing is valid), so that a few far returns
/// do not wash the near scene into one colour. Throws when the sizes differ.
double display_range_m(const cv::Mat1f& range_m, const cv::Mat1b& valid, double max_range_m);

/// Intensity in [0, 1] as grey (1 white); pixels where `valid` is 0 black (`valid` may be empty:
/// every pixel valid).
cv::Mat3b colorize_intensity(const cv::Mat1f& intensity, const cv::Mat1b& valid);

/// Saliency in [0, 1] through INFERNO (0 black, 1 pale yellow).
cv::Mat3b colorize_saliency(const cv::Mat1f& saliency);

/// CDnet mask as grey: 0 black, 255 white, anything else (170 unknown) mid grey.
cv::Mat3b colorize_truth(const cv::Mat1b& truth);

// ---- Overlays -------------------------------------------------------------------------------

/// Draws, in `colour`, the boundary of the moving-object region (truth == 255): the region's own
/// border pixels (cv::findContours), outer borders and holes' borders; pixels inside or outside
/// the region are left alone (thickness 1; thicker lines spread both ways). `truth` has the
/// image's size or the image is an integer multiple of it in each direction (factors may
/// differ; the mask is then upscaled nearest-neighbour first, so the outline is one pixel wide
/// at the image's scale). Throws on other sizes.
void draw_truth_outline(cv::Mat3b& image, const cv::Mat1b& truth,
                        const cv::Scalar& colour = kTruthColour, int thickness = 1);

/// Marks image rows [rows.start, rows.end) as a region of interest: blends `colour` over them
/// with weight `fill_alpha` (in [0, 1]) and draws solid lines on the band's first and last row.
/// The range is clipped to the image; an empty range draws nothing. Other rows are untouched.
void draw_band(cv::Mat3b& image, cv::Range rows, const cv::Scalar& colour = kBandColour,
               double fill_alpha = 0.25);

/// The rows (a contiguous range, possibly empty) whose elevation lies in the closed interval,
/// given each row's elevation, top first and non-increasing (a Frame's row_elevation_rad, or
/// field_row_elevations() for an in-field view).
cv::Range rows_in_interval(std::span<const double> row_elevation_rad,
                           const ElevationInterval& interval);

/// The image with a strip `strip_width` pixels wide appended on the right showing a 1-D
/// profile: for each image row a bar from the strip's left edge whose length is
/// value / max_value of the strip (max_value <= 0: the largest value). The n values are spread
/// evenly over the image rows (image row y shows values[y * n / rows]), so a per-frame-row
/// profile fits the frame at any integer upscale. Negative and non-finite values draw no bar.
/// Throws when `values` is empty or strip_width < 1.
cv::Mat3b with_profile(const cv::Mat3b& image, std::span<const double> values, int strip_width = 64,
                       double max_value = 0.0, const cv::Scalar& colour = kProfileColour);

// ---- Views (any image type; nearest neighbour, never blended) -------------------------------

/// Each pixel repeated col_factor times horizontally and row_factor times vertically.
cv::Mat upscale(const cv::Mat& image, int col_factor, int row_factor);

/// The integer row factor that makes pixels of pitch col_pitch_rad x row_pitch_rad about
/// square after columns are repeated col_factor times: max(1, round(col_factor * row_pitch /
/// col_pitch)). Default frame: 0.2 deg x 0.78 deg, col_factor 2 -> 8.
int aspect_row_factor(double col_pitch_rad, double row_pitch_rad, int col_factor);

/// upscale(image, col_factor, aspect_row_factor(...)): pixels about square.
cv::Mat aspect_correct(const cv::Mat& image, double col_pitch_rad, double row_pitch_rad,
                       int col_factor = 2);

/// Rows stacked as scanned, each as tall as a uniform line (fov_v / rows), columns fov_h /
/// cols wide, aspect-corrected: a zoomed frame's region of interest appears magnified.
cv::Mat as_scanned(const cv::Mat& image, double fov_h_rad, double fov_v_rad, int col_factor = 2);

/// For each of `out_rows` output rows evenly covering the vertical field (row i at elevation
/// fov_v/2 - (i + 0.5) fov_v / out_rows), the scanned row nearest in elevation (the upper one on
/// a tie). Throws when row_elevation_rad is empty or out_rows < 1.
std::vector<int> in_field_rows(std::span<const double> row_elevation_rad, double fov_v_rad,
                               int out_rows);

/// The image at true geometry: output row i is image row in_field_rows(...)[i]. Same columns.
/// Throws when image.rows != row_elevation_rad.size().
cv::Mat in_field(const cv::Mat& image, std::span<const double> row_elevation_rad, double fov_v_rad,
                 int out_rows);

/// Elevation of each row of an image evenly covering the vertical field (an in-field view).
std::vector<double> field_row_elevations(double fov_v_rad, int rows);

// ---- Layout -------------------------------------------------------------------------------

/// The image with a caption bar on top holding `text` (white on kBackground). The font shrinks
/// (down to a limit) for text wider than the image; text that still does not fit is clipped.
cv::Mat3b label(const cv::Mat3b& image, const std::string& text);

/// Images side by side, `gap` pixels apart, tops aligned; shorter ones padded below with
/// `background`. Empty images are skipped; no images gives an empty result.
cv::Mat3b hconcat_padded(const std::vector<cv::Mat3b>& images, int gap = 4,
                         const cv::Scalar& background = kBackground);

/// Images stacked, `gap` pixels apart, left edges aligned; narrower ones padded on the right.
cv::Mat3b vconcat_padded(const std::vector<cv::Mat3b>& images, int gap = 4,
                         const cv::Scalar& background = kBackground);

}  // namespace fovea::viz
