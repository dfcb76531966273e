// Scores measurable without labels: salient share of valid pixels, a plan's band, and their
// summaries over a run.

#include <gtest/gtest.h>

#include <cmath>

#include "fovea/core/units.hpp"
#include "fovea/eval/evaluation.hpp"
#include "fovea/eval/metrics.hpp"

namespace fovea::eval {
namespace {

TEST(Unlabelled, SalientShareCountsValidPixelsOnly) {
  cv::Mat1f saliency(2, 4, 0.0f);
  cv::Mat1b valid(2, 4, static_cast<std::uint8_t>(255));
  saliency(0, 0) = 0.9f;
  saliency(0, 1) = 0.5f;                         // at the threshold: salient
  saliency(1, 3) = 1.0f;                         // salient but invalid: not counted
  saliency(1, 2) = std::nanf("");                // NaN counts as not salient
  valid(1, 3) = 0;
  ASSERT_TRUE(salient_share(saliency, valid).has_value());
  EXPECT_DOUBLE_EQ(*salient_share(saliency, valid), 2.0 / 7.0);
  EXPECT_DOUBLE_EQ(*salient_share(saliency, valid, 0.6), 1.0 / 7.0);
  EXPECT_FALSE(salient_share(saliency, cv::Mat1b(2, 4, static_cast<std::uint8_t>(0))).has_value());
  EXPECT_THROW((void)salient_share(saliency, cv::Mat1b(3, 4)), std::invalid_argument);
  EXPECT_THROW((void)salient_share(saliency, valid, std::nan("")), std::invalid_argument);
}

TEST(Unlabelled, BandScoresOfAPlanOnItsRegion) {
  // Field -20 .. 10 deg (30 deg), 10 lines, 6 of them in the region -10 .. -13 deg.
  const ElevationInterval field{deg_to_rad(10.0), deg_to_rad(-20.0)};
  std::vector<double> lines;
  for (const double d : {5.0, 0.0, -10.0, -10.5, -11.0, -11.5, -12.0, -12.5, -16.0, -19.0}) {
    lines.push_back(deg_to_rad(d));
  }
  const std::vector<ElevationInterval> region = {{deg_to_rad(-10.0), deg_to_rad(-13.0)}};
  const auto b = band_scores(lines, region, field);
  ASSERT_TRUE(b.has_value());
  EXPECT_NEAR(rad_to_deg(b->extent_rad), 3.0, 1e-9);
  EXPECT_EQ(b->lines_on_band, 6);
  EXPECT_NEAR(b->lines_per_rad * deg_to_rad(1.0), 2.0, 1e-9);
  EXPECT_NEAR(b->density_gain, 2.0 / (10.0 / 30.0), 1e-9);
  // A region beyond the field is clipped to it; none left: no band.
  EXPECT_FALSE(band_scores(lines, {{deg_to_rad(40.0), deg_to_rad(30.0)}}, field).has_value());
  EXPECT_FALSE(band_scores(lines, {}, field).has_value());
}

TEST(Unlabelled, RunSummaryWithoutTruth) {
  RunScores run;  // no labelled scores at all
  for (int k = 0; k < 4; ++k) {
    UnlabelledFrameScore u;
    u.frame = 2 * k;
    u.salient_share = 0.1 * k;
    u.plan_salient = k % 2 == 1;
    if (u.plan_salient) u.band = BandScores{deg_to_rad(4.0 * k), 10, 0.0, 2.0 * k};
    run.unlabelled.push_back(u);
  }
  const RunSummary s = summarize_run(run);
  EXPECT_FALSE(s.object_saliency.mean.has_value());
  EXPECT_FALSE(s.share_of_potential.mean.has_value());
  ASSERT_TRUE(s.salient_share.mean.has_value());
  EXPECT_NEAR(*s.salient_share.mean, 0.15, 1e-12);
  EXPECT_EQ(s.plan_salient.count, 4u);
  EXPECT_NEAR(*s.plan_salient.mean, 0.5, 1e-12);
  EXPECT_EQ(s.band_extent_deg.count, 2u);
  EXPECT_NEAR(*s.band_extent_deg.mean, 8.0, 1e-9);  // 4 and 12 deg
  EXPECT_NEAR(*s.band_density_gain.mean, 4.0, 1e-12);
}

}  // namespace
}  // namespace fovea::eval
