// Surface completion (fovea/attention/completion.hpp) on synthetic frames of the default
// 450 x 80 grid: a box standing on a floor in front of a wall, its upper part salient.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include <opencv2/imgproc.hpp>

#include "fovea/attention/attention.hpp"
#include "fovea/attention/completion.hpp"
#include "fovea/core/errors.hpp"
#include "synthetic.hpp"

namespace fovea::attention {
namespace {

using testing::default_grid;
using testing::Grid;
using testing::make_frame;
using testing::paste_plane_rect;

constexpr double kFloorBelowM = 1.0;  // the floor, 1 m below the sensor
constexpr double kBoxX = 4.0;         // the box's front face, x = 4 m
constexpr double kWallX = 7.0;

class Completion : public ::testing::Test {
 protected:
  // The wall at 7 m and the floor 1 m below, with a box face x = 4 m, y in [-0.3, 0.3],
  // standing on the floor up to 0.6 m above it (z in [-1, -0.4] in sensor axes).
  void SetUp() override {
    range = cv::Mat1f(grid.height, grid.width);
    for (int y = 0; y < grid.height; ++y) {
      for (int x = 0; x < grid.width; ++x) {
        const Eigen::Vector3d d = ray_direction(grid.azimuth_rad[static_cast<std::size_t>(x)],
                                                grid.elevation_rad[static_cast<std::size_t>(y)]);
        double s = kWallX / d.x();
        if (d.z() < 0.0) s = std::min(s, kFloorBelowM / -d.z());
        range(y, x) = static_cast<float>(s);
      }
    }
    paste_plane_rect(range, grid, Pose::Identity(), kBoxX, -0.3, 0.3, -kFloorBelowM, -0.4);
    box = cv::Mat1b(range.size(), std::uint8_t{0});
    for (int y = 0; y < grid.height; ++y) {
      for (int x = 0; x < grid.width; ++x) {
        const Eigen::Vector3d d = ray_direction(grid.azimuth_rad[static_cast<std::size_t>(x)],
                                                grid.elevation_rad[static_cast<std::size_t>(y)]);
        const Eigen::Vector3d hit = d * (kBoxX / d.x());
        if (std::abs(hit.y()) <= 0.3 && hit.z() >= -kFloorBelowM && hit.z() <= -0.4 &&
            std::abs(range(y, x) - kBoxX / d.x()) < 1e-4) {
          box(y, x) = 255;
        }
      }
    }
    // The box's rows and columns, and the salient seed: its top half.
    cv::Rect r = cv::boundingRect(box);
    box_rect = r;
    saliency = cv::Mat1f(range.size(), 0.0f);
    const int seed_rows = r.height / 2;
    cv::Mat1f seed_area = saliency(cv::Rect(r.x, r.y, r.width, seed_rows));
    seed_area.setTo(0.9f);
    seed_rect = cv::Rect(r.x, r.y, r.width, seed_rows);
  }

  Frame frame() const { return make_frame(grid, 2, range); }
  static int count(const cv::Mat1f& s, const cv::Mat1b& mask, float at_least) {
    int n = 0;
    for (int y = 0; y < s.rows; ++y) {
      for (int x = 0; x < s.cols; ++x) n += (mask(y, x) != 0 && s(y, x) >= at_least) ? 1 : 0;
    }
    return n;
  }

  Grid grid = default_grid();
  cv::Mat1f range, saliency;
  cv::Mat1b box;
  cv::Rect box_rect, seed_rect;
  CompletionConfig config = [] {
    CompletionConfig c;
    c.enabled = true;
    return c;
  }();
};

// The box's lower half becomes salient at the seed's value, its side columns too (their wall
// neighbours are another surface); the floor it stands on and the wall behind it stay at zero.
TEST_F(Completion, GrowsOverTheObjectsFaceNotTheFloorOrTheWall) {
  ASSERT_GE(box_rect.height, 6);
  const Frame f = frame();
  SurfaceCompletion completion(config);
  cv::Mat1f s = saliency.clone();
  const int grown = completion.apply(f, s);
  const int box_pixels = cv::countNonZero(box);
  EXPECT_EQ(grown, box_pixels - seed_rect.area());
  EXPECT_EQ(count(s, box, 0.9f), box_pixels);
  cv::Mat1b outside;
  cv::bitwise_not(box, outside);
  EXPECT_EQ(count(s, outside, 1e-6f), 0) << "grew off the box";
}

// The same with the scenes' range noise (12 mm): the face is still completed (a few pixels
// may stay out), the floor and the wall still not.
TEST_F(Completion, HoldsUnderRangeNoise) {
  std::mt19937 rng(5);
  testing::add_noise(range, rng, 0.012);
  const Frame f = frame();
  SurfaceCompletion completion(config);
  cv::Mat1f s = saliency.clone();
  completion.apply(f, s);
  const int box_pixels = cv::countNonZero(box);
  EXPECT_GE(count(s, box, 0.9f), box_pixels * 95 / 100);
  cv::Mat1b outside;
  cv::bitwise_not(box, outside);
  EXPECT_LE(count(s, outside, 1e-6f), box_pixels / 50) << "grew off the box";
}

// A seed one row tall (a flickering horizontal edge) grows nothing; two rows grow.
TEST_F(Completion, OneRowSeedsDoNotGrow) {
  const Frame f = frame();
  SurfaceCompletion completion(config);
  cv::Mat1f s(range.size(), 0.0f);
  s(cv::Rect(seed_rect.x, seed_rect.y, seed_rect.width, 1)).setTo(0.9f);
  EXPECT_EQ(completion.apply(f, s), 0);
  s(cv::Rect(seed_rect.x, seed_rect.y, seed_rect.width, 2)).setTo(0.9f);
  EXPECT_GT(completion.apply(f, s), 0);
}

// The growth stops at max_growth times the seeds' count, and within the seed's columns.
TEST_F(Completion, GrowthIsBudgetedAndStaysInTheSeedsColumns) {
  const Frame f = frame();
  config.max_growth = 0.5;
  SurfaceCompletion budgeted(config);
  cv::Mat1f s = saliency.clone();
  EXPECT_EQ(budgeted.apply(f, s), seed_rect.area() / 2);

  // A seed on the left half of the box's top: the growth keeps to its columns (+2).
  config.max_growth = 10.0;
  SurfaceCompletion completion(config);
  cv::Mat1f half(range.size(), 0.0f);
  const int width = box_rect.width / 2;
  half(cv::Rect(seed_rect.x, seed_rect.y, width, seed_rect.height)).setTo(0.9f);
  completion.apply(f, half);
  for (int y = 0; y < half.rows; ++y) {
    for (int x = seed_rect.x + width + config.column_pad; x < half.cols; ++x) {
      ASSERT_EQ(half(y, x), 0.0f) << "row " << y << " column " << x;
    }
  }
  EXPECT_GT(half(box_rect.y + box_rect.height - 1, seed_rect.x), 0.0f) << "the face's bottom";
}

// Invalid pixels are not grown into or through: a row of dropouts across the box's middle
// stops the growth there.
TEST_F(Completion, InvalidPixelsStopTheGrowth) {
  Frame f = frame();
  const int cut = seed_rect.y + seed_rect.height + 1;
  f.valid.row(cut).setTo(0);
  SurfaceCompletion completion(config);
  cv::Mat1f s = saliency.clone();
  completion.apply(f, s);
  EXPECT_GT(s(cut - 1, seed_rect.x + 3), 0.0f);
  EXPECT_EQ(s(cut, seed_rect.x + 3), 0.0f);
  EXPECT_EQ(s(cut + 1, seed_rect.x + 3), 0.0f);
}

// A map of another size, or a malformed frame, is left as it is.
TEST_F(Completion, MismatchedInputGrowsNothing) {
  SurfaceCompletion completion(config);
  cv::Mat1f small(10, 10, 0.9f);
  EXPECT_EQ(completion.apply(frame(), small), 0);
  Frame bad = frame();
  bad.row_elevation_rad.pop_back();
  cv::Mat1f s = saliency.clone();
  EXPECT_EQ(completion.apply(bad, s), 0);
  EXPECT_EQ(cv::norm(s, saliency, cv::NORM_INF), 0.0);
}

TEST(CompletionConfig, RejectsValuesOutOfRangeNamingTheField) {
  const auto field_of = [](CompletionConfig c) {
    try {
      c.validate();
    } catch (const ConfigError& e) {
      return std::string(e.field());
    }
    return std::string();
  };
  CompletionConfig c;
  EXPECT_EQ(field_of(c), "");
  c.min_seed_saliency = 0.0;
  EXPECT_EQ(field_of(c), "attention.completion.min_seed_saliency");
  c = CompletionConfig{};
  c.max_range_spread_m = -1.0;
  EXPECT_EQ(field_of(c), "attention.completion.max_range_spread_m");
  c = CompletionConfig{};
  c.min_seed_rows = 0;
  EXPECT_EQ(field_of(c), "attention.completion.min_seed_rows");
  c = CompletionConfig{};
  c.max_slope = std::nan("");
  EXPECT_EQ(field_of(c), "attention.completion.max_slope");
}

// make_attention runs completion after the algorithm when enabled: same name, and the map of a
// box that moved in front of a learnt wall and floor is completed down to the floor.
TEST_F(Completion, MakeAttentionAppliesItAfterAnyAlgorithm) {
  // The scene with the box's lower half only, learnt; then its top half appears (the lower
  // half is a part of the object whose range did not change).
  cv::Mat1f empty = range.clone();
  const cv::Mat1f& partial = range;
  for (int y = 0; y < range.rows; ++y) {
    for (int x = 0; x < range.cols; ++x) {
      if (box(y, x) == 0) continue;
      const bool top = seed_rect.contains(cv::Point(x, y));
      const Eigen::Vector3d d = ray_direction(grid.azimuth_rad[static_cast<std::size_t>(x)],
                                              grid.elevation_rad[static_cast<std::size_t>(y)]);
      double s = kWallX / d.x();
      if (d.z() < 0.0) s = std::min(s, kFloorBelowM / -d.z());
      empty(y, x) = static_cast<float>(s);
      if (!top) empty(y, x) = range(y, x);  // the lower part was always there
    }
  }
  for (const char* algorithm : {"background", "background-mc"}) {
    AttentionConfig c;
    c.algorithm = algorithm;
    c.completion = config;
    const std::unique_ptr<Attention> a = make_attention(c);
    EXPECT_EQ(a->name(), algorithm);
    for (int k = 0; k < 10; ++k) a->process(make_frame(grid, 2 * k, empty));
    const SaliencyMap m = a->process(make_frame(grid, 20, partial));
    c.completion.enabled = false;
    const std::unique_ptr<Attention> plain = make_attention(c);
    for (int k = 0; k < 10; ++k) plain->process(make_frame(grid, 2 * k, empty));
    const SaliencyMap p = plain->process(make_frame(grid, 20, partial));
    const int bottom = box_rect.y + box_rect.height - 1;
    EXPECT_GT(m.saliency(bottom, box_rect.x + box_rect.width / 2), 0.5f) << algorithm;
    EXPECT_EQ(p.saliency(bottom, box_rect.x + box_rect.width / 2), 0.0f) << algorithm;
    EXPECT_GT(cv::countNonZero(m.saliency > 0.0f), cv::countNonZero(p.saliency > 0.0f));
  }
}

}  // namespace
}  // namespace fovea::attention
