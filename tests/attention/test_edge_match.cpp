// Step 2's edge match ("background-mc" on a still sensor): depth edges that unreported mount
// vibration moves by a pixel or two from line to line are background, on synthetic frames of
// the default 450 x 80 grid (a wall at 5 m, 12 mm range noise, identity odometry). Each test
// also runs "background" on the same frames, which has no edge match, to show that the frames
// are hard without it.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "fovea/attention/background_attention.hpp"
#include "synthetic.hpp"

namespace fovea::attention {
namespace {

using testing::add_noise;
using testing::default_grid;
using testing::Grid;
using testing::make_frame;
using testing::wall_range;

constexpr int kFrames = 40;
constexpr int kWarmup = 10;

class EdgeMatch : public ::testing::Test {
 protected:
  static std::unique_ptr<BackgroundAttention> make(bool compensate) {
    BackgroundModelConfig c;
    c.motion_compensation = compensate;
    return make_background_attention(c);
  }
  // This frame's shake, per row, in columns (yaw): smooth from line to line (a correlated
  // process sampled every line), up to 2 columns either way.
  void shake(std::vector<int>& cols) {
    std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);
    const double a = phase(rng);
    cols.resize(static_cast<std::size_t>(grid.height));
    for (int i = 0; i < grid.height; ++i) {
      cols[static_cast<std::size_t>(i)] =
          static_cast<int>(std::lround(2.0 * std::sin(a + 0.1 * i)));
    }
  }
  // The wall with a post (columns [200, 206), rows [15, 65)) and a table (rows [50, 56),
  // columns [260, 360)) at 2.5 m, each scan line seeing them shifted by that line's shake.
  cv::Mat1f shaken_scene(const std::vector<int>& cols) {
    cv::Mat1f r = wall_range(grid, 5.0, Pose::Identity());
    for (int i = 0; i < grid.height; ++i) {
      const int dc = cols[static_cast<std::size_t>(i)];
      for (int j = 0; j < grid.width; ++j) {
        const int c = j - dc;
        const bool post = c >= 200 && c < 206 && i >= 15 && i < 65;
        const bool table = c >= 260 && c < 360 && i >= 50 && i < 56;
        if (post || table) r(i, j) = 2.5f;
      }
    }
    add_noise(r, rng, 0.012);
    return r;
  }

  Grid grid = default_grid();
  std::mt19937 rng{17};
};

// A shaking mount over a static scene: the vertical edges of the post and of the table move by
// up to two columns from line to line. The heuristics without the edge match halt the pixels
// the edges move onto and accept them as objects; with it, less than a tenth of that is salient
// (what is left: pixels whose first frame saw the other surface of an edge; their held model
// keeps it).
TEST_F(EdgeMatch, ShakenDepthEdgesAreNotSalient) {
  auto compensated = make(true);
  auto plain = make(false);
  int salient_compensated = 0, salient_plain = 0, matched = 0;
  std::vector<int> cols;
  for (int k = 0; k < kFrames; ++k) {
    shake(cols);
    const Frame f =
        make_frame(grid, static_cast<std::uint64_t>(k), shaken_scene(cols), Pose::Identity());
    const SaliencyMap a = compensated->process(f);
    const SaliencyMap b = plain->process(f);
    if (k < kWarmup) continue;
    salient_compensated += cv::countNonZero(a.saliency > 0.0f);
    salient_plain += cv::countNonZero(b.saliency > 0.0f);
    matched += compensated->stats().last.edge_matches;
    EXPECT_EQ(plain->stats().last.edge_matches, 0) << k;
  }
  EXPECT_GT(matched, 100 * (kFrames - kWarmup));  // the edges did move onto other pixels
  EXPECT_GT(salient_plain, 100 * (kFrames - kWarmup));
  EXPECT_LT(10 * salient_compensated, salient_plain);
}

// A box 2 m away crossing the shaking scene at 2 columns per frame, from frame 20, passing
// over the post and its edges: most of its pixels are salient on every frame, while the shaken
// edges elsewhere are a tenth of what they are without the edge match.
TEST_F(EdgeMatch, ObjectCrossingShakenEdgesIsFound) {
  auto compensated = make(true);
  auto plain = make(false);
  int elsewhere_compensated = 0, elsewhere_plain = 0;
  std::vector<int> cols;
  for (int k = 0; k < kFrames + 10; ++k) {
    shake(cols);
    cv::Mat1f r = shaken_scene(cols);
    const cv::Rect box(170 + 2 * (k - 20), 30, 14, 14);
    if (k >= 20) r(box).setTo(2.0f);
    const Frame f = make_frame(grid, static_cast<std::uint64_t>(k), r, Pose::Identity());
    const SaliencyMap a = compensated->process(f);
    const SaliencyMap b = plain->process(f);
    if (k < 22) continue;
    const int on_box = cv::countNonZero(a.saliency(box) > 0.0f);
    EXPECT_GE(on_box, box.area() * 3 / 4) << k;
    elsewhere_compensated += cv::countNonZero(a.saliency > 0.0f) - on_box;
    elsewhere_plain +=
        cv::countNonZero(b.saliency > 0.0f) - cv::countNonZero(b.saliency(box) > 0.0f);
  }
  EXPECT_LT(10 * elsewhere_compensated, elsewhere_plain);
}

// A floor is no depth edge: a surface whose range steps evenly from row to row (0.3 m here, as
// a floor seen at grazing incidence) does not explain an object whose range matches the row
// below: an object standing on it, 0.25 m nearer than the floor of its own rows, is found.
TEST_F(EdgeMatch, EvenRowStepsDoNotExplainAnObjectOnThem) {
  auto a = make(true);
  const auto floor = [&] {
    cv::Mat1f r(grid.height, grid.width);
    for (int i = 0; i < grid.height; ++i) r.row(i).setTo(2.0f + 0.3f * static_cast<float>(80 - i));
    return r;
  };
  int found = 0;
  for (int k = 0; k < 30; ++k) {
    cv::Mat1f r = floor();
    const cv::Rect object(150 + 3 * (k - 15), 50, 12, 10);
    if (k >= 15) {
      for (int i = object.y; i < object.y + object.height; ++i) {
        r(cv::Rect(object.x, i, object.width, 1)).setTo(r(i, 0) - 0.25f);
      }
    }
    add_noise(r, rng, 0.012);
    const SaliencyMap map =
        a->process(make_frame(grid, static_cast<std::uint64_t>(k), r, Pose::Identity()));
    if (k < 17) continue;
    found += cv::countNonZero(map.saliency(object) > 0.0f);
    EXPECT_EQ(a->stats().last.edge_matches, 0) << k;
  }
  EXPECT_GE(found, 13 * 120 * 3 / 4);
}

// Pitch: a mount that vibrates about its pitch axis moves every horizontal depth edge across a
// row boundary (rows are about 4 times coarser than columns). Here every odd frame sees the
// scene one row up or down (drawn at random), every even frame at rest: the top and bottom
// edges of the table, and a shelf only one row thick, whose shift leaves a closer row and a
// farther row one above the other. Matched across the row, less than a tenth of what
// "background" marks is salient, on the shelf too.
TEST_F(EdgeMatch, EdgesMovedAcrossARowAreNotSalient) {
  auto compensated = make(true);
  auto plain = make(false);
  const cv::Rect shelf(60, 30, 100, 1);
  std::bernoulli_distribution up(0.5);
  int salient_compensated = 0, salient_plain = 0, shelf_compensated = 0, shelf_plain = 0;
  const std::vector<int> still(static_cast<std::size_t>(grid.height), 0);
  for (int k = 0; k < kFrames; ++k) {
    const int rows = k % 2 == 0 ? 0 : (up(rng) ? 1 : -1);
    cv::Mat1f scene = wall_range(grid, 5.0, Pose::Identity());
    scene(cv::Rect(260, 50, 100, 6)).setTo(2.5f);
    scene(shelf).setTo(3.0f);
    // Row i sees what row i + rows sees at rest (the wall beyond the grid's edge).
    cv::Mat1f r = wall_range(grid, 5.0, Pose::Identity());
    for (int i = 0; i < grid.height; ++i) {
      const int from = i + rows;
      if (from >= 0 && from < grid.height) scene.row(from).copyTo(r.row(i));
    }
    add_noise(r, rng, 0.012);
    const Frame f = make_frame(grid, static_cast<std::uint64_t>(k), r, Pose::Identity());
    const SaliencyMap a = compensated->process(f);
    const SaliencyMap b = plain->process(f);
    if (k < kWarmup) continue;
    salient_compensated += cv::countNonZero(a.saliency > 0.0f);
    salient_plain += cv::countNonZero(b.saliency > 0.0f);
    const cv::Rect around(shelf.x, shelf.y - 1, shelf.width, 3);
    shelf_compensated += cv::countNonZero(a.saliency(around) > 0.0f);
    shelf_plain += cv::countNonZero(b.saliency(around) > 0.0f);
  }
  EXPECT_GT(salient_plain, 50 * (kFrames - kWarmup) / 2);  // the odd frames are hard
  EXPECT_LT(10 * salient_compensated, salient_plain);
  EXPECT_GT(shelf_plain, 0);
  EXPECT_LT(10 * shelf_compensated, shelf_plain);
}

// The match across a row is for a moment's shift, not a new position: a box in view from the
// first frame (learnt as background) that rises by one row and stays there is explained on the
// frame it moves (its new top row matches the box's model below it), and is salient from the
// next frame on, when the same pixels deviate again.
TEST_F(EdgeMatch, SurfaceStayingARowAwayIsFound) {
  auto a = make(true);
  const cv::Rect before(200, 40, 20, 8);
  const cv::Rect after(200, 39, 20, 1);  // the row the box moved onto
  int found = 0;
  for (int k = 0; k < 30; ++k) {
    cv::Mat1f r = wall_range(grid, 5.0, Pose::Identity());
    r(k < 20 ? before : cv::Rect(200, 39, 20, 8)).setTo(2.0f);
    add_noise(r, rng, 0.012);
    const SaliencyMap map =
        a->process(make_frame(grid, static_cast<std::uint64_t>(k), r, Pose::Identity()));
    if (k == 20) {
      EXPECT_EQ(cv::countNonZero(map.saliency(after) > 0.0f), 0);
      EXPECT_GE(a->stats().last.edge_matches, after.width);
    }
    if (k >= 21) found += cv::countNonZero(map.saliency(after) > 0.0f);
  }
  EXPECT_GE(found, 9 * after.width * 3 / 4);
}

}  // namespace
}  // namespace fovea::attention
