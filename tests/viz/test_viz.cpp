#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "fovea/core/units.hpp"
#include "fovea/viz/render.hpp"

namespace fovea::viz {
namespace {

int count_colour(const cv::Mat3b& image, const cv::Vec3b& colour) {
  int n = 0;
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) n += image(r, c) == colour ? 1 : 0;
  }
  return n;
}

TEST(Colorize, RangeNearIsWarmInvalidIsBlack) {
  cv::Mat1f range(2, 3);
  range << 0.5f, 10.0f, 19.5f, 3.0f, 0.0f, 25.0f;
  cv::Mat1b valid(2, 3);
  valid << 255, 255, 255, 0, 0, 255;
  const cv::Mat3b out = colorize_range(range, valid, 20.0);
  ASSERT_EQ(out.size(), range.size());
  ASSERT_EQ(out.type(), CV_8UC3);
  EXPECT_EQ(out(1, 0), cv::Vec3b(0, 0, 0));  // invalid although its range is 3 m
  EXPECT_EQ(out(1, 1), cv::Vec3b(0, 0, 0));
  const cv::Vec3b near = out(0, 0), far = out(0, 2);
  EXPECT_GT(near[2], near[0] + 100);  // red >> blue
  EXPECT_GT(far[0], far[2] + 40);     // blue >> red (TURBO level 6: dark blue)
  // Beyond max_range_m (25 m) clamps to the far end, the colour of exactly 20 m.
  cv::Mat1f at_max(1, 1, 20.0f);
  EXPECT_EQ(colorize_range(at_max, cv::Mat1b(1, 1, 255), 20.0)(0, 0), out(1, 2));
}

TEST(Colorize, RangeWithoutValidMaskUsesPositiveRange) {
  cv::Mat1f range(1, 2);
  range << 0.0f, 2.0f;
  const cv::Mat3b out = colorize_range(range, cv::Mat1b(), 10.0);
  EXPECT_EQ(out(0, 0), cv::Vec3b(0, 0, 0));
  EXPECT_NE(out(0, 1), cv::Vec3b(0, 0, 0));
}

TEST(DisplayRange, IsThe98thPercentileOfTheValidRangesWithinOneMetreAndTheMaximum) {
  // 100 valid ranges 1..100 m and one far invalid return: the scale ends near 98 m.
  cv::Mat1f range(1, 101, 0.0f);
  cv::Mat1b valid(1, 101, 255);
  for (int c = 0; c < 100; ++c) range(0, c) = static_cast<float>(c + 1);
  range(0, 100) = 5000.0f;
  valid(0, 100) = 0;
  EXPECT_NEAR(display_range_m(range, valid, 200.0), 98.0, 1.0);
  EXPECT_DOUBLE_EQ(display_range_m(range, valid, 50.0), 50.0);
  EXPECT_DOUBLE_EQ(display_range_m(cv::Mat1f(2, 2, 0.2f), cv::Mat1b(2, 2, 255), 50.0), 1.0);
  EXPECT_DOUBLE_EQ(display_range_m(range, cv::Mat1b(1, 101, uchar{0}), 30.0), 30.0);
  EXPECT_THROW(display_range_m(range, cv::Mat1b(1, 100, 255), 30.0), std::invalid_argument);
}

TEST(Colorize, IntensityIsGrey) {
  cv::Mat1f intensity(1, 4);
  intensity << 0.0f, 0.5f, 1.0f, 0.8f;
  cv::Mat1b valid(1, 4);
  valid << 255, 255, 255, 0;
  const cv::Mat3b out = colorize_intensity(intensity, valid);
  EXPECT_EQ(out(0, 0), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(out(0, 1), cv::Vec3b(128, 128, 128));  // 127.5, rounded half to even
  EXPECT_EQ(out(0, 2), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(out(0, 3), cv::Vec3b(0, 0, 0));
}

TEST(Colorize, SaliencyDarkToBright) {
  cv::Mat1f s(1, 2);
  s << 0.0f, 1.0f;
  const cv::Mat3b out = colorize_saliency(s);
  ASSERT_EQ(out.type(), CV_8UC3);
  EXPECT_LT(out(0, 0)[0] + out(0, 0)[1] + out(0, 0)[2], 30);
  EXPECT_GT(out(0, 1)[1] + out(0, 1)[2], 450);  // pale yellow: green and red high
}

TEST(Colorize, TruthGreys) {
  cv::Mat1b t(1, 3);
  t << 0, 170, 255;
  const cv::Mat3b out = colorize_truth(t);
  EXPECT_EQ(out(0, 0), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(out(0, 1), cv::Vec3b(128, 128, 128));
  EXPECT_EQ(out(0, 2), cv::Vec3b(255, 255, 255));
}

TEST(Colorize, BadArgumentsThrow) {
  const cv::Mat1f v(2, 2, 1.0f);
  EXPECT_THROW(colorize(v, 1.0, 1.0, cv::COLORMAP_TURBO), std::invalid_argument);
  EXPECT_THROW(colorize_range(v, cv::Mat1b(3, 2, 255), 10.0), std::invalid_argument);
  EXPECT_THROW(colorize_range(v, cv::Mat1b(), 0.0), std::invalid_argument);
  EXPECT_THROW(colorize_intensity(v, cv::Mat1b(2, 1, 255)), std::invalid_argument);
  EXPECT_TRUE(colorize_saliency(cv::Mat1f()).empty());
  EXPECT_TRUE(colorize_truth(cv::Mat1b()).empty());
}

TEST(TruthOutline, DrawsTheRegionBoundaryOnly) {
  cv::Mat1b truth(20, 20, std::uint8_t{0});
  truth(cv::Rect(7, 5, 6, 6)) = 255;   // cols 7..12, rows 5..10
  truth(cv::Rect(0, 15, 4, 4)) = 170;  // unknown: not outlined
  cv::Mat3b image(20, 20, cv::Vec3b(50, 50, 50));
  draw_truth_outline(image, truth);
  const cv::Vec3b green(0, 255, 0), grey(50, 50, 50);
  EXPECT_EQ(count_colour(image, green), 20);  // the 6x6 square's border: 4 * 6 - 4
  for (int r = 0; r < 20; ++r) {
    for (int c = 0; c < 20; ++c) {
      const bool inside = r >= 5 && r <= 10 && c >= 7 && c <= 12;
      const bool border = inside && (r == 5 || r == 10 || c == 7 || c == 12);
      EXPECT_EQ(image(r, c), border ? green : grey) << r << ", " << c;
    }
  }
}

TEST(TruthOutline, ScalesToAnUpscaledImage) {
  cv::Mat1b truth(20, 20, std::uint8_t{0});
  truth(cv::Rect(7, 5, 6, 6)) = 255;
  cv::Mat3b image(40, 60, cv::Vec3b(0, 0, 0));  // 3x wide, 2x high
  draw_truth_outline(image, truth, cv::Scalar(0, 0, 255));
  // The square becomes cols 21..38, rows 10..21: a border of 2 * (18 + 12) - 4 pixels.
  EXPECT_EQ(count_colour(image, cv::Vec3b(0, 0, 255)), 56);
  EXPECT_EQ(image(10, 21), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(image(21, 38), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(image(15, 30), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(image(9, 21), cv::Vec3b(0, 0, 0));
  cv::Mat3b odd(41, 60, cv::Vec3b(0, 0, 0));
  EXPECT_THROW(draw_truth_outline(odd, truth), std::invalid_argument);
}

TEST(Band, BlendsTheRowsAndDrawsItsEdges) {
  cv::Mat3b image(30, 40, cv::Vec3b(0, 0, 0));
  draw_band(image, cv::Range(10, 20), cv::Scalar(255, 255, 0), 0.5);
  for (int c = 0; c < 40; ++c) {
    EXPECT_EQ(image(9, c), cv::Vec3b(0, 0, 0));
    EXPECT_EQ(image(10, c), cv::Vec3b(255, 255, 0));
    EXPECT_EQ(image(15, c), cv::Vec3b(128, 128, 0));
    EXPECT_EQ(image(19, c), cv::Vec3b(255, 255, 0));
    EXPECT_EQ(image(20, c), cv::Vec3b(0, 0, 0));
  }
  cv::Mat3b clipped(5, 4, cv::Vec3b(0, 0, 0));
  draw_band(clipped, cv::Range(-5, 3), cv::Scalar(0, 0, 255), 0.0);
  EXPECT_EQ(clipped(0, 0), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(clipped(1, 0), cv::Vec3b(0, 0, 0));  // alpha 0: only the edges
  EXPECT_EQ(clipped(2, 0), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(clipped(3, 0), cv::Vec3b(0, 0, 0));
  cv::Mat3b untouched(5, 4, cv::Vec3b(1, 2, 3));
  draw_band(untouched, cv::Range(7, 9), cv::Scalar(0, 0, 255));
  EXPECT_EQ(count_colour(untouched, cv::Vec3b(1, 2, 3)), 20);
  EXPECT_THROW(draw_band(untouched, cv::Range(0, 2), cv::Scalar(), 1.5), std::invalid_argument);
}

TEST(Band, RowsInInterval) {
  const std::vector<double> el = {0.3, 0.2, 0.1, 0.0, -0.1};
  const cv::Range r = rows_in_interval(el, ElevationInterval{0.15, -0.05});
  EXPECT_EQ(r.start, 2);
  EXPECT_EQ(r.end, 4);
  const cv::Range closed = rows_in_interval(el, ElevationInterval{0.2, 0.0});
  EXPECT_EQ(closed.start, 1);
  EXPECT_EQ(closed.end, 4);
  EXPECT_TRUE(rows_in_interval(el, ElevationInterval{0.29, 0.21}).empty());
  // On an in-field view: 8 rows over 0.8 rad sit at 0.35, 0.25, ..., -0.35.
  const cv::Range field = rows_in_interval(field_row_elevations(0.8, 8), {0.1, -0.1});
  EXPECT_EQ(field.start, 3);
  EXPECT_EQ(field.end, 5);
}

TEST(Profile, BarsProportionalToValue) {
  const cv::Mat3b image(8, 10, cv::Vec3b(9, 9, 9));
  const std::vector<double> values = {0.0, 1.0, 2.0, 4.0};  // two image rows per value
  const cv::Mat3b out = with_profile(image, values, 20);
  ASSERT_EQ(out.rows, 8);
  ASSERT_EQ(out.cols, 30);
  const cv::Vec3b yellow(0, 255, 255);
  auto bar = [&](int row) {
    int n = 0;
    for (int c = 10; c < 30; ++c) n += out(row, c) == yellow ? 1 : 0;
    return n;
  };
  EXPECT_EQ(bar(0), 0);
  EXPECT_EQ(bar(1), 0);
  EXPECT_EQ(bar(2), 5);   // 1 / 4 of 20
  EXPECT_EQ(bar(4), 10);  // 2 / 4
  EXPECT_EQ(bar(7), 20);
  EXPECT_EQ(out(4, 10), yellow);  // bars start at the strip's left edge
  EXPECT_EQ(out(4, 20), cv::Vec3b(32, 32, 32));
  EXPECT_EQ(out(4, 9), cv::Vec3b(9, 9, 9));  // the image is unchanged
  const cv::Mat3b fixed = with_profile(image, values, 20, 8.0);
  EXPECT_EQ(fixed(7, 19), yellow);
  EXPECT_EQ(fixed(7, 20), cv::Vec3b(32, 32, 32));
  EXPECT_THROW(with_profile(image, {}, 20), std::invalid_argument);
}

TEST(Views, UpscaleRepeatsPixelsExactly) {
  cv::Mat1b small(2, 3);
  small << 1, 2, 3, 4, 5, 6;
  const cv::Mat1b big = upscale(small, 3, 8);
  ASSERT_EQ(big.rows, 16);
  ASSERT_EQ(big.cols, 9);
  for (int r = 0; r < 16; ++r) {
    for (int c = 0; c < 9; ++c) ASSERT_EQ(big(r, c), small(r / 8, c / 3)) << r << ", " << c;
  }
  EXPECT_THROW(upscale(small, 0, 1), std::invalid_argument);
}

TEST(Views, AspectCorrectDefaultFrame) {
  // 0.2 deg wide, 62.5 / 80 = 0.78125 deg high: 2 * 3.906 -> 8.
  EXPECT_EQ(aspect_row_factor(deg_to_rad(0.2), deg_to_rad(0.78125), 2), 8);
  EXPECT_EQ(aspect_row_factor(deg_to_rad(0.2), deg_to_rad(0.78125), 1), 4);
  EXPECT_EQ(aspect_row_factor(1.0, 0.1, 1), 1);  // never below 1
  const cv::Mat3b frame(80, 450, cv::Vec3b(1, 2, 3));
  const cv::Mat view = as_scanned(frame, deg_to_rad(90.0), deg_to_rad(62.5));
  EXPECT_EQ(view.cols, 900);
  EXPECT_EQ(view.rows, 640);
  EXPECT_EQ(view.type(), CV_8UC3);
}

TEST(Views, InFieldRowsPickTheNearestElevation) {
  // Output rows at 0.35, 0.25, 0.15, 0.05, -0.05, -0.15, -0.25, -0.35 (fov 0.8 rad, 8 rows).
  const std::vector<double> scanned = {0.3, 0.1, 0.08, 0.06, -0.3};
  const std::vector<int> rows = in_field_rows(scanned, 0.8, 8);
  EXPECT_EQ(rows, (std::vector<int>{0, 0, 1, 3, 3, 4, 4, 4}));
  // A tie goes to the upper row: one output row at elevation 0, scanned at +-0.1.
  EXPECT_EQ(in_field_rows(std::vector<double>{0.1, -0.1}, 0.4, 1), std::vector<int>{0});
  EXPECT_THROW(in_field_rows(std::vector<double>{}, 0.8, 8), std::invalid_argument);
}

TEST(Views, InFieldPlacesRowsAtTheirElevation) {
  // Three scanned rows, the middle one at +0.05 rad: in an 8-row view of 0.8 rad its nearest
  // output row is row 3 (elevation 0.05).
  cv::Mat1b image(3, 2);
  image << 10, 11, 20, 21, 30, 31;
  const std::vector<double> el = {0.3, 0.05, -0.3};
  const cv::Mat1b out = in_field(image, el, 0.8, 8);
  ASSERT_EQ(out.rows, 8);
  ASSERT_EQ(out.cols, 2);
  const int expected_source[] = {0, 0, 1, 1, 1, 2, 2, 2};  // 0.15 -> 0.05 (0.10 vs 0.15)
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(out(i, 0), image(expected_source[i], 0)) << "row " << i;
    EXPECT_EQ(out(i, 1), image(expected_source[i], 1)) << "row " << i;
  }
  EXPECT_EQ(out(3, 0), 20);
  EXPECT_THROW(in_field(image, std::vector<double>{0.1, 0.0}, 0.8, 8), std::invalid_argument);
  // A zoomed frame: 4 of 6 rows packed in [0.05, -0.05]; the in-field view spends one output
  // row each on most of them but keeps the field's geometry (the top row fills the top third).
  const std::vector<double> zoomed = {0.2, 0.04, 0.013, -0.013, -0.04, -0.2};
  const std::vector<int> z = in_field_rows(zoomed, 0.6, 12);  // rows at 0.275 .. -0.275
  EXPECT_EQ(z, (std::vector<int>{0, 0, 0, 0, 1, 2, 3, 4, 5, 5, 5, 5}));
}

TEST(Layout, LabelAddsACaptionBar) {
  const cv::Mat3b image(50, 200, cv::Vec3b(0, 0, 255));
  const cv::Mat3b out = label(image, "uniform range");
  ASSERT_EQ(out.cols, 200);
  ASSERT_GT(out.rows, 50);
  const int bar = out.rows - 50;
  EXPECT_EQ(cv::norm(out.rowRange(bar, out.rows), image, cv::NORM_INF), 0.0);
  cv::Mat1b grey;
  cv::cvtColor(out.rowRange(0, bar), grey, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(grey > 128), 20);  // the text is drawn in white
  // Text much wider than the image is shrunk, the width is kept.
  EXPECT_EQ(label(cv::Mat3b(10, 40, cv::Vec3b(0, 0, 0)), "a long caption that does not fit").cols,
            40);
}

TEST(Layout, ConcatenationPadsSmallerImages) {
  const cv::Mat3b a(2, 3, cv::Vec3b(1, 1, 1));
  const cv::Mat3b b(4, 5, cv::Vec3b(2, 2, 2));
  const cv::Mat3b h = hconcat_padded({a, cv::Mat3b(), b}, 2);
  ASSERT_EQ(h.rows, 4);
  ASSERT_EQ(h.cols, 10);
  EXPECT_EQ(h(0, 0), cv::Vec3b(1, 1, 1));
  EXPECT_EQ(h(3, 0), cv::Vec3b(32, 32, 32));  // below the shorter image
  EXPECT_EQ(h(0, 3), cv::Vec3b(32, 32, 32));  // the gap
  EXPECT_EQ(h(3, 9), cv::Vec3b(2, 2, 2));
  const cv::Mat3b v = vconcat_padded({a, b}, 1, cv::Scalar(7, 7, 7));
  ASSERT_EQ(v.rows, 7);
  ASSERT_EQ(v.cols, 5);
  EXPECT_EQ(v(0, 4), cv::Vec3b(7, 7, 7));  // right of the narrower image
  EXPECT_EQ(v(2, 0), cv::Vec3b(7, 7, 7));  // the gap
  EXPECT_EQ(v(3, 0), cv::Vec3b(2, 2, 2));
  EXPECT_TRUE(hconcat_padded({}).empty());
  EXPECT_THROW(vconcat_padded({a}, -1), std::invalid_argument);
}

}  // namespace
}  // namespace fovea::viz
