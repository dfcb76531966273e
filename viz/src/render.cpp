#include "fovea/viz/render.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fovea::viz {
namespace {

[[noreturn]] void fail(const char* function, const std::string& what) {
  throw std::invalid_argument(std::string("fovea::viz::") + function + ": " + what);
}

std::string size_text(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

void require_same_size(const char* function, const char* name, const cv::Mat& image,
                       const cv::Mat& other) {
  if (other.size() != image.size()) {
    fail(function,
         std::string(name) + " is " + size_text(other) + ", the image is " + size_text(image));
  }
}

void require_positive(const char* function, const char* name, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    fail(function, std::string(name) + " = " + std::to_string(value) + " must be > 0");
  }
}

// values * alpha + beta, rounded and saturated to 0..255, then through `colormap`; pixels
// where `valid` is 0 set black.
cv::Mat3b map_to_colour(const cv::Mat1f& values, double alpha, double beta, int colormap,
                        const cv::Mat1b& valid) {
  if (values.empty()) return {};
  cv::Mat1b levels;
  values.convertTo(levels, CV_8U, alpha, beta);
  cv::Mat3b out;
  if (colormap < 0) {
    cv::cvtColor(levels, out, cv::COLOR_GRAY2BGR);
  } else {
    cv::applyColorMap(levels, out, colormap);
  }
  if (!valid.empty()) out.setTo(cv::Scalar::all(0), valid == 0);
  return out;
}

}  // namespace

cv::Mat3b colorize(const cv::Mat1f& values, double lo, double hi, cv::ColormapTypes colormap,
                   const cv::Mat1b& valid) {
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) {
    fail("colorize",
         "needs finite lo < hi, got [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  if (!valid.empty()) require_same_size("colorize", "valid", values, valid);
  const double alpha = 255.0 / (hi - lo);
  return map_to_colour(values, alpha, -lo * alpha, colormap, valid);
}

cv::Mat3b colorize_range(const cv::Mat1f& range_m, const cv::Mat1b& valid, double max_range_m) {
  require_positive("colorize_range", "max_range_m", max_range_m);
  if (!valid.empty()) require_same_size("colorize_range", "valid", range_m, valid);
  // Near = warm: TURBO's top end is red, so level = 255 (1 - range / max).
  const cv::Mat1b mask = valid.empty() ? cv::Mat1b(range_m > 0.0f) : valid;
  return map_to_colour(range_m, -255.0 / max_range_m, 255.0, cv::COLORMAP_TURBO, mask);
}

double display_range_m(const cv::Mat1f& range_m, const cv::Mat1b& valid, double max_range_m) {
  require_same_size("display_range_m", "valid", range_m, valid);
  std::vector<float> values;
  values.reserve(range_m.total());
  for (int r = 0; r < range_m.rows; ++r) {
    for (int c = 0; c < range_m.cols; ++c) {
      if (valid(r, c)) values.push_back(range_m(r, c));
    }
  }
  if (values.empty()) return max_range_m;
  const auto k = static_cast<std::ptrdiff_t>(0.98 * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return std::clamp(static_cast<double>(values[static_cast<std::size_t>(k)]), 1.0, max_range_m);
}

cv::Mat3b colorize_intensity(const cv::Mat1f& intensity, const cv::Mat1b& valid) {
  if (!valid.empty()) require_same_size("colorize_intensity", "valid", intensity, valid);
  return map_to_colour(intensity, 255.0, 0.0, -1, valid);
}

cv::Mat3b colorize_saliency(const cv::Mat1f& saliency) {
  return colorize(saliency, 0.0, 1.0, cv::COLORMAP_INFERNO);
}

cv::Mat3b colorize_truth(const cv::Mat1b& truth) {
  if (truth.empty()) return {};
  cv::Mat1b table(1, 256, std::uint8_t{128});
  table(0, 0) = 0;
  table(0, 255) = 255;
  cv::Mat1b grey;
  cv::LUT(truth, table, grey);
  cv::Mat3b out;
  cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
  return out;
}

void draw_truth_outline(cv::Mat3b& image, const cv::Mat1b& truth, const cv::Scalar& colour,
                        int thickness) {
  if (truth.empty() || image.empty()) fail("draw_truth_outline", "empty image or truth");
  if (image.cols % truth.cols != 0 || image.rows % truth.rows != 0) {
    fail("draw_truth_outline", "truth is " + size_text(truth) + ", the image " + size_text(image) +
                                   " is not an integer multiple of it");
  }
  cv::Mat1b moving = truth == 255;
  if (moving.size() != image.size()) {
    moving = upscale(moving, image.cols / truth.cols, image.rows / truth.rows);
  }
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(moving, contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
  cv::drawContours(image, contours, -1, colour, thickness, cv::LINE_8);
}

void draw_band(cv::Mat3b& image, cv::Range rows, const cv::Scalar& colour, double fill_alpha) {
  if (!(fill_alpha >= 0.0 && fill_alpha <= 1.0)) {
    fail("draw_band", "fill_alpha = " + std::to_string(fill_alpha) + " must be in [0, 1]");
  }
  const int start = std::max(0, rows.start);
  const int end = std::min(image.rows, rows.end);
  if (start >= end) return;
  cv::Mat3b band = image.rowRange(start, end);
  const cv::Mat3b paint(band.size(), cv::Vec3b(cv::saturate_cast<std::uint8_t>(colour[0]),
                                               cv::saturate_cast<std::uint8_t>(colour[1]),
                                               cv::saturate_cast<std::uint8_t>(colour[2])));
  cv::addWeighted(band, 1.0 - fill_alpha, paint, fill_alpha, 0.0, band);
  image.row(start).setTo(colour);
  image.row(end - 1).setTo(colour);
}

cv::Range rows_in_interval(std::span<const double> row_elevation_rad,
                           const ElevationInterval& interval) {
  int first = -1;
  int last = -1;
  for (std::size_t i = 0; i < row_elevation_rad.size(); ++i) {
    const double el = row_elevation_rad[i];
    if (el <= interval.top_rad && el >= interval.bottom_rad) {
      if (first < 0) first = static_cast<int>(i);
      last = static_cast<int>(i);
    }
  }
  return first < 0 ? cv::Range(0, 0) : cv::Range(first, last + 1);
}

cv::Mat3b with_profile(const cv::Mat3b& image, std::span<const double> values, int strip_width,
                       double max_value, const cv::Scalar& colour) {
  if (values.empty()) fail("with_profile", "no profile values");
  if (strip_width < 1) fail("with_profile", "strip_width must be >= 1");
  double scale = max_value;
  if (!(scale > 0.0)) {
    scale = 0.0;
    for (const double v : values) {
      if (std::isfinite(v)) scale = std::max(scale, v);
    }
  }
  cv::Mat3b out(image.rows, image.cols + strip_width,
                cv::Vec3b(static_cast<std::uint8_t>(kBackground[0]),
                          static_cast<std::uint8_t>(kBackground[1]),
                          static_cast<std::uint8_t>(kBackground[2])));
  image.copyTo(out.colRange(0, image.cols));
  if (!(scale > 0.0)) return out;
  const auto n = static_cast<long long>(values.size());
  for (int y = 0; y < image.rows; ++y) {
    const double v = values[static_cast<std::size_t>(y * n / image.rows)];
    if (!std::isfinite(v) || v <= 0.0) continue;
    const int length =
        std::clamp(static_cast<int>(std::lround(v / scale * strip_width)), 0, strip_width);
    if (length > 0) out.row(y).colRange(image.cols, image.cols + length).setTo(colour);
  }
  return out;
}

cv::Mat upscale(const cv::Mat& image, int col_factor, int row_factor) {
  if (col_factor < 1 || row_factor < 1) {
    fail("upscale", "factors must be >= 1, got " + std::to_string(col_factor) + " x " +
                        std::to_string(row_factor));
  }
  if (image.empty()) return {};
  cv::Mat out;
  // NEAREST_EXACT samples at pixel centres, so integer factors repeat pixels exactly.
  cv::resize(image, out, cv::Size(image.cols * col_factor, image.rows * row_factor), 0, 0,
             cv::INTER_NEAREST_EXACT);
  return out;
}

int aspect_row_factor(double col_pitch_rad, double row_pitch_rad, int col_factor) {
  require_positive("aspect_row_factor", "col_pitch_rad", col_pitch_rad);
  require_positive("aspect_row_factor", "row_pitch_rad", row_pitch_rad);
  if (col_factor < 1) fail("aspect_row_factor", "col_factor must be >= 1");
  return std::max(1, static_cast<int>(std::lround(col_factor * row_pitch_rad / col_pitch_rad)));
}

cv::Mat aspect_correct(const cv::Mat& image, double col_pitch_rad, double row_pitch_rad,
                       int col_factor) {
  return upscale(image, col_factor, aspect_row_factor(col_pitch_rad, row_pitch_rad, col_factor));
}

cv::Mat as_scanned(const cv::Mat& image, double fov_h_rad, double fov_v_rad, int col_factor) {
  require_positive("as_scanned", "fov_h_rad", fov_h_rad);
  require_positive("as_scanned", "fov_v_rad", fov_v_rad);
  if (image.empty()) fail("as_scanned", "empty image");
  return aspect_correct(image, fov_h_rad / image.cols, fov_v_rad / image.rows, col_factor);
}

std::vector<int> in_field_rows(std::span<const double> row_elevation_rad, double fov_v_rad,
                               int out_rows) {
  if (row_elevation_rad.empty()) fail("in_field_rows", "no row elevations");
  if (out_rows < 1) fail("in_field_rows", "out_rows must be >= 1");
  require_positive("in_field_rows", "fov_v_rad", fov_v_rad);
  const std::vector<double> wanted = field_row_elevations(fov_v_rad, out_rows);
  std::vector<int> rows(wanted.size());
  for (std::size_t i = 0; i < wanted.size(); ++i) {
    const double e = wanted[i];
    // First row at or below e (rows are top first, non-increasing).
    const auto below = std::partition_point(row_elevation_rad.begin(), row_elevation_rad.end(),
                                            [e](double el) { return el > e; });
    auto best = below;
    if (below == row_elevation_rad.end()) {
      best = std::prev(below);
    } else if (below != row_elevation_rad.begin()) {
      const auto above = std::prev(below);
      if (*above - e <= e - *below) best = above;  // tie: the upper row
    }
    rows[i] = static_cast<int>(best - row_elevation_rad.begin());
  }
  return rows;
}

cv::Mat in_field(const cv::Mat& image, std::span<const double> row_elevation_rad, double fov_v_rad,
                 int out_rows) {
  if (static_cast<std::size_t>(image.rows) != row_elevation_rad.size()) {
    fail("in_field", "image has " + std::to_string(image.rows) + " rows but " +
                         std::to_string(row_elevation_rad.size()) + " row elevations");
  }
  const std::vector<int> source = in_field_rows(row_elevation_rad, fov_v_rad, out_rows);
  cv::Mat out(out_rows, image.cols, image.type());
  for (int i = 0; i < out_rows; ++i)
    image.row(source[static_cast<std::size_t>(i)]).copyTo(out.row(i));
  return out;
}

std::vector<double> field_row_elevations(double fov_v_rad, int rows) {
  require_positive("field_row_elevations", "fov_v_rad", fov_v_rad);
  if (rows < 1) fail("field_row_elevations", "rows must be >= 1");
  std::vector<double> el(static_cast<std::size_t>(rows));
  for (int i = 0; i < rows; ++i) {
    el[static_cast<std::size_t>(i)] = 0.5 * fov_v_rad - (i + 0.5) * fov_v_rad / rows;
  }
  return el;
}

cv::Mat3b label(const cv::Mat3b& image, const std::string& text) {
  constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
  constexpr int kMargin = 4;
  constexpr double kMinScale = 0.3;
  double scale = 0.5;
  int baseline = 0;
  cv::Size size = cv::getTextSize(text, kFont, scale, 1, &baseline);
  const int width = image.cols > 0 ? image.cols : size.width + 2 * kMargin;
  if (size.width > width - 2 * kMargin && size.width > 0) {
    scale = std::max(kMinScale, scale * (width - 2 * kMargin) / size.width);
    size = cv::getTextSize(text, kFont, scale, 1, &baseline);
  }
  const int bar = size.height + baseline + 2 * kMargin;
  cv::Mat3b out(bar + image.rows, width,
                cv::Vec3b(static_cast<std::uint8_t>(kBackground[0]),
                          static_cast<std::uint8_t>(kBackground[1]),
                          static_cast<std::uint8_t>(kBackground[2])));
  if (!image.empty()) image.copyTo(out.rowRange(bar, bar + image.rows));
  cv::Mat3b caption = out.rowRange(0, bar);
  cv::putText(caption, text, cv::Point(kMargin, kMargin + size.height), kFont, scale,
              cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  return out;
}

namespace {

cv::Mat3b concat(const std::vector<cv::Mat3b>& images, int gap, const cv::Scalar& background,
                 bool horizontal) {
  if (gap < 0) fail(horizontal ? "hconcat_padded" : "vconcat_padded", "gap must be >= 0");
  int along = 0;
  int across = 0;
  int count = 0;
  for (const cv::Mat3b& m : images) {
    if (m.empty()) continue;
    along += (count > 0 ? gap : 0) + (horizontal ? m.cols : m.rows);
    across = std::max(across, horizontal ? m.rows : m.cols);
    ++count;
  }
  if (count == 0) return {};
  const cv::Vec3b fill(cv::saturate_cast<std::uint8_t>(background[0]),
                       cv::saturate_cast<std::uint8_t>(background[1]),
                       cv::saturate_cast<std::uint8_t>(background[2]));
  cv::Mat3b out = horizontal ? cv::Mat3b(across, along, fill) : cv::Mat3b(along, across, fill);
  int at = 0;
  for (const cv::Mat3b& m : images) {
    if (m.empty()) continue;
    const cv::Rect where =
        horizontal ? cv::Rect(at, 0, m.cols, m.rows) : cv::Rect(0, at, m.cols, m.rows);
    m.copyTo(out(where));
    at += (horizontal ? m.cols : m.rows) + gap;
  }
  return out;
}

}  // namespace

cv::Mat3b hconcat_padded(const std::vector<cv::Mat3b>& images, int gap,
                         const cv::Scalar& background) {
  return concat(images, gap, background, true);
}

cv::Mat3b vconcat_padded(const std::vector<cv::Mat3b>& images, int gap,
                         const cv::Scalar& background) {
  return concat(images, gap, background, false);
}

}  // namespace fovea::viz
