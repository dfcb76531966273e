// The paper's performance indicators (Section 5.2) on hand-built cases; docs/evaluation.md has
// the definitions.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "fovea/core/mirror_plan.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/core/units.hpp"
#include "fovea/eval/evaluation.hpp"
#include "fovea/eval/metrics.hpp"

namespace fovea::eval {
namespace {

// Saliency            truth (255 object, 0 background, 170 unknown)
// .90 .80 .55 .00     255 255   0   0
// .70 .60 .20 .10     255 255   0   0
// .95 .40 .50 .00     170 170   0   0
// .00 .10 .20 .30       0   0   0 255
cv::Mat1f saliency4() {
  return (cv::Mat1f(4, 4) << 0.90f, 0.80f, 0.55f, 0.00f,  //
          0.70f, 0.60f, 0.20f, 0.10f,                     //
          0.95f, 0.40f, 0.50f, 0.00f,                     //
          0.00f, 0.10f, 0.20f, 0.30f);
}
cv::Mat1b truth4() {
  return (cv::Mat1b(4, 4) << 255, 255, 0, 0,  //
          255, 255, 0, 0,                     //
          170, 170, 0, 0,                     //
          0, 0, 0, 255);
}

TEST(SaliencyScores, MeansInsideAndOutsideLeavingUnknownOut) {
  const SaliencyScores s = saliency_scores(saliency4(), truth4());
  // Object: (.9 + .8 + .7 + .6 + .3) / 5 = 0.66. Background: the nine 0-pixels,
  // (.55 + 0 + .2 + .1 + .5 + 0 + 0 + .1 + .2) / 9 = 1.65 / 9. The 0.95 and 0.40 of the unknown
  // pixels count nowhere.
  ASSERT_TRUE(s.object && s.background);
  EXPECT_NEAR(*s.object, 0.66, 1e-6);
  EXPECT_NEAR(*s.background, 1.65 / 9.0, 1e-6);
}

TEST(SaliencyScores, MissingClassesAreNulloptAndNanIsZero) {
  const cv::Mat1b all_background(4, 4, uchar{0});
  const SaliencyScores s = saliency_scores(saliency4(), all_background);
  EXPECT_FALSE(s.object);
  ASSERT_TRUE(s.background);
  EXPECT_NEAR(
      *s.background,
      (0.9 + 0.8 + 0.55 + 0.7 + 0.6 + 0.2 + 0.1 + 0.95 + 0.4 + 0.5 + 0.1 + 0.2 + 0.3) / 16.0, 1e-6);
  const SaliencyScores unknown = saliency_scores(saliency4(), cv::Mat1b(4, 4, uchar{170}));
  EXPECT_FALSE(unknown.object);
  EXPECT_FALSE(unknown.background);

  cv::Mat1f with_nan = saliency4();
  with_nan(0, 0) = std::numeric_limits<float>::quiet_NaN();  // an object pixel
  const SaliencyScores n = saliency_scores(with_nan, truth4());
  EXPECT_NEAR(*n.object, (0.0 + 0.8 + 0.7 + 0.6 + 0.3) / 5.0, 1e-6);

  EXPECT_THROW(saliency_scores(saliency4(), cv::Mat1b(3, 4, uchar{0})), std::invalid_argument);
}

TEST(SegmentationScores, PrecisionRecallIou) {
  // At 0.5: predicted .9 .8 .55 .7 .6 .95 .5. Object pixels predicted: .9 .8 .7 .6 -> TP 4;
  // object .3 missed -> FN 1; background predicted: .55 .5 -> FP 2; the unknown .95 left out.
  const SegmentationScores s = segmentation_scores(saliency4(), truth4(), 0.5);
  ASSERT_TRUE(s.precision && s.recall && s.iou);
  EXPECT_DOUBLE_EQ(*s.precision, 4.0 / 6.0);
  EXPECT_DOUBLE_EQ(*s.recall, 4.0 / 5.0);
  EXPECT_DOUBLE_EQ(*s.iou, 4.0 / 7.0);
  // At 0.25 the .3 object pixel joins: TP 5, FN 0; FP .55 .5 -> 2.
  const SegmentationScores low = segmentation_scores(saliency4(), truth4(), 0.25);
  EXPECT_DOUBLE_EQ(*low.precision, 5.0 / 7.0);
  EXPECT_DOUBLE_EQ(*low.recall, 1.0);
  EXPECT_DOUBLE_EQ(*low.iou, 5.0 / 7.0);
}

TEST(SegmentationScores, ZeroDenominatorsAreNullopt) {
  // Nothing predicted: precision has no denominator; recall and IoU are 0 / 5.
  const SegmentationScores none = segmentation_scores(saliency4(), truth4(), 0.99);
  EXPECT_FALSE(none.precision);
  EXPECT_DOUBLE_EQ(*none.recall, 0.0);
  EXPECT_DOUBLE_EQ(*none.iou, 0.0);
  // No object pixels and nothing predicted: all three undefined.
  const SegmentationScores empty =
      segmentation_scores(cv::Mat1f(4, 4, 0.0f), cv::Mat1b(4, 4, uchar{0}), 0.5);
  EXPECT_FALSE(empty.precision);
  EXPECT_FALSE(empty.recall);
  EXPECT_FALSE(empty.iou);
  // NaN is never predicted moving.
  const SegmentationScores nan =
      segmentation_scores(cv::Mat1f(4, 4, std::numeric_limits<float>::quiet_NaN()), truth4(), 0.5);
  EXPECT_FALSE(nan.precision);
  EXPECT_DOUBLE_EQ(*nan.recall, 0.0);
  EXPECT_THROW(segmentation_scores(saliency4(), truth4(), std::nan("")), std::invalid_argument);
}

TEST(FrameRateIncrease, AllLinesOnTheObjectRealiseTheWholePotential) {
  // V = 10, E = [1, -1] (|E| = 2), N = 4 lines all inside at 0.75, 0.25, -0.25, -0.75.
  const auto s = frame_rate_increase({0.75, 0.25, -0.25, -0.75}, {{1.0, -1.0}}, 10.0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->lines_on_object, 4);
  EXPECT_DOUBLE_EQ(s->maximum, 5.0);
  EXPECT_DOUBLE_EQ(s->achieved, s->maximum);
  EXPECT_DOUBLE_EQ(s->share, 1.0);
  // Largest gap 0.5 (every step and both ends 0.25 -> 0.5 between lines): (10 / 4) / 0.5 = 5.
  EXPECT_DOUBLE_EQ(s->guaranteed, 5.0);
}

TEST(FrameRateIncrease, UniformPlanGivesOne) {
  // The default scanner's uniform plan; E = rows 10..19 exactly (cell edges between lines).
  const ScanGeometry g;
  const double s_rad = g.uniform_spacing_rad();
  const double top = 0.5 * g.fov_v_rad() - 10 * s_rad;
  const ElevationInterval e{top, top - 10 * s_rad};
  const auto s = frame_rate_increase(uniform_plan(g).elevation_rad, {e}, g.fov_v_rad());
  ASSERT_TRUE(s);
  EXPECT_EQ(s->lines_on_object, 10);
  EXPECT_NEAR(s->achieved, 1.0, 1e-12);
  EXPECT_NEAR(s->maximum, 8.0, 1e-12);
  EXPECT_NEAR(s->share, 0.125, 1e-12);
  EXPECT_NEAR(s->guaranteed, 1.0, 1e-12);  // the largest gap is one line spacing
}

TEST(FrameRateIncrease, KnownPlanHandComputed) {
  // V = 10, N = 5 lines at 4, 2, 1, 0.5, -3. E = [2.5, 0] u [-2, -4.5]: |E| = 5.
  // In E: 2, 1, 0.5 and -3 -> n = 4. achieved = (4 / 5) / (5 / 10) = 1.6, maximum = 2,
  // share = 0.8. Gaps: [2.5 | 2, 1, 0.5 | 0] -> 0.5, 1, 0.5, 0.5; [-2 | -3 | -4.5] -> 1, 1.5.
  // Largest 1.5 -> guaranteed = (10 / 5) / 1.5 = 4 / 3.
  const auto s = frame_rate_increase({4.0, 2.0, 1.0, 0.5, -3.0}, {{2.5, 0.0}, {-2.0, -4.5}}, 10.0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->lines_on_object, 4);
  EXPECT_DOUBLE_EQ(s->achieved, 1.6);
  EXPECT_DOUBLE_EQ(s->maximum, 2.0);
  EXPECT_DOUBLE_EQ(s->share, 0.8);
  EXPECT_DOUBLE_EQ(s->guaranteed, 4.0 / 3.0);
}

TEST(FrameRateIncrease, UnionClippingClosedEndsAndEmptyIntervals) {
  // V = 10 (field [5, -5]). Extent pieces [7, 4] (clipped to [5, 4]), [3, 1] and [2, 0]
  // (overlapping, merged to [3, 0]); a line exactly on E's end (0) counts (closed interval).
  // Lines (unsorted on purpose): 0, 2.5, -4, 1.5. E = [5, 4] u [3, 0], |E| = 4.
  // In E: 2.5, 1.5, 0 -> n = 3. achieved = (3 / 4) / (4 / 10) = 1.875; maximum 2.5; share .75.
  // Gaps: [5, 4] holds no line -> 1; [3 | 2.5, 1.5, 0 | 0] -> 0.5, 1, 1.5, 0. Largest 1.5:
  // guaranteed = (10 / 4) / 1.5 = 5 / 3.
  const auto s =
      frame_rate_increase({0.0, 2.5, -4.0, 1.5}, {{7.0, 4.0}, {3.0, 1.0}, {2.0, 0.0}}, 10.0);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->lines_on_object, 3);
  EXPECT_DOUBLE_EQ(s->achieved, 1.875);
  EXPECT_DOUBLE_EQ(s->maximum, 2.5);
  EXPECT_DOUBLE_EQ(s->share, 0.75);
  EXPECT_DOUBLE_EQ(s->guaranteed, 5.0 / 3.0);
  // An empty interval sets the largest gap when it is the longest: [5, 2.5] alone, no line.
  const auto empty_e = frame_rate_increase({0.0, -1.0}, {{5.0, 2.5}}, 10.0);
  ASSERT_TRUE(empty_e);
  EXPECT_EQ(empty_e->lines_on_object, 0);
  EXPECT_DOUBLE_EQ(empty_e->achieved, 0.0);
  EXPECT_DOUBLE_EQ(empty_e->guaranteed, (10.0 / 2) / 2.5);
}

TEST(FrameRateIncrease, NoObjectIsNulloptAndBadInputThrows) {
  EXPECT_FALSE(frame_rate_increase({1.0, 0.0}, {}, 10.0));
  EXPECT_FALSE(frame_rate_increase({1.0, 0.0}, {{8.0, 6.0}}, 10.0));  // entirely above the field
  EXPECT_FALSE(frame_rate_increase({1.0, 0.0}, {{1.0, 1.0}}, 10.0));  // zero length
  EXPECT_THROW(frame_rate_increase({}, {{1.0, 0.0}}, 10.0), std::invalid_argument);
  EXPECT_THROW(frame_rate_increase({1.0}, {{0.0, 1.0}}, 10.0), std::invalid_argument);
  EXPECT_THROW(frame_rate_increase({std::nan("")}, {{1.0, 0.0}}, 10.0), std::invalid_argument);
  EXPECT_THROW(frame_rate_increase({1.0}, {{1.0, 0.0}}, 0.0), std::invalid_argument);
}

TEST(Summaries, MeanAndSampleSd) {
  const Summary s = summarize({2, 4, 4, 4, 5, 5, 7, 9});
  EXPECT_EQ(s.count, 8u);
  EXPECT_DOUBLE_EQ(*s.mean, 5.0);
  EXPECT_DOUBLE_EQ(*s.sd, std::sqrt(32.0 / 7.0));  // squared deviations sum to 32, n - 1 = 7
  const Summary one = summarize({3.5});
  EXPECT_DOUBLE_EQ(*one.mean, 3.5);
  EXPECT_DOUBLE_EQ(*one.sd, 0.0);
  const Summary none = summarize({});
  EXPECT_FALSE(none.mean);
  EXPECT_FALSE(none.sd);
  EXPECT_EQ(none.count, 0u);
}

TEST(Summaries, MedianNearestRankP99AndMax) {
  std::vector<double> hundred;
  for (int i = 100; i >= 1; --i) hundred.push_back(i);  // 1..100, reversed
  const TimeSummary t = summarize_times(hundred);
  EXPECT_DOUBLE_EQ(*t.median, 50.5);
  EXPECT_DOUBLE_EQ(*t.p99, 99.0);  // rank ceil(99) = 99
  EXPECT_DOUBLE_EQ(*t.max, 100.0);
  const TimeSummary three = summarize_times({5.0, 1.0, 3.0});
  EXPECT_DOUBLE_EQ(*three.median, 3.0);
  EXPECT_DOUBLE_EQ(*three.p99, 5.0);  // rank ceil(2.97) = 3
  std::vector<double> many(201);
  for (int i = 0; i < 201; ++i) many[static_cast<std::size_t>(i)] = i;  // 0..200
  EXPECT_DOUBLE_EQ(*summarize_times(many).p99, 198.0);  // rank ceil(198.99) = 199 -> value 198
  EXPECT_FALSE(summarize_times({}).median);
}

}  // namespace
}  // namespace fovea::eval

namespace fovea::eval {
namespace {

// Per-object summaries: two zoomed frames, the second with one object hidden.
//   frame 11: robot achieved 6, share 0.6, guaranteed 4; drone achieved 2, share 0.1, guar. 1
//   frame 13: robot achieved 5, share 0.5, guaranteed 3
// min over objects per frame: (2, 0.1, 1) and (5, 0.5, 3): means 3.5, 0.3, 2.
// robot: increase mean 5.5, drone: 2 (one frame).
TEST(RunSummary, MinimumOverObjectsAndPerObjectMeans) {
  RunScores run;
  const auto inc = [](double achieved, double share, double guaranteed) {
    IncreaseScores s;
    s.achieved = achieved;
    s.share = share;
    s.guaranteed = guaranteed;
    return s;
  };
  ZoomedFrameScore a;
  a.frame = 11;
  a.objects = {{"robot", inc(6, 0.6, 4)}, {"drone", inc(2, 0.1, 1)}};
  ZoomedFrameScore b;
  b.frame = 13;
  b.objects = {{"robot", inc(5, 0.5, 3)}};
  ZoomedFrameScore none;  // a world that cannot tell objects apart: left out
  none.frame = 15;
  run.zoomed = {a, b, none};
  const RunSummary s = summarize_run(run);
  ASSERT_TRUE(s.min_object_increase.mean && s.min_object_share.mean &&
              s.min_object_guaranteed.mean);
  EXPECT_DOUBLE_EQ(*s.min_object_increase.mean, 3.5);
  EXPECT_DOUBLE_EQ(*s.min_object_share.mean, 0.3);
  EXPECT_DOUBLE_EQ(*s.min_object_guaranteed.mean, 2.0);
  EXPECT_EQ(s.min_object_increase.count, 2u);
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects[0].name, "robot");
  EXPECT_DOUBLE_EQ(*s.objects[0].increase.mean, 5.5);
  EXPECT_DOUBLE_EQ(*s.objects[0].guaranteed_increase.mean, 3.5);
  EXPECT_EQ(s.objects[1].name, "drone");
  EXPECT_DOUBLE_EQ(*s.objects[1].share_of_potential.mean, 0.1);
  EXPECT_EQ(s.objects[1].increase.count, 1u);
}

}  // namespace
}  // namespace fovea::eval
