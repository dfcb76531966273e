// Zoom refinement: edge hints in the planner, and the EdgeRefiner that measures them
// in a zoomed frame; reaches (widening along the object) on both sides. Synthetic frames on the
// default scanner's uniform grid (80 rows, 0.78125 deg apart): a wall at 10 m, an object at 5 m on
// rows 30..39, columns 20..50.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "fovea/core/errors.hpp"
#include "fovea/core/frame.hpp"
#include "fovea/core/saliency.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/core/units.hpp"
#include "fovea/planner/edge_refiner.hpp"
#include "fovea/planner/planner.hpp"

namespace fovea::planner {
namespace {

constexpr int kRows = 80, kCols = 90;
constexpr float kWall = 10.0f, kObject = 5.0f;

std::vector<double> uniform_rows(const ScanGeometry& g) {
  std::vector<double> el;
  for (int i = 0; i < kRows; ++i) el.push_back(g.uniform_elevation_rad(i, kRows));
  return el;
}

SaliencyMap object_map(const ScanGeometry& g, std::uint64_t frame = 6) {
  SaliencyMap map;
  map.frame = frame;
  map.saliency = cv::Mat1f(kRows, kCols, 0.0f);
  map.saliency(cv::Range(30, 40), cv::Range(20, 51)).setTo(1.0f);
  map.row_elevation_rad = uniform_rows(g);
  return map;
}

// A frame with rows at `el`: the object (range kObject) where bottom <= elevation <= top and
// col0 <= column <= col1, the wall elsewhere; `below` (if > 0) is the range under the object.
Frame scene_frame(const std::vector<double>& el, double top, double bottom, int col0, int col1,
                  float below = 0.0f) {
  Frame f;
  f.row_elevation_rad = el;
  const int rows = static_cast<int>(el.size());
  for (int c = 0; c < kCols; ++c) f.col_azimuth_rad.push_back(deg_to_rad(45.0 - c * 1.0));
  f.range_m = cv::Mat1f(rows, kCols, kWall);
  f.valid = cv::Mat1b(rows, kCols, std::uint8_t{255});
  f.intensity = cv::Mat1f(rows, kCols, 0.5f);
  for (int r = 0; r < rows; ++r) {
    const double e = el[static_cast<std::size_t>(r)];
    for (int c = col0; c <= col1; ++c) {
      if (e <= top && e >= bottom) f.range_m(r, c) = kObject;
      if (below > 0.0f && e < bottom) f.range_m(r, c) = below;
    }
  }
  return f;
}

// The uniform frame of object_map: the object's true edges `top` and `bottom` lie between row
// 29 and 30 and between rows 39 and 40.
Frame uniform_frame(const ScanGeometry& g, double top, double bottom, float below = 0.0f) {
  Frame f = scene_frame(uniform_rows(g), top, bottom, 20, 50, below);
  f.number = 6;
  f.kind = FrameKind::uniform;
  return f;
}

// A zoomed frame planned from uniform frame 6: 80 lines evenly from `from` to `to` (radians).
Frame zoomed_frame(double from, double to, double top, double bottom, int shift,
                   float below = 0.0f) {
  std::vector<double> el;
  for (int i = 0; i < kRows; ++i) el.push_back(from + (to - from) * i / (kRows - 1));
  Frame f = scene_frame(el, top, bottom, 20 + shift, 50 + shift, below);
  f.number = 9;
  f.kind = FrameKind::zoomed;
  f.plan.kind = FrameKind::zoomed;
  f.plan.elevation_rad = el;
  f.plan.source_uniform_frame = 6;
  return f;
}

// The edges of the test object: 0.3 deg above row 30, 0.5 deg below row 39.
struct Edges {
  double top, bottom, from, to;
};
Edges edges(const ScanGeometry& g) {
  const std::vector<double> el = uniform_rows(g);
  return {el[30] + deg_to_rad(0.3), el[39] - deg_to_rad(0.5), el[28], el[41]};
}

const EdgeHint* find_hint(const std::vector<EdgeHint>& hints, double inner, double outer) {
  for (const EdgeHint& h : hints) {
    if (std::abs(h.inner_row_rad - inner) < 1e-12 && std::abs(h.outer_row_rad - outer) < 1e-12) {
      return &h;
    }
  }
  return nullptr;
}

// A refiner (threshold 0.3) that has seen `uniform` with object_map's saliency.
EdgeRefiner after_uniform(const RefineConfig& config, const Frame& uniform) {
  EdgeRefiner refiner(config, 0.3);
  refiner.observe_uniform(uniform, object_map(ScanGeometry{}));
  return refiner;
}

// The same, then `zoomed`.
EdgeRefiner observed(const RefineConfig& config, const Frame& uniform, const Frame& zoomed) {
  EdgeRefiner refiner = after_uniform(config, uniform);
  refiner.observe_zoomed(zoomed);
  return refiner;
}

TEST(EdgeRefiner, ZoomedLinesLocateBothEdgesOfAnObjectThatMovedSideways) {
  const ScanGeometry g;
  const std::vector<double> el = uniform_rows(g);
  const Edges e = edges(g);
  RefineConfig config;
  EdgeRefiner refiner = after_uniform(config, uniform_frame(g, e.top, e.bottom));
  const Frame z = zoomed_frame(e.from, e.to, e.top, e.bottom, 2);  // 2 columns to the side
  refiner.observe_zoomed(z);
  const double line_step = (e.from - e.to) / (kRows - 1);
  const double margin = deg_to_rad(config.margin_deg);

  const EdgeHint* top = find_hint(refiner.hints(), el[30], el[29]);
  ASSERT_NE(top, nullptr);
  EXPECT_GE(top->bound_rad, e.top + margin);  // covers the edge
  EXPECT_LE(top->bound_rad, e.top + line_step + margin + 1e-12);
  const EdgeHint* bottom = find_hint(refiner.hints(), el[39], el[40]);
  ASSERT_NE(bottom, nullptr);
  EXPECT_LE(bottom->bound_rad, e.bottom - margin);
  EXPECT_GE(bottom->bound_rad, e.bottom - line_step - margin - 1e-12);
  // Both bounds are tighter than the planner's default: the cell boundary plus 0.4 deg.
  EXPECT_LT(top->bound_rad, 0.5 * (el[29] + el[30]) + deg_to_rad(0.4));
  EXPECT_GT(bottom->bound_rad, 0.5 * (el[39] + el[40]) - deg_to_rad(0.4));
}

// `f` scanned from `start_s`, 40 ms long (mid-time start_s + 0.02).
Frame at_time(Frame f, double start_s) {
  f.start_time_s = start_s;
  f.end_time_s = start_s + 0.04;
  return f;
}

// The test object's uniform frame, then its zoomed frame scanned from 1.0 s: the top edge's
// hint (rows 30 / 29), or nullptr.
const EdgeHint* first_top_hint(EdgeRefiner& refiner, const ScanGeometry& g) {
  const Edges e = edges(g);
  const std::vector<double> el = uniform_rows(g);
  refiner.observe_uniform(uniform_frame(g, e.top, e.bottom), object_map(g));
  refiner.observe_zoomed(at_time(zoomed_frame(e.from, e.to, e.top, e.bottom, 0), 1.0));
  return find_hint(refiner.hints(), el[30], el[29]);
}

TEST(EdgeRefiner, AnEdgeThatMovesOutwardsGetsItsRate) {
  const ScanGeometry g;
  const std::vector<double> el = uniform_rows(g);
  const Edges e = edges(g);
  EdgeRefiner refiner(RefineConfig{}, 0.3);
  const EdgeHint* first = first_top_hint(refiner, g);
  ASSERT_NE(first, nullptr);
  EXPECT_DOUBLE_EQ(first->time_s, 1.02) << "the zoomed frame's mid-time";
  EXPECT_EQ(first->rate_rad_s, 0.0) << "nothing measured before";
  const double first_bound = first->bound_rad;

  // The next zoomed frame, 80 ms later (same source map, for simplicity), sees the top edge
  // 0.25 deg higher and the bottom edge 0.1 deg higher (moved inwards, by less than
  // inward_min_rows: 0.3 rows are 0.23 deg).
  const double risen = e.top + deg_to_rad(0.25);
  const double bottom_risen = e.bottom + deg_to_rad(0.1);
  refiner.observe_zoomed(at_time(zoomed_frame(e.from, e.to, risen, bottom_risen, 0), 1.08));
  const double line_step = (e.from - e.to) / (kRows - 1);
  const double margin = deg_to_rad(RefineConfig{}.margin_deg);
  const EdgeHint* second = find_hint(refiner.hints(), el[30], el[29]);
  ASSERT_NE(second, nullptr);
  EXPECT_GE(second->bound_rad, risen + margin - 1e-12) << "the bound is the measurement";
  EXPECT_LE(second->bound_rad, risen + line_step + margin + 1e-12);
  EXPECT_NEAR(second->rate_rad_s, (second->bound_rad - first_bound) / 0.08, 1e-9);
  EXPECT_NEAR(second->rate_rad_s, deg_to_rad(0.25) / 0.08, line_step / 0.08 + 1e-9);
  const EdgeHint* bottom = find_hint(refiner.hints(), el[39], el[40]);
  ASSERT_NE(bottom, nullptr);
  EXPECT_EQ(bottom->rate_rad_s, 0.0) << "an inward move within the lines' jitter is not led";

  // An unchanged edge: no rate.
  refiner.observe_zoomed(at_time(zoomed_frame(e.from, e.to, risen, bottom_risen, 0), 1.16));
  ASSERT_NE(find_hint(refiner.hints(), el[30], el[29]), nullptr);
  EXPECT_EQ(find_hint(refiner.hints(), el[30], el[29])->rate_rad_s, 0.0);
}

TEST(EdgeRefiner, TheRateFollowsAnEdgeAcrossARow) {
  // The top edge 0.3 deg above row 30 in the first zoomed frame; by the next uniform frame it
  // has crossed row 29 (run rows 29..39), and the zoomed frame from that one finds it 0.1 deg
  // above row 29: measured on other rows, within one row of the first bound.
  const ScanGeometry g;
  const std::vector<double> el = uniform_rows(g);
  const Edges e = edges(g);
  EdgeRefiner refiner(RefineConfig{}, 0.3);
  const EdgeHint* first = first_top_hint(refiner, g);
  ASSERT_NE(first, nullptr);
  const double first_bound = first->bound_rad;

  const double crossed = el[29] + deg_to_rad(0.1);
  SaliencyMap map = object_map(g, 8);
  map.saliency.row(29).colRange(20, 51).setTo(1.0f);
  Frame uniform = uniform_frame(g, crossed, e.bottom);
  uniform.number = 8;
  refiner.observe_uniform(uniform, map);
  Frame zoomed = zoomed_frame(el[27], e.to, crossed, e.bottom, 0);
  zoomed.plan.source_uniform_frame = 8;
  refiner.observe_zoomed(at_time(zoomed, 1.08));
  const EdgeHint* second = find_hint(refiner.hints(), el[29], el[28]);
  ASSERT_NE(second, nullptr);
  ASSERT_LE(second->bound_rad - first_bound, el[28] - el[29]) << "the test needs them a row apart";
  EXPECT_NEAR(second->rate_rad_s, (second->bound_rad - first_bound) / 0.08, 1e-9);
  EXPECT_GT(second->rate_rad_s, 0.0);
}

TEST(EdgeRefiner, AnEdgeWithoutADepthStepKeepsTheMargin) {
  // Under the object a floor at the object's own range (as under a robot's wheels): the row
  // below sees "the object" too, so the bottom edge cannot be told; the top edge still is.
  const ScanGeometry g;
  const std::vector<double> el = uniform_rows(g);
  const Edges e = edges(g);
  const EdgeRefiner refiner =
      observed(RefineConfig{}, uniform_frame(g, e.top, e.bottom, kObject + 0.05f),
               zoomed_frame(e.from, e.to, e.top, e.bottom, 0, kObject + 0.05f));
  EXPECT_NE(find_hint(refiner.hints(), el[30], el[29]), nullptr);
  EXPECT_EQ(find_hint(refiner.hints(), el[39], el[40]), nullptr);
}

TEST(EdgeRefiner, NoHintsWhenTheZoomedFrameCannotTell) {
  const ScanGeometry g;
  const Edges e = edges(g);
  EdgeRefiner refiner = after_uniform(RefineConfig{}, uniform_frame(g, e.top, e.bottom));
  const Frame good = zoomed_frame(e.from, e.to, e.top, e.bottom, 0);
  refiner.observe_zoomed(good);
  ASSERT_EQ(refiner.hints().size(), 2u);

  Frame moved = zoomed_frame(e.from, e.to, e.top, e.bottom, 36);  // beyond the search window
  refiner.observe_zoomed(moved);
  EXPECT_TRUE(refiner.hints().empty()) << "the object left the window";

  Frame fallback = good;
  fallback.plan_fallback = true;
  refiner.observe_zoomed(good);
  refiner.observe_zoomed(fallback);
  EXPECT_TRUE(refiner.hints().empty()) << "scanned uniform";

  Frame unknown = good;
  unknown.plan.source_uniform_frame = 4;  // never observed
  refiner.observe_zoomed(unknown);
  EXPECT_TRUE(refiner.hints().empty()) << "unknown source map";

  Frame narrow = zoomed_frame(e.from, e.to, e.top, e.bottom, 0);
  narrow.range_m = narrow.range_m.colRange(0, 60).clone();
  narrow.valid = narrow.valid.colRange(0, 60).clone();
  refiner.observe_zoomed(narrow);
  EXPECT_TRUE(refiner.hints().empty()) << "wrong width";

  // Lines as sparse as the uniform rows: no better than the map.
  const std::vector<double> el = uniform_rows(g);
  Frame sparse = scene_frame(el, e.top, e.bottom, 20, 50);
  sparse.kind = FrameKind::zoomed;
  sparse.plan.source_uniform_frame = 6;
  refiner.observe_zoomed(sparse);
  EXPECT_TRUE(refiner.hints().empty()) << "lines too sparse";
}

TEST(EdgeRefiner, AWalkThatRunsOutOfLinesProbesBeyondTheLastLine) {
  // The zoomed frame's top line 0.2 deg above row 30, under the object's top (0.3 deg above):
  // the object is seen up to the last line, so its edge lies beyond; the hint is that line plus
  // probe_lines line spacings plus the margin.
  const ScanGeometry g;
  const std::vector<double> el = uniform_rows(g);
  const Edges e = edges(g);
  RefineConfig config;
  EdgeRefiner refiner = after_uniform(config, uniform_frame(g, e.top, e.bottom));
  const double from = el[30] + deg_to_rad(0.2);
  const Frame z = zoomed_frame(from, e.to, e.top, e.bottom, 0);
  refiner.observe_zoomed(z);
  const double line_step = (from - e.to) / (kRows - 1);
  const EdgeHint* probe = find_hint(refiner.hints(), el[30], el[29]);
  ASSERT_NE(probe, nullptr);
  EXPECT_NEAR(probe->bound_rad,
              from + config.probe_lines * line_step + deg_to_rad(config.margin_deg), 1e-9);
  EXPECT_NE(find_hint(refiner.hints(), el[39], el[40]), nullptr) << "the bottom edge measured";

  // Two line spacings: the probe goes further.
  config.probe_lines = 2.0;
  const EdgeRefiner further = observed(config, uniform_frame(g, e.top, e.bottom), z);
  ASSERT_NE(find_hint(further.hints(), el[30], el[29]), nullptr);
  EXPECT_NEAR(find_hint(further.hints(), el[30], el[29])->bound_rad, probe->bound_rad + line_step,
              1e-9);

  // Out of lines at or inside the end row: nothing says where the edge is, no probe.
  const EdgeRefiner inside =
      observed(RefineConfig{}, uniform_frame(g, e.top, e.bottom),
               zoomed_frame(el[30] - deg_to_rad(0.05), e.to, e.top, e.bottom, 0));
  EXPECT_EQ(find_hint(inside.hints(), el[30], el[29]), nullptr);
}

TEST(EdgeRefiner, AnEdgeThatMovesInwardsFarEnoughIsLedInwards) {
  // The bottom edge 0.5 deg higher (inwards) 80 ms later: more than 0.3 rows, a negative rate.
  const ScanGeometry g;
  const std::vector<double> el = uniform_rows(g);
  const Edges e = edges(g);
  const double risen = e.bottom + deg_to_rad(0.5);
  {
    RefineConfig config;
    EdgeRefiner refiner = after_uniform(config, uniform_frame(g, e.top, e.bottom));
    refiner.observe_zoomed(at_time(zoomed_frame(e.from, e.to, e.top, e.bottom, 0), 1.0));
    const EdgeHint* first = find_hint(refiner.hints(), el[39], el[40]);
    ASSERT_NE(first, nullptr);
    const double first_bound = first->bound_rad;
    refiner.observe_zoomed(at_time(zoomed_frame(e.from, e.to, e.top, risen, 0), 1.08));
    const EdgeHint* second = find_hint(refiner.hints(), el[39], el[40]);
    ASSERT_NE(second, nullptr);
    EXPECT_LT(second->rate_rad_s, 0.0);
    // Outwards for a bottom edge is down: the bound rose, so the rate is its rise, negated.
    EXPECT_NEAR(second->rate_rad_s, -(second->bound_rad - first_bound) / 0.08, 1e-9);
  }
}

TEST(EdgeRefiner, ATopEndWhoseNextRowGrazesTheObjectIsWalkedPastIt) {
  // The object's top 0.01 deg above row 29: row 29's beam sees it, but row 29 is not salient
  // (the map's run is rows 30..39), so the end has a reach and no depth step at row 29. The
  // walk goes on past row 29, to half a row beyond it, and the first line off the object above
  // row 29 is the bound.
  const ScanGeometry g;
  const std::vector<double> el = uniform_rows(g);
  const Edges e = edges(g);
  const double top = el[29] + deg_to_rad(0.01);
  RefineConfig config;
  EdgeRefiner refiner = after_uniform(config, uniform_frame(g, top, e.bottom));
  ASSERT_FALSE(refiner.reaches().empty()) << "the test needs a reach at the top";
  const Frame z = zoomed_frame(el[27], e.to, top, e.bottom, 0);
  refiner.observe_zoomed(z);
  const double line_step = (el[27] - e.to) / (kRows - 1);
  const EdgeHint* hint = find_hint(refiner.hints(), el[30], el[29]);
  ASSERT_NE(hint, nullptr);
  EXPECT_GE(hint->bound_rad, top + deg_to_rad(config.margin_deg));
  EXPECT_LE(hint->bound_rad, top + line_step + deg_to_rad(config.margin_deg) + 1e-12);
}

// Zoomed lines `spacing_deg` apart, the line nearest row 30 lying `above` degrees above it.
Frame zoomed_about_row_30(const ScanGeometry& g, double above, double top, double bottom,
                          double spacing_deg = 0.128) {
  const double spacing = deg_to_rad(spacing_deg);
  const double from = uniform_rows(g)[30] + deg_to_rad(above) + 10 * spacing;
  return zoomed_frame(from, from - (kRows - 1) * spacing, top, bottom, 0);
}

TEST(EdgeRefiner, AGrazedEndRowStartsTheWalkAtTheLineInwards) {
  const ScanGeometry g;
  const std::vector<double> el = uniform_rows(g);
  const Edges e = edges(g);
  // The object's top 0.005 deg above row 30: the row sees it, the line 0.04 deg above the row
  // (the nearest) does not, the next one down (0.088 deg below the row) does.
  const double top = el[30] + deg_to_rad(0.005);
  RefineConfig config;
  const EdgeRefiner refiner = observed(config, uniform_frame(g, top, e.bottom),
                                       zoomed_about_row_30(g, 0.04, top, e.bottom));
  const EdgeHint* hint = find_hint(refiner.hints(), el[30], el[29]);
  ASSERT_NE(hint, nullptr) << "the walk started at the line inwards";
  EXPECT_NEAR(hint->bound_rad, el[30] + deg_to_rad(0.04 + config.margin_deg), 1e-9)
      << "the first line off the object, plus the margin";

  // A nearest line at the row (0.008 deg above it) that does not see the object says the
  // row's evidence does not hold there: no hint.
  const double grazing = el[30] + deg_to_rad(0.002);
  const EdgeRefiner at_row = observed(config, uniform_frame(g, grazing, e.bottom),
                                      zoomed_about_row_30(g, 0.008, grazing, e.bottom));
  EXPECT_EQ(find_hint(at_row.hints(), el[30], el[29]), nullptr);
  EXPECT_NE(find_hint(at_row.hints(), el[39], el[40]), nullptr) << "the bottom edge still";

  // The object moved down to 0.05 deg below row 30 by the zoomed frame: lines 0.06 deg apart at
  // +0.025 (the nearest), -0.035 and -0.095 deg about the row; the walk starts at -0.095 (sees
  // it) and its first line off, -0.035, is inside the row the uniform frame saw the object on:
  // no hint rather than a wrong one.
  const EdgeRefiner moved =
      observed(config, uniform_frame(g, top, e.bottom),
               zoomed_about_row_30(g, 0.025, el[30] - deg_to_rad(0.05), e.bottom, 0.06));
  EXPECT_EQ(find_hint(moved.hints(), el[30], el[29]), nullptr);
}

TEST(EdgeRefiner, AMapOfAnotherSizeIsNotRemembered) {
  const ScanGeometry g;
  const Edges e = edges(g);
  EdgeRefiner refiner(RefineConfig{}, 0.3);
  SaliencyMap map = object_map(g);
  map.saliency = map.saliency.colRange(0, 60).clone();
  refiner.observe_uniform(uniform_frame(g, e.top, e.bottom), map);
  refiner.observe_zoomed(zoomed_frame(e.from, e.to, e.top, e.bottom, 0));
  EXPECT_TRUE(refiner.hints().empty());
}

TEST(EdgeRefiner, ValidateNamesTheField) {
  RefineConfig c;
  c.range_tolerance_m = 0.0;
  try {
    EdgeRefiner refiner(c, 0.3);
    FAIL() << "accepted range_tolerance_m = 0";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "loop.refine.range_tolerance_m");
  }
  c = RefineConfig{};
  c.search_deg = -1.0;
  EXPECT_THROW(c.validate(), ConfigError);
  c = RefineConfig{};
  c.min_column_share = 1.5;
  EXPECT_THROW(c.validate(), ConfigError);
  c = RefineConfig{};
  c.inward_min_rows = -0.1;
  EXPECT_THROW(c.validate(), ConfigError);
  c = RefineConfig{};
  c.probe_lines = std::nan("");
  try {
    c.validate();
    FAIL() << "accepted probe_lines = NaN";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "loop.refine.probe_lines");
  }
  EXPECT_THROW(EdgeRefiner(RefineConfig{}, 0.0), ConfigError);
}

// "wta" or "multi", the multi planner keeping no lines outside its regions (one band either way).
PlannerConfig config_for(const char* algorithm) {
  PlannerConfig config;
  config.algorithm = algorithm;
  config.multi.min_outside_share = 0.0;
  return config;
}

// A short salient run (rows 30..33, 3.1 deg: too short for 80 lines at the optical
// resolution) on an unsalient rest of the same object (rows 34..39 at the same range), as a
// manipulator's moving arm on its turret.
SaliencyMap arm_map(const ScanGeometry& g) {
  SaliencyMap map = object_map(g);
  map.saliency.setTo(0.0f);
  map.saliency(cv::Range(30, 34), cv::Range(20, 51)).setTo(1.0f);
  return map;
}

TEST(EdgeRefiner, AReachFollowsTheUnsalientRestOfTheObject) {
  const ScanGeometry g;
  const std::vector<double> el = uniform_rows(g);
  const Edges e = edges(g);  // the object spans rows 30..39
  const double half_row = 0.5 * (el[0] - el[1]);
  const SaliencyMap map = arm_map(g);
  EdgeRefiner refiner(RefineConfig{}, 0.3);
  refiner.observe_uniform(uniform_frame(g, e.top, e.bottom), map);
  // The bottom end goes on down to row 39; the top end has a depth step (no reach, an end to
  // refine instead).
  ASSERT_EQ(refiner.reaches().size(), 1u);
  const EdgeHint& reach = refiner.reaches().front();
  EXPECT_NEAR(reach.inner_row_rad, el[33], 1e-12);
  EXPECT_NEAR(reach.outer_row_rad, el[34], 1e-12);
  EXPECT_NEAR(reach.bound_rad, el[39] - half_row, 1e-9);

  // A floor under the object at its range minus 1 m: the reach stops at the object's end.
  refiner.observe_uniform(uniform_frame(g, e.top, e.bottom, kObject - 1.0f), map);
  ASSERT_EQ(refiner.reaches().size(), 1u);
  EXPECT_NEAR(refiner.reaches().front().bound_rad, el[39] - half_row, 1e-9);

  // Each uniform frame replaces the reaches: the whole object salient leaves none.
  refiner.observe_uniform(uniform_frame(g, e.top, e.bottom), object_map(g));
  EXPECT_TRUE(refiner.reaches().empty());
}

// The planner side of the reach: a band too short for its lines grows into it first.
TEST(EdgeHints, ABandTooShortForItsLinesGrowsAlongItsReachFirst) {
  const ScanGeometry g;
  const std::vector<double> el = uniform_rows(g);
  const double half_row = 0.5 * (el[0] - el[1]);
  const double needed = g.lines_per_frame() * deg_to_rad(g.config().optical_resolution_deg);
  for (const char* algorithm : {"wta", "multi"}) {
    SCOPED_TRACE(algorithm);
    const PlannerConfig config = config_for(algorithm);
    const auto planner = make_planner(config);
    const double margin = deg_to_rad(config.wta.margin_deg);
    const double top = 0.5 * (el[29] + el[30]) + margin;
    const double bottom = 0.5 * (el[33] + el[34]) - margin;
    ASSERT_LT(top - bottom, needed) << "the test needs a band the optical resolution widens";

    // Without a reach: widened about its centre, half of it above the arm.
    const PlanResult plain = planner->plan(arm_map(g), g, 1, PlanContext{});
    ASSERT_EQ(plain.regions.size(), 1u);
    EXPECT_NEAR(plain.regions[0].top_rad, 0.5 * (top + bottom) + 0.5 * needed, 1e-9);

    // Reaching down to row 39: the top stays, the band grows down.
    PlanContext context;
    context.reach_hints = {EdgeHint{el[33], el[34], el[39] - half_row},
                           EdgeHint{el[31], el[32], el[0]}};  // another row pair: ignored
    const PlanResult grown = planner->plan(arm_map(g), g, 2, context);
    ASSERT_EQ(grown.regions.size(), 1u);
    EXPECT_NEAR(grown.regions[0].top_rad, top, 1e-9);
    EXPECT_NEAR(grown.regions[0].bottom_rad, top - needed, 1e-9);
    EXPECT_FALSE(check_plan(grown.plan, g).has_value());
    for (double line : grown.plan.elevation_rad) {
      EXPECT_LE(line, top + 1e-9);
      EXPECT_GE(line, top - needed - 1e-9);
    }

    // A reach shorter than the shortfall is taken whole, and the rest is widened about the
    // centre.
    const double short_reach = deg_to_rad(1.0);
    const double rest = needed - (top - bottom) - short_reach;
    context.reach_hints = {EdgeHint{el[33], el[34], bottom - short_reach}};
    const PlanResult part = planner->plan(arm_map(g), g, 3, context);
    ASSERT_EQ(part.regions.size(), 1u);
    EXPECT_NEAR(part.regions[0].bottom_rad, bottom - short_reach - 0.5 * rest, 1e-9);
    EXPECT_NEAR(part.regions[0].top_rad, top + 0.5 * rest, 1e-9);

    // A band long enough for its lines is not moved by a reach.
    const SaliencyMap whole = object_map(g);
    context.reach_hints = {EdgeHint{el[39], el[40], el[60]}};
    const PlanResult long_band = planner->plan(whole, g, 4, context);
    const PlanResult long_plain = planner->plan(whole, g, 5, PlanContext{});
    ASSERT_EQ(long_band.regions.size(), 1u);
    EXPECT_NEAR(long_band.regions[0].bottom_rad, long_plain.regions[0].bottom_rad, 1e-12);
    EXPECT_NEAR(long_band.regions[0].top_rad, long_plain.regions[0].top_rad, 1e-12);
  }
}

// The planner side: a hint whose rows match the band's end replaces that end.
TEST(EdgeHints, AMatchingHintEndsTheBandThereAndOthersAreIgnored) {
  const ScanGeometry g;
  const std::vector<double> el = uniform_rows(g);
  const SaliencyMap map = object_map(g);
  for (const char* algorithm : {"wta", "multi"}) {
    SCOPED_TRACE(algorithm);
    const PlannerConfig config = config_for(algorithm);
    const auto planner = make_planner(config);
    const PlanResult plain = planner->plan(map, g, 1, PlanContext{});
    ASSERT_EQ(plain.regions.size(), 1u);
    const double margin = deg_to_rad(config.wta.margin_deg);
    EXPECT_NEAR(plain.regions[0].top_rad, 0.5 * (el[29] + el[30]) + margin, 1e-9);
    EXPECT_EQ(plain.refined_ends, 0);

    PlanContext context;
    const double top = el[30] + deg_to_rad(0.15), bottom = el[39] - deg_to_rad(0.2);
    context.edge_hints = {EdgeHint{el[30], el[29], top}, EdgeHint{el[39], el[40], bottom},
                          EdgeHint{el[31], el[30], el[30]}};  // another row pair: ignored
    const PlanResult hinted = planner->plan(map, g, 2, context);
    ASSERT_EQ(hinted.regions.size(), 1u);
    EXPECT_NEAR(hinted.regions[0].top_rad, top, 1e-9);
    EXPECT_NEAR(hinted.regions[0].bottom_rad, bottom, 1e-9);
    EXPECT_EQ(hinted.refined_ends, 2);
    EXPECT_FALSE(check_plan(hinted.plan, g).has_value());

    // A bound inside the end row's own elevation is not believed past the row itself.
    context.edge_hints = {EdgeHint{el[30], el[29], el[31]}};
    const PlanResult inside = planner->plan(map, g, 3, context);
    ASSERT_EQ(inside.regions.size(), 1u);
    EXPECT_NEAR(inside.regions[0].top_rad, el[30], 1e-9);
    EXPECT_EQ(inside.refined_ends, 1);
  }
}

// A hint measured on other rows (the edge crossed a row since) is taken where the map agrees
// with it, and a hint's rate carries its bound on to the plan's target time.
TEST(EdgeHints, AHintFromOtherRowsIsTakenWhereTheMapAgreesAndMovedOnByItsRate) {
  const ScanGeometry g;
  const std::vector<double> el = uniform_rows(g);
  const SaliencyMap map = object_map(g);  // rows 30..39
  for (const char* algorithm : {"wta", "multi"}) {
    SCOPED_TRACE(algorithm);
    const PlannerConfig config = config_for(algorithm);
    const auto planner = make_planner(config);
    const double margin = deg_to_rad(config.wta.margin_deg);
    const double fallback_top = 0.5 * (el[29] + el[30]) + margin;
    const double fallback_bottom = 0.5 * (el[39] + el[40]) - margin;

    // Measured on rows 31 / 30 (and 38 / 39), their bounds now beyond the end rows 30 and 39 and
    // inside the default ends: taken.
    PlanContext context;
    const double top = el[30] + deg_to_rad(0.2), bottom = el[39] - deg_to_rad(0.1);
    context.edge_hints = {EdgeHint{el[31], el[30], top}, EdgeHint{el[38], el[39], bottom}};
    const PlanResult taken = planner->plan(map, g, 1, context);
    ASSERT_EQ(taken.regions.size(), 1u);
    EXPECT_NEAR(taken.regions[0].top_rad, top, 1e-9);
    EXPECT_NEAR(taken.regions[0].bottom_rad, bottom, 1e-9);
    EXPECT_EQ(taken.refined_ends, 2);

    // Bounds the map disagrees with: inside the end row (the edge cannot be there, row 30 is
    // salient) or beyond the default end (no tighter than it): ignored.
    context.edge_hints = {EdgeHint{el[31], el[30], el[30] - deg_to_rad(0.1)},
                          EdgeHint{el[38], el[39], fallback_bottom - deg_to_rad(0.1)}};
    const PlanResult ignored = planner->plan(map, g, 2, context);
    ASSERT_EQ(ignored.regions.size(), 1u);
    EXPECT_NEAR(ignored.regions[0].top_rad, fallback_top, 1e-9);
    EXPECT_NEAR(ignored.regions[0].bottom_rad, fallback_bottom, 1e-9);
    EXPECT_EQ(ignored.refined_ends, 0);

    // A rate moves the bound outwards by rate x (target - measured); without a target time it
    // stays; never beyond the default end.
    const double rate = deg_to_rad(1.0);  // 1 deg/s
    context.edge_hints = {EdgeHint{el[30], el[29], top, 2.0, rate}};
    context.target_time_s = 2.1;
    const PlanResult led = planner->plan(map, g, 3, context);
    ASSERT_EQ(led.regions.size(), 1u);
    EXPECT_NEAR(led.regions[0].top_rad, top + 0.1 * rate, 1e-9);
    context.target_time_s.reset();
    const PlanResult unled = planner->plan(map, g, 4, context);
    EXPECT_NEAR(unled.regions[0].top_rad, top, 1e-9);
    context.target_time_s = 4.0;  // 2 s on: 2 deg, past the default end
    const PlanResult capped = planner->plan(map, g, 5, context);
    EXPECT_NEAR(capped.regions[0].top_rad, fallback_top, 1e-9);
    // A negative rate (an edge moving inwards) moves the bound inwards, never inside the end
    // row.
    context.edge_hints = {EdgeHint{el[30], el[29], top, 2.0, -rate}};
    context.target_time_s = 2.1;
    const PlanResult inwards = planner->plan(map, g, 7, context);
    EXPECT_NEAR(inwards.regions[0].top_rad, top - 0.1 * rate, 1e-9);
    context.target_time_s = 4.0;  // 2 s on: 2 deg in, inside row 30
    const PlanResult held = planner->plan(map, g, 8, context);
    EXPECT_NEAR(held.regions[0].top_rad, el[30], 1e-9);
    // Led by its rate into the map's agreement: a hint from other rows just inside row 30.
    context.edge_hints = {EdgeHint{el[31], el[30], el[30] - deg_to_rad(0.05), 2.0, rate}};
    context.target_time_s = 2.1;
    const PlanResult carried = planner->plan(map, g, 6, context);
    EXPECT_NEAR(carried.regions[0].top_rad, el[30] + deg_to_rad(0.05), 1e-9);
  }
}

// A band too short for its lines whose top an edge hint placed keeps that top and grows down,
// in both planners.
TEST(EdgeHints, AHintedEndStaysWhenTheBandIsWidenedForTheOpticalResolution) {
  const ScanGeometry g;
  const std::vector<double> el = uniform_rows(g);
  const double needed = g.lines_per_frame() * deg_to_rad(g.config().optical_resolution_deg);
  const double top = el[30] + deg_to_rad(0.1);
  const double margin = deg_to_rad(WtaConfig{}.margin_deg);
  const double bottom = 0.5 * (el[33] + el[34]) - margin;
  ASSERT_LT(top - bottom, needed);
  PlanContext context;
  context.edge_hints = {EdgeHint{el[30], el[29], top}};
  for (const char* algorithm : {"wta", "multi"}) {
    SCOPED_TRACE(algorithm);
    const auto planner = make_planner(config_for(algorithm));
    const PlanResult kept = planner->plan(arm_map(g), g, 1, context);
    ASSERT_EQ(kept.regions.size(), 1u);
    EXPECT_EQ(kept.refined_ends, 1);
    EXPECT_NEAR(kept.regions[0].top_rad, top, 1e-9);
    EXPECT_NEAR(kept.regions[0].bottom_rad, top - needed, 1e-9);
    EXPECT_FALSE(check_plan(kept.plan, g).has_value());
    for (double line : kept.plan.elevation_rad) EXPECT_LE(line, top + 1e-9);
  }
}

// "multi" with two regions: the lower one's bottom placed by a hint stays, and the band grows
// up from its top, keeping clear of the region above and the lines of the gap between.
TEST(EdgeHints, AMultiRegionWithAHintedBottomGrowsUpwards) {
  const ScanGeometry g;
  const std::vector<double> el = uniform_rows(g);
  const double resolution = deg_to_rad(g.config().optical_resolution_deg);
  SaliencyMap map = arm_map(g);                                   // rows 30..33
  map.saliency(cv::Range(8, 10), cv::Range(20, 51)).setTo(0.6f);  // a weaker region above
  PlannerConfig config = config_for("multi");
  config.multi.min_outside_share = 0.1;  // 8 lines in the gaps
  const auto planner = make_planner(config);
  const double margin = deg_to_rad(config.wta.margin_deg);
  const double default_top = 0.5 * (el[29] + el[30]) + margin;
  const double bottom = el[33] - deg_to_rad(0.1);

  const PlanResult plain = planner->plan(map, g, 1, PlanContext{});
  ASSERT_EQ(plain.regions.size(), 2u);
  const ElevationInterval& centred = plain.regions[1];
  ASSERT_GT(centred.top_rad, default_top) << "the test needs a region the resolution widens";

  PlanContext context;
  context.edge_hints = {EdgeHint{el[33], el[34], bottom}};
  const PlanResult r = planner->plan(map, g, 2, context);
  EXPECT_FALSE(check_plan(r.plan, g).has_value());
  EXPECT_TRUE(r.error.empty()) << r.error;
  ASSERT_EQ(r.regions.size(), 2u);
  EXPECT_EQ(r.refined_ends, 1);
  const ElevationInterval& grown = r.regions[1];
  const auto lines_in = [&](const ElevationInterval& iv) {
    return std::count_if(r.plan.elevation_rad.begin(), r.plan.elevation_rad.end(), [&](double e) {
      return e <= iv.top_rad + 1e-9 && e >= iv.bottom_rad - 1e-9;
    });
  };
  EXPECT_NEAR(grown.bottom_rad, bottom, 1e-9);
  EXPECT_NEAR(grown.extent_rad(), static_cast<double>(lines_in(grown)) * resolution, 1e-9);
  EXPECT_GT(grown.top_rad, centred.top_rad);
  // The gap between the regions keeps lines.
  EXPECT_GT(lines_in(ElevationInterval{r.regions[0].bottom_rad - 1e-6, grown.top_rad + 1e-6}), 0);
}

}  // namespace
}  // namespace fovea::planner
