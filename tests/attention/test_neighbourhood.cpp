// The background model's answers to depth edges that move (paper Section 4, steps 2 and 5, as
// extended in background_model.hpp): step 2's neighbourhood test under camera motion, step 5's
// sliver cut, and step 6 for noise components. Synthetic frames: a wall at 5 m on the default
// 450 x 80 grid with 12 mm range noise, and world-fixed patches of a nearer plane.

#include <gtest/gtest.h>

#include <memory>
#include <optional>
#include <random>
#include <utility>

#include "fovea/attention/background_attention.hpp"
#include "synthetic.hpp"

namespace fovea::attention {
namespace {

using testing::add_noise;
using testing::column_pitch_rad;
using testing::columns_az;
using testing::default_grid;
using testing::Grid;
using testing::make_frame;
using testing::mean_in;
using testing::paste_plane_patch;
using testing::rect_mask;
using testing::rows_el;
using testing::wall_range;
using testing::yaw;

constexpr double kNoiseM = 0.012;
constexpr double kWallM = 5.0;

class Neighbourhood : public ::testing::Test {
 protected:
  // The wall seen from `pose`, with noise, and a world-fixed patch of the plane x = patch_x_m
  // over columns [c0, c1) and rows [r0, r1) as seen from the origin (none when c0 == c1).
  struct Patch {
    int c0 = 0, c1 = 0, r0 = 0, r1 = 0;
    double x_m = 3.0;
  };
  cv::Mat1f scene(const Pose& pose, std::initializer_list<Patch> patches) {
    cv::Mat1f r = wall_range(grid, kWallM, pose);
    for (const Patch& p : patches) {
      const auto [az_lo, az_hi] = columns_az(grid, p.c0, p.c1);
      const auto [el_lo, el_hi] = rows_el(grid, p.r0, p.r1);
      paste_plane_patch(r, grid, pose, p.x_m, az_lo, az_hi, el_lo, el_hi);
    }
    add_noise(r, rng, kNoiseM);
    return r;
  }
  SaliencyMap process(BackgroundAttention& a, const cv::Mat1f& range, const Pose& pose) {
    return a.process(make_frame(grid, number++, range, pose));
  }
  cv::Size size() const { return {grid.width, grid.height}; }
  // The yaw that moves the image content by `columns` columns (towards higher indices).
  double columns_yaw(double columns) const { return columns * column_pitch_rad(grid); }
  // Just under two column pitches: world-fixed edges (half a pitch from the ray centres) move by
  // exactly two columns, and the window (1.9 columns, rounded up) is 2 whatever the float
  // rounding of the pose.
  Pose turned() const { return yaw(columns_yaw(1.9)); }

  Grid grid = default_grid();
  std::mt19937 rng{20110620};
  std::uint64_t number = 0;
};

TEST_F(Neighbourhood, StaticSensorSearchesNothing) {
  auto a = make_background_attention(BackgroundModelConfig{});
  for (int k = 0; k < 30; ++k) process(*a, scene(Pose::Identity(), {}), Pose::Identity());
  const Patch box{200, 240, 30, 50};
  const SaliencyMap s = process(*a, scene(Pose::Identity(), {box}), Pose::Identity());
  EXPECT_TRUE(a->stats().last.odometry_used);
  EXPECT_EQ(a->stats().last.search_cols, 0);
  EXPECT_EQ(a->stats().last.search_rows, 0);
  EXPECT_EQ(a->stats().last.neighbourhood, 0);
  EXPECT_GT(mean_in(s.saliency, rect_mask(size(), {200, 30, 40, 20})), 0.99);
}

// The brief's case: a box 2 m in front of the wall, fixed in the world, learnt as background;
// the sensor turns by (just under) two column pitches, so the box's edges move by two columns.
// The
// per-pixel test compares the two newly covered columns with the wall their model holds (a turn
// changes no range), so they are "closer"; the neighbourhood test finds the box in the model two
// columns away. (min_component_cols = 1: a two-column strip would otherwise be cut as a sliver,
// and this test is about step 2.)
TEST_F(Neighbourhood, BoxEdgeShiftedByTwoColumnsUnderYawIsCameraMotion) {
  const Patch box{200, 240, 30, 50, 3.0};
  // Turning counter-clockwise moves the content to lower azimuth: higher column indices.
  const cv::Mat1b leading = rect_mask(size(), {240, 30, 2, 20});
  const cv::Mat1b trailing = rect_mask(size(), {200, 30, 2, 20});
  for (bool search : {true}) {
    BackgroundModelConfig c;
    c.min_component_cols = 1;
    auto a = make_background_attention(c);
    for (int k = 0; k < 30; ++k) process(*a, scene(Pose::Identity(), {box}), Pose::Identity());
    const SaliencyMap s = process(*a, scene(turned(), {box}), turned());
    const BackgroundFrameCounts& last = a->stats().last;
    if (search) {
      // Both edges (40 newly covered pixels, closer; 40 uncovered, farther) are camera motion.
      EXPECT_EQ(cv::countNonZero(s.saliency), 0);
      EXPECT_EQ(last.neighbourhood, 80);
      EXPECT_EQ(last.accepted, 0);
      EXPECT_EQ(last.farther, 0);
      // A pure turn: 1.9 columns of displacement, rounded up; none vertically.
      EXPECT_EQ(last.search_cols, 2);
      EXPECT_EQ(last.search_rows, 0);
      // Relearnt at once: the leading columns' model is the box now (3 m / cos az ...).
      const cv::Mat1f truth = wall_range(grid, 3.0, turned());
      EXPECT_LT(cv::norm(a->background_range_m(), truth, cv::NORM_INF, leading), 0.05);
    } else {
      // The leading strip is a 2 x 20 foreground component, salient (3 m closer: z = 100).
      EXPECT_EQ(last.neighbourhood, 0);
      EXPECT_EQ(last.accepted, 40);
      EXPECT_GT(mean_in(s.saliency, leading), 0.99);
      EXPECT_EQ(mean_in(s.saliency, trailing), 0.0);  // farther: relearnt, never salient
      EXPECT_EQ(last.farther, 40);
    }
  }
}

// An object learnt as background on the first frame (as a robot in view from the start) moves
// against the image flow: the sensor turns so the content moves +2 columns while the object
// moves -6 columns in the world, i.e. -4 in the image. Its advancing left edge covers 4 columns
// whose model is the wall. The directed window looks only where content came from (2 columns to
// the left: wall), the symmetric one also 2 columns to the right, into the object's own model,
// and so explains half of the strip (and the remaining 2 columns are cut as a sliver).
TEST_F(Neighbourhood, DirectedWindowKeepsAnEdgeAdvancingAgainstTheFlow) {
  const cv::Mat1b strip = rect_mask(size(), {196, 30, 4, 20});
  for (bool directed : {true}) {
    BackgroundModelConfig c;
    auto a = make_background_attention(c);
    for (int k = 0; k < 30; ++k) {
      process(*a, scene(Pose::Identity(), {{200, 240, 30, 50}}), Pose::Identity());
    }
    const SaliencyMap s = process(*a, scene(turned(), {{194, 234, 30, 50}}), turned());
    const BackgroundFrameCounts& last = a->stats().last;
    if (directed) {
      EXPECT_GT(mean_in(s.saliency, strip), 0.99);
      EXPECT_EQ(last.accepted, 80);
      EXPECT_EQ(last.accepted_components, 1);
    } else {
      EXPECT_EQ(mean_in(s.saliency, strip), 0.0);
      EXPECT_EQ(last.accepted, 0);
      EXPECT_EQ(last.slivers, 40);  // columns 196-197, cut after 198-199 were explained
    }
  }
}

// odometry_search_keeps_accepted: an object in view from the first frame (its model holds it)
// moves right by 10 columns while the sensor stands still: the 10 columns it newly covers are
// accepted. Then the sensor turns (+2 columns of flow) and the object stays put in the world.
// Columns 240-241 of the image now show the object's pixels that were accepted; their window
// (2 columns towards the source) reaches columns 238-239, whose model still holds the object
// from the first frame. Searched, they would be explained away from behind.
TEST_F(Neighbourhood, AcceptedObjectIsNotExplainedFromBehind) {
  const cv::Mat1b eaten = rect_mask(size(), {240, 30, 2, 20});
  for (bool keep : {true}) {
    BackgroundModelConfig c;
    auto a = make_background_attention(c);
    for (int k = 0; k < 30; ++k) {
      process(*a, scene(Pose::Identity(), {{200, 240, 30, 50}}), Pose::Identity());
    }
    process(*a, scene(Pose::Identity(), {{210, 250, 30, 50}}), Pose::Identity());
    EXPECT_EQ(a->stats().last.accepted, 200);  // columns 240-249
    const SaliencyMap s = process(*a, scene(turned(), {{210, 250, 30, 50}}), turned());
    // Columns 242-251 are the object over models that hold the wall (accepted last frame, or
    // newly covered next to them): salient either way.
    EXPECT_GT(mean_in(s.saliency, rect_mask(size(), {242, 30, 10, 20})), 0.99);
    if (keep) {
      EXPECT_GT(mean_in(s.saliency, eaten), 0.99);
      EXPECT_EQ(a->stats().last.accepted, 240);
    } else {
      EXPECT_EQ(mean_in(s.saliency, eaten), 0.0);
      EXPECT_EQ(a->stats().last.accepted, 200);
    }
  }
}

// Sideways travel: the window follows |t| / range, capped. The sensor slides 0.05 m to its left
// (+y) between frames; for a box at 3 m straight ahead that is 0.05 / 3 = 0.0167 rad = 4.8
// columns of flow (the box's edges move by 4 or 5 columns), capped at odometry_search_max_cols
// = 4 (or 2). Off the centre the slide also moves points by a hair vertically (t.e_el = t_y
// sin el sin az: under 0.01 row here), which rounds up to one row.
TEST_F(Neighbourhood, WindowGrowsWithTravelOverRangeUpToTheCap) {
  for (int cap : {4}) {
    BackgroundModelConfig c;
    auto a = make_background_attention(c);
    // A box 0.2 m wide and 1 m tall at 3 m, fixed in the world.
    const auto with_box = [&](const Pose& pose) {
      cv::Mat1f r = wall_range(grid, kWallM, pose);
      testing::paste_plane_rect(r, grid, pose, 3.0, -0.1, 0.1, -0.5, 0.5);
      add_noise(r, rng, kNoiseM);
      return r;
    };
    for (int k = 0; k < 30; ++k) process(*a, with_box(Pose::Identity()), Pose::Identity());
    const Pose moved = testing::translation(0.0, 0.05);
    process(*a, with_box(moved), moved);
    EXPECT_GT(a->stats().last.neighbourhood, 0);
    EXPECT_EQ(a->stats().last.search_cols, cap);
    EXPECT_EQ(a->stats().last.search_rows, 1);
  }
}

// Step 5's shape test: a 1-column, 20-row sliver 2 m in front of the wall (a table leg's edge
// flickering under mount vibration) is cut; a 5 x 5 object is kept.
TEST_F(Neighbourhood, TallOneColumnSliverIsCutAndAFiveByFiveObjectKept) {
  auto a = make_background_attention(BackgroundModelConfig{});
  for (int k = 0; k < 30; ++k) process(*a, scene(Pose::Identity(), {}), Pose::Identity());
  const cv::Mat1f before = a->background_range_m();
  cv::Mat1f r = scene(Pose::Identity(), {});
  const cv::Rect leg(100, 20, 1, 20), object(300, 30, 5, 5);
  r(leg).setTo(3.0f);
  r(object).setTo(3.0f);
  const SaliencyMap s = process(*a, r, Pose::Identity());
  const BackgroundFrameCounts& last = a->stats().last;
  EXPECT_EQ(last.slivers, 20);
  EXPECT_EQ(last.misclassified, 20);
  EXPECT_EQ(last.accepted, 25);
  EXPECT_EQ(last.accepted_components, 1);
  EXPECT_EQ(mean_in(s.saliency, rect_mask(size(), leg)), 0.0);
  EXPECT_GT(mean_in(s.saliency, rect_mask(size(), object)), 0.99);
  // The sliver relearns fast (rate 0.5, no noise on it): halfway to 3 m.
  const cv::Mat1f expected = before + 0.5f * (3.0f - before);
  EXPECT_LT(cv::norm(a->background_range_m(), expected, cv::NORM_INF, rect_mask(size(), leg)),
            1e-5);
}

// A one-row component (a flickering horizontal edge) is accepted, but slivers hang on it only
// with min_attach_rows 1: by default (3) the leg under it is cut like any table leg.
TEST_F(Neighbourhood, SliversDoNotHangOnAOneRowComponent) {
  for (int min_attach_rows : {3}) {
    BackgroundModelConfig c;
    auto a = make_background_attention(c);
    for (int k = 0; k < 30; ++k) process(*a, scene(Pose::Identity(), {}), Pose::Identity());
    cv::Mat1f r = scene(Pose::Identity(), {});
    const cv::Rect edge(200, 40, 30, 1), leg(214, 41, 2, 10);
    r(edge).setTo(3.0f);
    r(leg).setTo(3.0f);
    const SaliencyMap s = process(*a, r, Pose::Identity());
    const BackgroundFrameCounts& last = a->stats().last;
    EXPECT_GT(mean_in(s.saliency, rect_mask(size(), edge)), 0.99);
    EXPECT_EQ(last.accepted_components, 1);
    if (min_attach_rows == 1) {
      EXPECT_EQ(last.slivers_attached, 20);
      EXPECT_EQ(last.accepted, 50);
      EXPECT_GT(mean_in(s.saliency, rect_mask(size(), leg)), 0.99);
    } else {
      EXPECT_EQ(last.slivers_attached, 0);
      EXPECT_EQ(last.slivers, 20);
      EXPECT_EQ(last.accepted, 30);
      EXPECT_EQ(mean_in(s.saliency, rect_mask(size(), leg)), 0.0);
    }
  }
}

// The flickering edge with a run three columns wide under it (leg tops side by side, not a
// sliver) is two rows tall: the leg below hangs on it with min_attach_rows 2, not by default.
TEST_F(Neighbourhood, SliversDoNotHangOnAnEdgeTwoRowsTallAtItsLegs) {
  for (int min_attach_rows : {3}) {
    SCOPED_TRACE(min_attach_rows);
    BackgroundModelConfig c;
    auto a = make_background_attention(c);
    for (int k = 0; k < 30; ++k) process(*a, scene(Pose::Identity(), {}), Pose::Identity());
    cv::Mat1f r = scene(Pose::Identity(), {});
    const cv::Rect edge(200, 40, 30, 1), tops(213, 41, 3, 1), leg(214, 42, 2, 10);
    r(edge).setTo(3.0f);
    r(tops).setTo(3.0f);
    r(leg).setTo(3.0f);
    const SaliencyMap s = process(*a, r, Pose::Identity());
    const BackgroundFrameCounts& last = a->stats().last;
    EXPECT_GT(mean_in(s.saliency, rect_mask(size(), edge)), 0.99);
    EXPECT_GT(mean_in(s.saliency, rect_mask(size(), tops)), 0.99);
    EXPECT_EQ(last.accepted_components, 1);
    if (min_attach_rows == 2) {
      EXPECT_EQ(last.slivers_attached, 20);
      EXPECT_GT(mean_in(s.saliency, rect_mask(size(), leg)), 0.99);
    } else {
      EXPECT_EQ(last.slivers_attached, 0);
      EXPECT_EQ(last.slivers, 20);
      EXPECT_EQ(mean_in(s.saliency, rect_mask(size(), leg)), 0.0);
    }
  }
}

// A sliver that hangs on an accepted component (a robot's 2-column mast on its body) is part of
// the object; with slivers_attach off it is cut like a table leg.
TEST_F(Neighbourhood, ThinPostOnAnObjectIsAttached) {
  for (bool attach : {true}) {
    BackgroundModelConfig c;
    auto a = make_background_attention(c);
    for (int k = 0; k < 30; ++k) process(*a, scene(Pose::Identity(), {}), Pose::Identity());
    cv::Mat1f r = scene(Pose::Identity(), {});
    const cv::Rect body(200, 40, 20, 10), mast(209, 32, 2, 8);
    r(body).setTo(3.0f);
    r(mast).setTo(3.0f);
    const SaliencyMap s = process(*a, r, Pose::Identity());
    const BackgroundFrameCounts& last = a->stats().last;
    EXPECT_GT(mean_in(s.saliency, rect_mask(size(), body)), 0.99);
    if (attach) {
      EXPECT_EQ(last.slivers_attached, 16);
      EXPECT_EQ(last.slivers, 0);
      EXPECT_EQ(last.accepted, 216);
      EXPECT_GT(mean_in(s.saliency, rect_mask(size(), mast)), 0.99);
    } else {
      EXPECT_EQ(last.slivers_attached, 0);
      EXPECT_EQ(last.slivers, 16);
      EXPECT_EQ(last.accepted, 200);
      EXPECT_EQ(mean_in(s.saliency, rect_mask(size(), mast)), 0.0);
    }
  }
}

// With motion compensation, a sliver touching an accepted object at another range is another
// surface (a thin post seen past the object's edge, behind it): it is cut like a table leg,
// while one at the object's range (the mast of ThinPostOnAnObjectIsAttached) hangs on it.
TEST_F(Neighbourhood, ThinPostBehindAnObjectIsNotAttachedWithMotionCompensation) {
  for (const float post_m : {3.0f, 4.0f}) {
    SCOPED_TRACE(post_m);
    BackgroundModelConfig c;
    c.motion_compensation = true;
    auto a = make_background_attention(c);
    for (int k = 0; k < 30; ++k) process(*a, scene(Pose::Identity(), {}), Pose::Identity());
    cv::Mat1f r = scene(Pose::Identity(), {});
    const cv::Rect body(200, 40, 20, 10), post(209, 32, 2, 8);
    r(body).setTo(3.0f);
    r(post).setTo(post_m);
    const SaliencyMap s = process(*a, r, Pose::Identity());
    const BackgroundFrameCounts& last = a->stats().last;
    EXPECT_GT(mean_in(s.saliency, rect_mask(size(), body)), 0.99);
    if (post_m == 3.0f) {
      EXPECT_EQ(last.slivers_attached, 16);
      EXPECT_GT(mean_in(s.saliency, rect_mask(size(), post)), 0.99);
    } else {
      EXPECT_EQ(last.slivers_attached, 0);
      EXPECT_EQ(last.slivers, 16);
      EXPECT_EQ(last.accepted, 200);
      EXPECT_EQ(mean_in(s.saliency, rect_mask(size(), post)), 0.0);
    }
  }
}

// Step 6 for a noise component (2 x 2 pixels at 3 m, in front of the wall at 5.7 m there): its
// mean learns at the default rate either way; its variance only with noise_teaches_variance.
// After 30 warm-up frames the rate is a = 1/31 and d = 3 - mean ~ -2.7 m: the variance becomes
// v + a (d^2 - v) ~ 7.3 / 31 (sigma 0.49 m, from 0.02).
TEST_F(Neighbourhood, NoiseComponentsLearnTheMeanNotTheVariance) {
  const cv::Rect speck(100, 20, 2, 2);
  const cv::Mat1b inside = rect_mask(size(), speck);
  for (bool teaches : {false}) {
    BackgroundModelConfig c;
    auto a = make_background_attention(c);
    for (int k = 0; k < 30; ++k) process(*a, scene(Pose::Identity(), {}), Pose::Identity());
    const cv::Mat1f mean_before = a->background_range_m();
    const cv::Mat1f sigma_before = a->background_sigma_m();
    cv::Mat1f r = scene(Pose::Identity(), {});
    r(speck).setTo(3.0f);
    const SaliencyMap s = process(*a, r, Pose::Identity());
    EXPECT_EQ(a->stats().last.noise, 4);
    EXPECT_EQ(mean_in(s.saliency, inside), 0.0);
    const cv::Mat1f expected_mean = mean_before + (3.0f - mean_before) / 31.0f;
    EXPECT_LT(cv::norm(a->background_range_m(), expected_mean, cv::NORM_INF, inside), 1e-5);
    if (teaches) {
      cv::Mat1f d = 3.0f - mean_before, v = sigma_before.mul(sigma_before);
      cv::Mat1f expected_sigma;
      cv::sqrt(v + (d.mul(d) - v) / 31.0f, expected_sigma);
      EXPECT_LT(cv::norm(a->background_sigma_m(), expected_sigma, cv::NORM_INF, inside), 1e-4);
      EXPECT_GT(mean_in(a->background_sigma_m(), inside), 0.45);
    } else {
      EXPECT_EQ(cv::norm(a->background_sigma_m(), sigma_before, cv::NORM_INF, inside), 0.0);
    }
  }
}

}  // namespace
}  // namespace fovea::attention
