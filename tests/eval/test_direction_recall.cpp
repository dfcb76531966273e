// Object recall split by direction along the line of sight (docs/evaluation.md, "Recall by
// direction"), on hand-built cases.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "fovea/core/frame.hpp"
#include "fovea/eval/evaluation.hpp"
#include "fovea/eval/metrics.hpp"

namespace fovea::eval {
namespace {

// Saliency            truth                 truth_object
// .90 .80 .55 .00     255 255   0 255        7   7  -1   9
// .70 .60 .20 .10     255 255   0 255        7   7  -1   9
// .95 .40 .50 NaN     170 255   0 255        7   7  -1   9
// Object 7: 5 moving pixels (the unknown one left out), salient .90 .80 .70 .60 -> 4 of 5.
// Object 9: 3 pixels, salient none (.00, .10, NaN) -> 0 of 3. Object 4: no pixel, left out.
TEST(ObjectRecalls, CountsEachObjectsMovingPixelsOnly) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const cv::Mat1f saliency = (cv::Mat1f(3, 4) << 0.90f, 0.80f, 0.55f, 0.00f,  //
                              0.70f, 0.60f, 0.20f, 0.10f,                     //
                              0.95f, 0.40f, 0.50f, nan);
  const cv::Mat1b truth = (cv::Mat1b(3, 4) << 255, 255, 0, 255,  //
                           255, 255, 0, 255,                     //
                           170, 255, 0, 255);
  const cv::Mat1s object = (cv::Mat1s(3, 4) << 7, 7, -1, 9,  //
                            7, 7, -1, 9,                     //
                            7, 7, -1, 9);
  const std::vector<ObjectRecall> r = object_recalls(saliency, truth, object, {9, 4, 7});
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].id, 9);
  EXPECT_EQ(r[0].pixels, 3);
  EXPECT_EQ(r[0].salient, 0);
  EXPECT_DOUBLE_EQ(r[0].recall, 0.0);
  EXPECT_EQ(r[1].id, 7);
  EXPECT_EQ(r[1].pixels, 5);
  EXPECT_EQ(r[1].salient, 4);
  EXPECT_DOUBLE_EQ(r[1].recall, 0.8);
  // A lower threshold takes the 0.40 pixel too.
  EXPECT_DOUBLE_EQ(object_recalls(saliency, truth, object, {7}, 0.4)[0].recall, 1.0);
}

TEST(ObjectRecalls, BadInputsThrow) {
  const cv::Mat1f s(3, 4, 0.0f);
  const cv::Mat1b t(3, 4, std::uint8_t{255});
  EXPECT_THROW(object_recalls(s, t, cv::Mat1s(4, 3, std::int16_t{1}), {1}),
               std::invalid_argument);
  EXPECT_THROW(object_recalls(cv::Mat1f(2, 4, 0.0f), t, cv::Mat1s(3, 4, std::int16_t{1}), {1}),
               std::invalid_argument);
  EXPECT_THROW(object_recalls(s, t, cv::Mat1s(3, 4, std::int16_t{1}), {1},
                              std::numeric_limits<double>::quiet_NaN()),
               std::invalid_argument);
}

TEST(LineOfSight, ClassesByRangeRate) {
  EXPECT_EQ(line_of_sight(2.5, 0.5), LineOfSight::receding);
  EXPECT_EQ(line_of_sight(-15.0, 0.5), LineOfSight::approaching);
  EXPECT_EQ(line_of_sight(0.5, 0.5), LineOfSight::crossing);  // the bounds are crossing
  EXPECT_EQ(line_of_sight(-0.5, 0.5), LineOfSight::crossing);
  EXPECT_EQ(line_of_sight(0.01, 0.0), LineOfSight::receding);
  EXPECT_THROW(line_of_sight(1.0, -0.1), std::invalid_argument);
  EXPECT_THROW(line_of_sight(std::nan(""), 0.5), std::invalid_argument);
  EXPECT_STREQ(to_string(LineOfSight::receding), "receding");
}

// Pairs: receding 0.2 and 0.4 (mean 0.3), approaching 0.9, crossing none.
TEST(DirectionRecall, MeansOverObjectFramePairsPerClass) {
  const DirectionRecall d = direction_recall({{3.0, 0.2}, {-8.0, 0.9}, {1.0, 0.4}}, 0.5);
  ASSERT_TRUE(d.receding.mean && d.approaching.mean);
  EXPECT_DOUBLE_EQ(*d.receding.mean, 0.3);
  EXPECT_EQ(d.receding.count, 2u);
  EXPECT_DOUBLE_EQ(*d.approaching.mean, 0.9);
  EXPECT_EQ(d.approaching.count, 1u);
  EXPECT_FALSE(d.crossing.mean);
  EXPECT_EQ(d.crossing.count, 0u);
}

// summarize_run: the per-object recalls of the scored frames, split by the range rate from
// the sensor and by the object's own motion. A car ahead that the sensor closes on while it
// drives away (range rate -3, own +5) is approaching by the first and moving away by the second.
TEST(DirectionRecall, RunSummarySplitsByRangeRateAndOwnMotion) {
  RunScores run;
  UniformFrameScore a;
  a.frame = 12;
  a.objects = {{"car ahead", {100, 10, 2, 0.2}, -3.0, 5.0},
               {"oncoming", {101, 10, 9, 0.9}, -15.0, -7.0}};
  UniformFrameScore b;
  b.frame = 14;
  b.objects = {{"car ahead", {100, 10, 4, 0.4}, 0.2, 5.0}};
  run.uniform = {a, b};
  const RunSummary s = summarize_run(run);
  EXPECT_EQ(s.recall_by_range_rate.receding.count, 0u);
  EXPECT_DOUBLE_EQ(*s.recall_by_range_rate.approaching.mean, 0.55);
  EXPECT_DOUBLE_EQ(*s.recall_by_range_rate.crossing.mean, 0.4);
  EXPECT_DOUBLE_EQ(*s.recall_by_own_motion.receding.mean, 0.3);
  EXPECT_DOUBLE_EQ(*s.recall_by_own_motion.approaching.mean, 0.9);
  ASSERT_EQ(s.object_recalls.size(), 2u);
  EXPECT_EQ(s.object_recalls[0].name, "car ahead");
  EXPECT_DOUBLE_EQ(*s.object_recalls[0].recall.mean, 0.3);
  EXPECT_DOUBLE_EQ(*s.object_recalls[0].range_rate_mps.mean, -1.4);
  EXPECT_EQ(s.object_recalls[1].recall.count, 1u);
}

}  // namespace
}  // namespace fovea::eval
