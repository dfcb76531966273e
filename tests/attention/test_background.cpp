// Behaviour of the background-model motion attention (paper Section 4) on synthetic frames:
// a wall at 5 m on the default 450 x 80 grid with 12 mm range noise.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "fovea/attention/attention.hpp"
#include "fovea/attention/background_attention.hpp"
#include "synthetic.hpp"

namespace fovea::attention {
namespace {

using testing::add_noise;
using testing::default_grid;
using testing::Grid;
using testing::invert;
using testing::make_frame;
using testing::mean_in;
using testing::rect_mask;
using testing::translation;
using testing::wall_range;

constexpr double kNoiseM = 0.012;
constexpr double kWallM = 5.0;

class Background : public ::testing::Test {
 protected:
  std::unique_ptr<BackgroundAttention> make(const BackgroundModelConfig& c = {}) {
    return make_background_attention(c);
  }
  // The wall seen from `pose` (identity: the origin), with noise.
  cv::Mat1f wall(const Pose& pose = Pose::Identity(), double wall_x_m = kWallM) {
    cv::Mat1f r = wall_range(grid, wall_x_m, pose);
    add_noise(r, rng, kNoiseM);
    return r;
  }
  Frame frame(const cv::Mat1f& range, std::optional<Pose> odometry = std::nullopt) {
    return make_frame(grid, number++, range, odometry);
  }
  // Feeds `frames` frames of the static wall (optionally with odometry at the origin).
  void warm_up(Attention& a, int frames, bool with_odometry = false) {
    for (int k = 0; k < frames; ++k) {
      a.process(
          frame(wall(), with_odometry ? std::optional<Pose>(Pose::Identity()) : std::nullopt));
    }
  }
  cv::Size size() const { return {grid.width, grid.height}; }
  int pixels() const { return grid.width * grid.height; }

  Grid grid = default_grid();
  std::mt19937 rng{20110620};
  std::uint64_t number = 0;
};

TEST_F(Background, FirstFrameIsLearntAndReturnsZeroSaliency) {
  auto a = make();
  cv::Mat1f r = wall();
  r(cv::Rect(100, 20, 40, 30)).setTo(3.0f);  // an object already there is background
  const Frame f = frame(r);
  const SaliencyMap s = a->process(f);
  ASSERT_EQ(s.saliency.size(), size());
  EXPECT_EQ(cv::countNonZero(s.saliency), 0);
  EXPECT_EQ(a->stats().last.learnt, pixels());
  EXPECT_EQ(a->stats().last.candidates, 0);
  // The model starts at the first range, with the initial sigma.
  EXPECT_EQ(cv::norm(a->background_range_m(), r, cv::NORM_INF), 0.0);
  EXPECT_NEAR(a->background_sigma_m()(40, 225), 0.10, 1e-6);
}

TEST_F(Background, CopiesFrameMetadataAndTimesItself) {
  auto a = make();
  const Frame f = frame(wall());
  const SaliencyMap s = a->process(f);
  EXPECT_EQ(s.frame, f.number);
  EXPECT_EQ(s.row_elevation_rad, f.row_elevation_rad);
  EXPECT_GT(s.compute_ms, 0.0);
  EXPECT_LT(s.compute_ms, 1000.0);
}

TEST_F(Background, ProcessIntoReusesTheCallersBuffer) {
  auto a = make();
  SaliencyMap out;
  a->process_into(frame(wall()), out);
  const uchar* data = out.saliency.data;
  for (int k = 0; k < 3; ++k) a->process_into(frame(wall()), out);
  EXPECT_EQ(out.saliency.data, data);
  EXPECT_EQ(out.frame, 3u);
}

TEST_F(Background, StationaryNoiseStaysNonSalientAndTheModelLearnsTheNoise) {
  auto a = make();
  double late_mean = 0.0;
  for (int k = 0; k < 200; ++k) {
    const SaliencyMap s = a->process(frame(wall()));
    if (k >= 30) late_mean += mean_in(s.saliency) / 170.0;
  }
  EXPECT_LT(late_mean, 0.01);
  EXPECT_EQ(a->stats().scene_motion_events, 0u);
  // After 200 frames the model's sigma is the range noise: 12 mm (the initial 0.1 m has decayed
  // by (49/50)^150 ~ 5%, and the old-mean deviation adds 1%): median within [11.5, 13.5] mm.
  cv::Mat1f sigma = a->background_sigma_m();
  std::vector<float> v(sigma.begin(), sigma.end());
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  EXPECT_GT(v[v.size() / 2], 0.0115);
  EXPECT_LT(v[v.size() / 2], 0.0135);
  // And the mean is the wall: 5 m at the centre of the field, 5 / (cos az cos el) elsewhere.
  const cv::Mat1f truth = wall_range(grid, kWallM, Pose::Identity());
  EXPECT_LT(cv::norm(a->background_range_m(), truth, cv::NORM_INF), 0.02);
}

TEST_F(Background, ObjectSteppingInFrontIsSalientWhileItMoves) {
  auto a = make();
  warm_up(*a, 30);
  for (int k = 0; k < 15; ++k) {
    const cv::Rect box(100 + 4 * k, 20, 40, 30);
    cv::Mat1f r = wall();
    r(box).setTo(3.0f);
    const SaliencyMap s = a->process(frame(r));
    const cv::Mat1b inside = rect_mask(size(), box);
    // 2 m closer against a sigma of 2 cm: 100 sigmas, saliency 1 on every object pixel.
    EXPECT_GT(mean_in(s.saliency, inside), 0.99) << "frame " << k;
    EXPECT_LT(mean_in(s.saliency, invert(inside)), 0.001) << "frame " << k;
    EXPECT_EQ(a->stats().last.accepted_components, 1) << "frame " << k;
    EXPECT_EQ(a->stats().last.accepted, 1200) << "frame " << k;
  }
  // Learning halted under the object: the model there is still the wall.
  const cv::Mat1f background = a->background_range_m();
  EXPECT_NEAR(background(35, 170), wall_range(grid, kWallM, Pose::Identity())(35, 170), 0.02);
}

TEST_F(Background, WithoutHeuristicsAnObjectIsLearntIntoTheBackground) {
  BackgroundModelConfig c;
  c.heuristics = false;
  auto a = make(c);
  warm_up(*a, 60);
  const cv::Rect box(100, 20, 40, 30);
  const cv::Mat1b inside = rect_mask(size(), box);
  double first = 0.0, tenth = 0.0;
  for (int k = 0; k < 10; ++k) {
    cv::Mat1f r = wall();
    r(box).setTo(3.0f);
    const SaliencyMap s = a->process(frame(r));
    if (k == 0) first = mean_in(s.saliency, inside);
    if (k == 9) tenth = mean_in(s.saliency, inside);
  }
  // Frame 1: d = -2 m, rate 1/50: mean 4.96, variance 4 / 50 = 0.08 (sigma 0.28): z = 1.96 / 0.28
  // = 6.9, saliency 1. The variance keeps growing with the deviation, so by frame 10 sigma is
  // ~0.8 m and z ~ 2.1 < 3: the plain model has absorbed the object.
  EXPECT_GT(first, 0.99);
  EXPECT_LT(tenth, 0.05);
}

TEST_F(Background, SurfaceMovingAwayRelearnsWithinFramesAndIsNotSalient) {
  // A panel 1 m in front of the wall is part of the background, then it is taken away.
  const cv::Rect panel(100, 20, 100, 30);
  const cv::Mat1b inside = rect_mask(size(), panel);
  const cv::Mat1f truth = wall_range(grid, kWallM, Pose::Identity());
  for (bool heuristics : {true, false}) {
    BackgroundModelConfig c;
    c.heuristics = heuristics;
    auto a = make(c);
    for (int k = 0; k < 60; ++k) {
      cv::Mat1f r = wall();
      cv::Mat1f part = r(panel);
      part -= 1.0f;  // the panel: 1 m closer than the wall behind it
      a->process(frame(r));
    }
    double max_saliency = 0.0, first_saliency = 0.0;
    const cv::Mat1f sigma_before = a->background_sigma_m();
    cv::Mat1f after_one, sigma_after_one;
    for (int k = 0; k < 10; ++k) {
      const SaliencyMap s = a->process(frame(wall()));
      double lo = 0.0, hi = 0.0;
      cv::minMaxLoc(s.saliency, &lo, &hi, nullptr, nullptr, inside);
      max_saliency = std::max(max_saliency, hi);
      if (k == 0) {
        first_saliency = mean_in(s.saliency, inside);
        after_one = a->background_range_m() - truth;
        sigma_after_one = a->background_sigma_m();
      }
    }
    const cv::Mat1f error = a->background_range_m() - truth;
    if (heuristics) {
      EXPECT_EQ(max_saliency, 0.0);
      // Farther: rate 0.5. After one frame the model is halfway (error -0.5 m); the remaining
      // deviation halves every frame until it falls below 3 sigma (0.06 m): 1/16 m after 4
      // frames straddles the threshold (range noise 12 mm), 1/32 m after 5 matches. After 10
      // frames nearly every pixel is within 1/16 m, most near 1/32.
      EXPECT_NEAR(mean_in(after_one, inside), -0.5, 0.01);
      EXPECT_GT(mean_in(error, inside), -0.05);
      EXPECT_LT(mean_in(error, inside), -0.02);
      EXPECT_LT(a->stats().last.farther, 0.05 * panel.area());
      // The jumps did not blind the pixels: relearning leaves the variance alone (exactly, on the
      // first frame), and the small residuals matched since add little (the plain update would
      // have made sigma sqrt(0.5 * 1 m^2) = 0.7 m on the first frame).
      EXPECT_EQ(cv::norm(sigma_after_one, sigma_before, cv::NORM_INF, inside), 0.0);
      EXPECT_LT(mean_in(a->background_sigma_m(), inside), 0.03);
    } else {
      // The plain model flags the uncovered wall (1 m = 50 sigma) and learns it at 1 / 50.
      EXPECT_GT(first_saliency, 0.99);
      EXPECT_LT(mean_in(error, inside), -0.8);
    }
  }
}

// Paper Section 4, step 2: the sensor moves 0.1 m per frame towards the wall and the odometry
// says so.
TEST_F(Background, OdometryExplainedMotionIsNotSalientWithHeuristicsOnly) {
  constexpr int kFrames = 20;
  for (bool heuristics : {true, false}) {
    BackgroundModelConfig c;
    c.heuristics = heuristics;
    auto a = make(c);
    warm_up(*a, 30, true);
    for (int k = 1; k <= kFrames; ++k) {
      const Pose pose = translation(0.1 * k);
      const SaliencyMap s = a->process(frame(wall(pose), pose));
      if (heuristics) {
        // Every pixel moved by >= 0.1 m (> 3 sigma) and is explained by the motion.
        EXPECT_TRUE(a->stats().last.odometry_used);
        EXPECT_GT(a->stats().last.camera_motion, 0.95 * pixels()) << "frame " << k;
        EXPECT_EQ(cv::countNonZero(s.saliency), 0) << "frame " << k;
      } else if (k <= 5) {
        // The plain model sees the approaching wall as motion everywhere: frame 1 at the
        // centre, d = 0.1 m against sigma 2.2 cm, n = 30: z = 0.97 d / sqrt(v + d^2 / 31) = 3.4;
        // the deviation then grows faster than the variance for a few frames, until the
        // variance has absorbed the motion (saliency near 0 after ~10 frames).
        EXPECT_GT(cv::countNonZero(s.saliency), 0.95 * pixels()) << "frame " << k;
        EXPECT_GT(mean_in(s.saliency), 0.2) << "frame " << k;
      }
    }
    if (heuristics) {
      EXPECT_EQ(a->stats().scene_motion_events, 0u);
    }
  }
}

// Step 2 carrying the model (odometry_carries_model): from the first frame on the sensor drives
// towards the wall at 0.05 m per frame, inside the young model's match band (3 x 0.1 m).
TEST_F(Background, OdometryCarriesMatchesWithoutInflatingTheVariance) {
  const cv::Rect box(200, 30, 40, 20);
  for (bool carry : {true}) {
    BackgroundModelConfig c;
    auto a = make(c);
    for (int k = 0; k < 30; ++k) {
      const Pose pose = translation(0.05 * k);
      a->process(frame(wall(pose), pose));
    }
    const cv::Mat1f sigma = a->background_sigma_m();
    const Pose pose = translation(0.05 * 30);
    cv::Mat1f r = wall(pose);
    cv::Mat1f part = r(box);
    part -= 1.0f;  // an object 1 m in front of the wall
    const SaliencyMap s = a->process(frame(r, pose));
    const double in_box = mean_in(s.saliency, rect_mask(size(), box));
    if (carry) {
      // Every match moved by more than 2 mm per frame, so no frame taught the variance: sigma
      // is still the initial 0.1 m everywhere, and the object (10 sigma) is found.
      EXPECT_LT(cv::norm(sigma, cv::Mat1f(size(), 0.1f), cv::NORM_INF), 1e-6);
      EXPECT_GT(in_box, 0.99);
    } else {
      // The motion piles up as lag and variance (the paper's text: odometry for candidates
      // only): sigma 0.44 m at the centre puts the 1 m object (2.3 sigma) inside the match
      // band there; about a third of the box's saliency is left.
      EXPECT_GT(sigma(40, 225), 0.3);
      EXPECT_LT(in_box, 0.5);
    }
  }
}

// A panel 2 m in front of the wall slides across the image while the sensor drives towards
// both at 0.1 m per frame (odometry correct): the background kept behind the halted panel has
// to move with the sensor, or the panel leaves a trail of "closer" wall behind it.
TEST_F(Background, HaltedBackgroundFollowsTheSensor) {
  for (bool carry : {true}) {
    BackgroundModelConfig c;
    auto a = make(c);
    warm_up(*a, 30, true);
    double trail = 0.0, object = 0.0;
    for (int k = 1; k <= 15; ++k) {
      const Pose pose = translation(0.1 * k);
      const cv::Rect box(100 + 6 * k, 20, 40, 30);
      cv::Mat1f r = wall(pose);
      const cv::Mat1f panel = wall_range(grid, kWallM - 2.0, pose);
      panel(box).copyTo(r(box));
      const SaliencyMap s = a->process(frame(r, pose));
      const cv::Mat1b inside = rect_mask(size(), box);
      object += mean_in(s.saliency, inside) / 15.0;
      trail += mean_in(s.saliency, rect_mask(size(), cv::Rect(100, 20, 6 * k, 30))) / 15.0;
    }
    EXPECT_GT(object, 0.99);
    if (carry) {
      EXPECT_LT(trail, 0.001);
    } else {
      EXPECT_GT(trail, 0.3);
    }
  }
}

TEST_F(Background, JoltIsSceneMotionCountedOnce) {
  auto a = make();
  warm_up(*a, 30);
  const Pose jolted = translation(0.5);  // the sensor lurches 0.5 m, no odometry
  const SaliencyMap s = a->process(frame(wall(jolted)));
  EXPECT_TRUE(a->stats().last.scene_motion);
  EXPECT_EQ(a->stats().scene_motion_events, 1u);
  EXPECT_EQ(cv::countNonZero(s.saliency), 0);
  // Relearnt at rate 1: the model is the jolted view, so the next frames are quiet.
  for (int k = 0; k < 5; ++k) {
    const SaliencyMap next = a->process(frame(wall(jolted)));
    EXPECT_LT(mean_in(next.saliency), 0.001);
  }
  EXPECT_EQ(a->stats().scene_motion_events, 1u);
  // And the relearnt model still detects an object.
  cv::Mat1f r = wall(jolted);
  const cv::Rect box(200, 30, 30, 20);
  r(box).setTo(2.0f);
  EXPECT_GT(mean_in(a->process(frame(r)).saliency, rect_mask(size(), box)), 0.99);
}

TEST_F(Background, BoxOverAQuarterOfTheImageIsNotSalient) {
  auto a = make();
  warm_up(*a, 30);
  // 200 x 60 = 12000 pixels: 33% of the image (> 25%: misclassified, < 35%: no scene motion).
  const cv::Rect big(100, 10, 200, 60);
  cv::Mat1f r = wall();
  r(big).setTo(3.0f);
  const SaliencyMap s = a->process(frame(r));
  EXPECT_EQ(cv::countNonZero(s.saliency), 0);
  EXPECT_FALSE(a->stats().last.scene_motion);
  EXPECT_EQ(a->stats().last.misclassified, 12000);
  // Fast relearning: halfway to the box in one frame (5 m wall at the box centre... -> 4 m).
  const float before = wall_range(grid, kWallM, Pose::Identity())(40, 200);
  EXPECT_NEAR(a->background_range_m()(40, 200), before + 0.5f * (3.0f - before), 0.03);
}

TEST_F(Background, TinyComponentsAreNoise) {
  for (bool heuristics : {true, false}) {
    BackgroundModelConfig c;
    c.heuristics = heuristics;
    auto a = make(c);
    warm_up(*a, 30);
    cv::Mat1f r = wall();
    const cv::Rect twelve(50, 10, 4, 3);  // 12 pixels: the smallest accepted component
    r(twelve).setTo(3.0f);
    const cv::Rect eleven(150, 10, 4, 3);  // 4 x 3 less one corner: 11 pixels, noise
    r(eleven).setTo(3.0f);
    r(eleven.y, eleven.x) = wall_range(grid, kWallM, Pose::Identity())(eleven.y, eleven.x);
    for (int k = 0; k < 10; ++k) r(cv::Rect(250 + 15 * k, 40 + (k % 3) * 10, 2, 2)).setTo(3.5f);
    const SaliencyMap s = a->process(frame(r));
    const double in_twelve = mean_in(s.saliency, rect_mask(size(), twelve));
    const double in_eleven = mean_in(s.saliency, rect_mask(size(), eleven)) * 12.0 / 11.0;
    const double in_specks = mean_in(s.saliency, rect_mask(size(), cv::Rect(250, 40, 150, 32)));
    if (heuristics) {
      EXPECT_GT(in_twelve, 0.99);
      EXPECT_EQ(in_eleven, 0.0);
      EXPECT_EQ(in_specks, 0.0);
      EXPECT_EQ(a->stats().last.accepted_components, 1);
      EXPECT_EQ(a->stats().last.accepted, 12);
      EXPECT_EQ(a->stats().last.noise, 11 + 10 * 4);
    } else {
      // The plain model learns the step at a = 1 / 31 (30 warm-up samples): for a step d much
      // larger than sigma, e = (1 - a) d and variance ~ a d^2, so z = (1 - a) / sqrt(a) = 5.39
      // and saliency (5.39 - 3) / 3 = 0.796, whatever d.
      EXPECT_NEAR(in_twelve, 0.796, 0.005);
      EXPECT_NEAR(in_eleven, 0.796, 0.005);
      EXPECT_NEAR(in_specks, 40.0 * 0.796 / (150 * 32), 0.0001);
    }
  }
}

TEST_F(Background, ThinSliverIsMisclassifiedAndRelearntFast) {
  // The fill criterion on its own: by default this band (2 pixels per row) is already cut by
  // the run test of min_component_cols (test_neighbourhood.cpp), with the same outcome.
  BackgroundModelConfig c;
  c.min_component_cols = 1;
  auto a = make(c);
  warm_up(*a, 30);
  cv::Mat1f r = wall();
  cv::Mat1b sliver(size(), std::uint8_t{0});
  for (int k = 0; k < 60; ++k) {  // a diagonal band 2 pixels wide: fill 120 / (61 x 60) = 0.03
    sliver(10 + k, 100 + k) = 255;
    sliver(10 + k, 101 + k) = 255;
  }
  const cv::Mat1f before = a->background_range_m();
  const cv::Mat1f sigma_before = a->background_sigma_m();
  r.setTo(3.0f, sliver);
  const SaliencyMap s = a->process(frame(r));
  EXPECT_EQ(cv::countNonZero(s.saliency), 0);
  EXPECT_EQ(a->stats().last.misclassified, 120);
  EXPECT_EQ(a->stats().last.accepted_components, 0);
  // fast_relearn_rate 0.5: mean = before + 0.5 (3 - before), exactly (no noise on the sliver).
  const cv::Mat1f expected = before + 0.5f * (3.0f - before);
  EXPECT_LT(cv::norm(a->background_range_m(), expected, cv::NORM_INF, sliver), 1e-5);
  // A relearning jump is a change of surface, not noise: the variance is left alone.
  EXPECT_EQ(cv::norm(a->background_sigma_m(), sigma_before, cv::NORM_INF, sliver), 0.0);
}

TEST_F(Background, InvalidPixelsAreNeverSalientAndLeaveTheModelAlone) {
  auto a = make();
  warm_up(*a, 30);
  const cv::Mat1f mean_before = a->background_range_m();
  const cv::Mat1f sigma_before = a->background_sigma_m();
  const cv::Rect dropout(50, 10, 60, 30);    // valid = 0 with garbage ranges
  const cv::Rect missing(200, 10, 60, 30);   // no sample arrived (valid says 255)
  const cv::Rect nonsense(300, 40, 60, 30);  // valid = 255 but NaN / inf / negative range
  cv::Mat1b touched(size(), std::uint8_t{0});
  touched(dropout).setTo(255);
  touched(missing).setTo(255);
  touched(nonsense).setTo(255);
  for (int k = 0; k < 10; ++k) {
    cv::Mat1f r = wall();
    r(dropout).setTo(1.0f);
    r(cv::Rect(50, 10, 30, 30)).setTo(std::numeric_limits<float>::quiet_NaN());
    r(missing).setTo(2.0f);
    r(cv::Rect(300, 40, 20, 30)).setTo(std::numeric_limits<float>::quiet_NaN());
    r(cv::Rect(320, 40, 20, 30)).setTo(std::numeric_limits<float>::infinity());
    r(cv::Rect(340, 40, 20, 30)).setTo(-3.0f);
    Frame f = frame(r);
    f.valid(dropout).setTo(0);
    f.valid(missing).setTo(255);
    f.valid(nonsense).setTo(255);
    f.missing = cv::Mat1b(size(), std::uint8_t{0});
    f.missing(missing).setTo(255);
    f.complete = false;
    const SaliencyMap s = a->process(f);
    EXPECT_EQ(cv::countNonZero(s.saliency), 0) << "frame " << k;
    EXPECT_EQ(a->stats().last.valid, pixels() - 3 * 1800);
    ASSERT_TRUE(cv::checkRange(s.saliency));
  }
  // Bit for bit what it was before the invalid frames.
  EXPECT_EQ(cv::norm(a->background_range_m(), mean_before, cv::NORM_INF, touched), 0.0);
  EXPECT_EQ(cv::norm(a->background_sigma_m(), sigma_before, cv::NORM_INF, touched), 0.0);
  // Back to valid: the wall is still the background there.
  const SaliencyMap s = a->process(frame(wall()));
  EXPECT_LT(mean_in(s.saliency, touched), 0.001);
}

TEST_F(Background, NeverValidPixelsAreLearntNotFlagged) {
  auto a = make();
  const cv::Rect hole(100, 20, 40, 30);
  for (int k = 0; k < 30; ++k) {
    Frame f = frame(wall());
    f.valid(hole).setTo(0);
    a->process(f);
  }
  EXPECT_EQ(a->background_range_m()(30, 120), 0.0f);  // no model yet
  cv::Mat1f r = wall();
  r(hole).setTo(3.0f);  // the first range the pixels ever see, 2 m in front of the wall
  const SaliencyMap s = a->process(frame(r));
  EXPECT_EQ(cv::countNonZero(s.saliency), 0);
  EXPECT_EQ(a->stats().last.learnt, 1200);
  EXPECT_EQ(a->stats().last.candidates, 0);
  EXPECT_EQ(a->background_range_m()(30, 120), 3.0f);
}

TEST_F(Background, InvalidOdometryIsCountedAndIgnored) {
  auto a = make();
  warm_up(*a, 5, true);
  Pose nan_pose = Pose::Identity();
  nan_pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  Pose scaled = Pose::Identity();
  scaled.linear() *= 2.0;  // not a rotation
  const bool expect_used[] = {false, false, false, true};
  const std::optional<Pose> poses[] = {nan_pose, scaled, Pose::Identity(), Pose::Identity()};
  for (int k = 0; k < 4; ++k) {
    const SaliencyMap s = a->process(frame(wall(), poses[k]));
    ASSERT_TRUE(cv::checkRange(s.saliency));
    EXPECT_LT(mean_in(s.saliency), 0.001);
    // No valid previous pose after an invalid one: step 2 waits for two valid poses in a row.
    EXPECT_EQ(a->stats().last.odometry_used, expect_used[k]) << "frame " << k;
  }
  EXPECT_EQ(a->stats().invalid_odometry_frames, 2u);
  EXPECT_EQ(a->stats().frames, 9u);
}

TEST_F(Background, SizeChangeResetsTheModel) {
  auto a = make();
  warm_up(*a, 30);
  const Grid small = default_grid(200, 40);
  const cv::Rect box(80, 10, 30, 20);
  const auto small_frame = [&](bool with_box) {
    cv::Mat1f r = wall_range(small, kWallM, Pose::Identity());
    add_noise(r, rng, kNoiseM);
    if (with_box) r(box).setTo(3.0f);
    return make_frame(small, number++, r);
  };
  SaliencyMap s = a->process(small_frame(true));
  ASSERT_EQ(s.saliency.size(), cv::Size(200, 40));
  EXPECT_EQ(cv::countNonZero(s.saliency), 0);  // a first frame again: the box is learnt
  EXPECT_EQ(a->stats().model_resets, 1u);
  EXPECT_EQ(a->stats().last.learnt, 8000);
  for (int k = 0; k < 30; ++k) a->process(small_frame(false));
  s = a->process(small_frame(true));
  EXPECT_GT(mean_in(s.saliency, rect_mask(s.saliency.size(), box)), 0.99);
  // Same size, other elevations (a different grid): reset too.
  Frame shifted = small_frame(false);
  for (double& e : shifted.row_elevation_rad) e -= 0.01;
  a->process(shifted);
  EXPECT_EQ(a->stats().model_resets, 2u);
  EXPECT_EQ(a->stats().last.learnt, 8000);
}

TEST_F(Background, ResetForgetsTheModel) {
  auto a = make();
  warm_up(*a, 30);
  a->reset();
  cv::Mat1f r = wall();
  r(cv::Rect(100, 20, 40, 30)).setTo(3.0f);
  const SaliencyMap s = a->process(frame(r));
  EXPECT_EQ(cv::countNonZero(s.saliency), 0);
  EXPECT_EQ(a->stats().last.learnt, pixels());
  EXPECT_EQ(a->stats().model_resets, 0u);  // a reset on request, not a grid change
}

TEST_F(Background, MalformedFramesAreRejectedWithoutTouchingTheState) {
  auto a = make();
  warm_up(*a, 30);
  const cv::Mat1f before = a->background_range_m();
  Frame bad = frame(wall());
  bad.range_m(cv::Rect(0, 0, 100, 80)).setTo(1.0f);
  bad.valid = cv::Mat1b(10, 10, std::uint8_t{255});  // wrong size
  SaliencyMap s = a->process(bad);
  EXPECT_EQ(s.saliency.size(), size());
  EXPECT_EQ(cv::countNonZero(s.saliency), 0);
  Frame short_angles = frame(wall());
  short_angles.col_azimuth_rad.pop_back();
  a->process(short_angles);
  Frame wrong_missing = frame(wall());
  wrong_missing.missing = cv::Mat1b(3, 3, std::uint8_t{0});
  a->process(wrong_missing);
  Frame nan_angle = frame(wall());
  nan_angle.row_elevation_rad[5] = std::numeric_limits<double>::quiet_NaN();
  a->process(nan_angle);
  s = a->process(Frame{});
  EXPECT_TRUE(s.saliency.empty());
  EXPECT_EQ(a->stats().malformed_frames, 5u);
  EXPECT_EQ(a->stats().frames, 30u);
  EXPECT_EQ(a->stats().model_resets, 0u);
  EXPECT_EQ(cv::norm(a->background_range_m(), before, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace fovea::attention
