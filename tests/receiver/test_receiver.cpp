#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "fovea/core/errors.hpp"
#include "fovea/core/frame.hpp"
#include "fovea/core/units.hpp"
#include "fovea/receiver/receiver.hpp"
#include "synthetic_scan.hpp"

namespace fovea::receiver {
namespace {

using test::azimuth_scene;
using test::SceneValue;
using test::synthetic_scan;

// A zoomed plan: 20 lines over the top of the field down to +5 deg, 40 lines in [+5, -5] deg,
// 20 lines below, top first.
MirrorPlan zoomed_plan(const ScanGeometry& g) {
  MirrorPlan plan;
  plan.kind = FrameKind::zoomed;
  plan.sequence = 7;
  plan.source_uniform_frame = 4;
  const double top = 0.5 * g.fov_v_rad();
  const double band = deg_to_rad(5.0);
  for (int i = 0; i < 20; ++i) plan.elevation_rad.push_back(top - (i + 0.5) * (top - band) / 20);
  for (int i = 0; i < 40; ++i) plan.elevation_rad.push_back(band - (i + 0.5) * 2 * band / 40);
  for (int i = 0; i < 20; ++i) plan.elevation_rad.push_back(-band - (i + 0.5) * (top - band) / 20);
  return plan;
}

TEST(ReceiverConfig, WidthOutOfRangeNamesTheField) {
  for (const int width : {-1, 20001}) {
    ReceiverConfig config;
    config.width = width;
    try {
      config.validate();
      FAIL() << "expected ConfigError for width " << width;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), "receiver.width");
      EXPECT_NE(std::string(e.what()).find("[0, 20000]"), std::string::npos) << e.what();
    }
  }
  ReceiverConfig bad;
  bad.width = -5;
  EXPECT_THROW(FrameAssembler(ScanGeometry{}, bad), ConfigError);
}

TEST(FrameAssembler, GridSpansTheFieldColumnZeroLeft) {
  const ScanGeometry g;
  const FrameAssembler a(g);
  ASSERT_EQ(a.width(), 450);
  ASSERT_EQ(a.column_azimuth_rad().size(), 450u);
  EXPECT_NEAR(rad_to_deg(a.column_azimuth_rad()[0]), 44.9, 1e-9);  // 45 - 0.5 * 0.2
  EXPECT_NEAR(rad_to_deg(a.column_azimuth_rad()[225]), -0.1, 1e-9);
  EXPECT_NEAR(rad_to_deg(a.column_azimuth_rad()[449]), -44.9, 1e-9);
  // 900 columns of 0.1 deg: column 0 (44.95) takes sample 26 (44.9308, off 0.0192; sample 25
  // at 44.9774 is off 0.0274), column 1 (44.85) sample 28 (44.8324); at the centre, where
  // samples are 0.286 deg apart, columns 449 (0.05) and 448 (0.15) share sample 249 (0.1431).
  ReceiverConfig wide;
  wide.width = 900;
  const FrameAssembler w(g, wide);
  EXPECT_EQ(w.width(), 900);
  EXPECT_NEAR(rad_to_deg(w.column_azimuth_rad()[0]), 44.95, 1e-9);
  EXPECT_EQ(w.column_samples(true)[0], 26);
  EXPECT_EQ(w.column_samples(true)[1], 28);
  EXPECT_EQ(w.column_samples(true)[448], 249);
  EXPECT_EQ(w.column_samples(true)[449], 249);
  EXPECT_EQ(w.column_samples(true)[450], 250);
  const Frame f = assemble(g, synthetic_scan(g, 0, uniform_plan(g), azimuth_scene), wide);
  EXPECT_EQ(f.width(), 900);
  EXPECT_EQ(f.col_azimuth_rad.size(), 900u);
  EXPECT_TRUE(f.complete);
  EXPECT_EQ(f.range_m(0, 448), f.range_m(0, 449));
}

// Default geometry: A = 45.5609 deg, sample k at az = -A sin(pi (k + 0.5) / 500 - pi / 2) left
// to right. Worked by hand for a few columns (azimuths in degrees):
//   column 0   centre  44.9: k 27 at 44.8825 (off 0.0175), k 26 at 44.9308 (off 0.0308)
//   column 1   centre  44.7: k 30 at 44.7269 (off 0.0269), k 31 at 44.6715 (off 0.0285)
//   column 100 centre  24.9: k 157 at 25.0140 (off 0.1140), k 158 at 24.7742 (off 0.1258)
//   column 224 centre   0.1: k 249 at 0.1431, k 250 at -0.1431
//   column 226 centre  -0.3: k 251 at -0.4294 (off 0.1294), k 250 at -0.1431 (off 0.1569)
//   column 449 centre -44.9: k 472 (mirror image of column 0)
// Right to left the sample order reverses: column c takes 499 - k.
TEST(FrameAssembler, ColumnsTakeTheNearestSampleByAzimuth) {
  const ScanGeometry g;
  FrameAssembler a(g);
  struct Expect {
    int column;
    int ltr_sample;
    double azimuth_deg;
  };
  const Expect expected[] = {{0, 27, 44.8825},   {1, 30, 44.7269},    {100, 157, 25.0140},
                             {224, 249, 0.1431}, {226, 251, -0.4294}, {449, 472, -44.8825}};
  for (const Expect& e : expected) {
    EXPECT_EQ(a.column_samples(true)[e.column], e.ltr_sample) << "column " << e.column;
    EXPECT_EQ(a.column_samples(false)[e.column], 499 - e.ltr_sample) << "column " << e.column;
    EXPECT_NEAR(rad_to_deg(g.sample_azimuth_rad(e.ltr_sample, true)), e.azimuth_deg, 1e-4);
  }

  // The image: frame 0 line 0 sweeps left to right, line 1 right to left; range = 5 + az.
  const MirrorPlan plan = uniform_plan(g);
  const ScannedFrame scanned = synthetic_scan(g, 0, plan, azimuth_scene);
  ASSERT_EQ(scanned.samples.size(), 36000u);
  ASSERT_TRUE(g.sweeps_left_to_right(0, 0));
  a.begin(scanned.info);
  a.add(scanned.samples);
  const Frame f = a.finish();
  ASSERT_EQ(f.width(), 450);
  ASSERT_EQ(f.height(), 80);
  for (const Expect& e : expected) {
    const float want = static_cast<float>(5.0 + deg_to_rad(e.azimuth_deg));
    EXPECT_NEAR(f.range_m(0, e.column), want, 2e-6) << "column " << e.column;
    EXPECT_NEAR(f.range_m(1, e.column), want, 2e-6) << "column " << e.column;
    EXPECT_NEAR(f.range_m(79, e.column), want, 2e-6) << "column " << e.column;
  }
  EXPECT_EQ(cv::countNonZero(f.valid), 450 * 80);
  EXPECT_TRUE(f.complete);
  EXPECT_EQ(f.missing_samples, 0u);
  EXPECT_TRUE(f.missing.empty());
  EXPECT_FALSE(f.has_truth());
  EXPECT_TRUE(f.truth_object.empty());
  EXPECT_EQ(a.rejected_samples(), 0u);
}

TEST(FrameAssembler, RowsCarryThePlanElevationsAndMetadata) {
  const ScanGeometry g;
  FrameAssembler a(g);
  const auto scene = [](double az, double el) {
    return SceneValue{static_cast<float>(5.0 + az + 2.0 * el), 0.25f, true, false};
  };
  for (const MirrorPlan& plan : {uniform_plan(g, 3), zoomed_plan(g)}) {
    ScannedFrame s = synthetic_scan(g, 5, plan, scene);
    s.info.plan_fallback = plan.kind == FrameKind::uniform;
    s.info.instant = plan.kind == FrameKind::zoomed;
    StampedPose pose;
    pose.time_s = 0.22;
    pose.world_from_sensor.translation() = Eigen::Vector3d(1.0, 2.0, 3.0);
    s.info.odometry = pose;
    a.begin(s.info);
    a.add(s.samples);
    const Frame f = a.finish();
    EXPECT_EQ(f.number, 5u);
    EXPECT_EQ(f.kind, plan.kind);
    EXPECT_EQ(f.plan.sequence, plan.sequence);
    EXPECT_EQ(f.plan.elevation_rad, plan.elevation_rad);
    EXPECT_EQ(f.plan_fallback, plan.kind == FrameKind::uniform);
    EXPECT_EQ(f.instant, plan.kind == FrameKind::zoomed);
    EXPECT_DOUBLE_EQ(f.start_time_s, 0.2);
    EXPECT_DOUBLE_EQ(f.end_time_s, 0.24);
    ASSERT_TRUE(f.odometry.has_value());
    EXPECT_DOUBLE_EQ(f.odometry->time_s, 0.22);
    EXPECT_DOUBLE_EQ(f.odometry->world_from_sensor.translation().z(), 3.0);
    ASSERT_EQ(f.row_elevation_rad, plan.elevation_rad);
    ASSERT_EQ(f.height(), 80);
    // Each row's range encodes its line's elevation: column 224 takes an azimuth of 0.1431 deg.
    for (const int r : {0, 20, 39, 40, 79}) {
      const double want = 5.0 + deg_to_rad(0.1431) + 2.0 * plan.elevation_rad[r];
      EXPECT_NEAR(f.range_m(r, 224), want, 1e-5) << "row " << r;
    }
  }
  // The zoomed plan's band rows really are 0.25 deg apart.
  const MirrorPlan z = zoomed_plan(g);
  EXPECT_NEAR(rad_to_deg(z.elevation_rad[30] - z.elevation_rad[31]), 0.25, 1e-12);
}

// With 79 lines per frame (39.5 ms frames), frame 1's lines sweep opposite to frame 0's.
TEST(FrameAssembler, BothSweepDirectionsGiveTheSameImage) {
  ScannerConfig c;
  c.frame_rate_hz = 1.0 / 0.0395;
  const ScanGeometry g(c);
  ASSERT_EQ(g.lines_per_frame(), 79);
  ASSERT_NE(g.sweeps_left_to_right(0, 0), g.sweeps_left_to_right(1, 0));
  ASSERT_NE(g.sweeps_left_to_right(0, 40), g.sweeps_left_to_right(1, 40));
  // A scene that varies strongly with azimuth and elevation, with a step (depth edge).
  const auto scene = [](double az, double el) {
    const bool object = std::abs(az - 0.2) < 0.1 && std::abs(el) < 0.15;
    return SceneValue{static_cast<float>(object ? 2.0 : 6.0 + 3.0 * az + el),
                      static_cast<float>(0.5 + 0.4 * std::sin(8.0 * az)), true, object};
  };
  MirrorPlan plan = uniform_plan(g);
  const Frame f0 = assemble(g, synthetic_scan(g, 0, plan, scene));
  const Frame f1 = assemble(g, synthetic_scan(g, 1, plan, scene));
  ASSERT_EQ(f0.range_m.size(), f1.range_m.size());
  EXPECT_LT(cv::norm(f0.range_m, f1.range_m, cv::NORM_INF), 1e-5);
  EXPECT_LT(cv::norm(f0.intensity, f1.intensity, cv::NORM_INF), 1e-5);
  // And within one frame, a left-to-right row equals the right-to-left row below it when the
  // scene does not depend on elevation.
  const Frame az_only = assemble(g, synthetic_scan(g, 0, plan, azimuth_scene));
  EXPECT_LT(cv::norm(az_only.range_m.row(0), az_only.range_m.row(1), cv::NORM_INF), 1e-6);
}

TEST(FrameAssembler, MissingSamplesAreMarkedNotSubstituted) {
  const ScanGeometry g;
  FrameAssembler a(g);
  ScannedFrame s = synthetic_scan(g, 2, uniform_plan(g), azimuth_scene, true);
  // Line 3 of frame 2 sweeps right to left (global half-period 163). Column 10 (centre 42.9 deg)
  // takes sample 445 (42.9157 deg; left to right it would be 499 - 445 = 54). We drop exactly
  // that sample, and one no column uses.
  const bool ltr = g.sweeps_left_to_right(2, 3);
  ASSERT_FALSE(ltr);
  const auto table = a.column_samples(ltr);
  const int dropped = table[10];
  ASSERT_EQ(dropped, 445);
  int uses = 0;
  for (const int k : table) uses += k == dropped ? 1 : 0;
  ASSERT_EQ(uses, 1) << "sample " << dropped << " should serve only column 10";
  ASSERT_NE(table[9], dropped);
  ASSERT_NE(table[11], dropped);
  // Sample 25 (the outermost active slot) is nearest to no column (column 0 takes 27 / 472).
  for (const int k : table) ASSERT_NE(k, 25);
  std::erase_if(s.samples, [&](const Sample& x) {
    return (x.line == 3 && x.index == dropped) || (x.line == 5 && x.index == 25);
  });
  ASSERT_EQ(s.samples.size(), 36000u - 2);
  a.begin(s.info);
  a.add(s.samples);
  const Frame f = a.finish();
  EXPECT_FALSE(f.complete);
  EXPECT_EQ(f.missing_samples, 1u);
  ASSERT_FALSE(f.missing.empty());
  EXPECT_EQ(cv::countNonZero(f.missing), 1);
  EXPECT_EQ(f.missing(3, 10), 255);
  EXPECT_EQ(f.missing(3, 9), 0);
  EXPECT_EQ(f.range_m(3, 10), 0.0f);  // the neighbours arrived, but are not substituted
  EXPECT_GT(f.range_m(3, 9), 0.0f);
  EXPECT_GT(f.range_m(3, 11), 0.0f);
  EXPECT_EQ(f.valid(3, 10), 0);
  EXPECT_EQ(f.intensity(3, 10), 0.0f);
  ASSERT_TRUE(f.has_truth());
  EXPECT_EQ(f.truth(3, 10), kTruthUnknown);
  EXPECT_EQ(f.truth(3, 9), kTruthBackground);
  EXPECT_EQ(f.truth_object(3, 10), kNoObject);
  EXPECT_EQ(a.rejected_samples(), 0u);  // missing is not rejected

  // A whole line lost: 450 cells.
  std::erase_if(s.samples, [](const Sample& x) { return x.line == 79; });
  const Frame lost = assemble(g, s);
  EXPECT_EQ(lost.missing_samples, 451u);
  EXPECT_EQ(cv::countNonZero(lost.missing.row(79)), 450);
}

TEST(FrameAssembler, BadSamplesAreRejectedAndCounted) {
  const ScanGeometry g;
  FrameAssembler a(g);
  const ScannedFrame s = synthetic_scan(g, 4, uniform_plan(g), azimuth_scene);
  const int col0 = a.column_samples(g.sweeps_left_to_right(4, 0))[0];

  // Before begin(): nothing is open.
  a.add(std::span<const Sample>(s.samples.data(), 10));
  EXPECT_EQ(a.rejected_samples(), 10u);

  a.begin(s.info);
  EXPECT_EQ(a.rejected_in_frame(), 0u);
  std::vector<Sample> bad;
  Sample base = s.samples[static_cast<std::size_t>(col0 - g.first_active_sample())];
  ASSERT_EQ(base.line, 0);
  ASSERT_EQ(base.index, col0);
  Sample wrong_frame = base;
  wrong_frame.frame = 5;
  Sample wrong_line = base;
  wrong_line.line = 80;
  Sample blanked_start = base;
  blanked_start.index = 24;  // first active is 25
  Sample blanked_end = base;
  blanked_end.index = 475;  // last active is 474
  Sample past_line = base;
  past_line.index = 500;
  Sample nan_range = base;
  nan_range.range_m = std::nanf("");
  Sample negative_range = base;
  negative_range.range_m = -1.0f;
  bad = {wrong_frame, wrong_line, blanked_start, blanked_end, past_line, nan_range, negative_range};
  a.add(bad);
  EXPECT_EQ(a.rejected_in_frame(), 7u);
  a.add(s.samples);
  EXPECT_EQ(a.rejected_in_frame(), 7u);
  // A duplicate of an arrived slot, with another range: rejected, the first copy stays.
  Sample duplicate = base;
  duplicate.range_m = 99.0f;
  a.add(std::span<const Sample>(&duplicate, 1));
  EXPECT_EQ(a.rejected_in_frame(), 8u);
  EXPECT_EQ(a.rejected_samples(), 18u);
  const Frame f = a.finish();
  EXPECT_TRUE(f.complete);
  EXPECT_NEAR(f.range_m(0, 0), 5.0 + g.sample_azimuth_rad(col0, true), 1e-6);
  // After finish(): late samples are rejected too.
  a.add(std::span<const Sample>(&base, 1));
  EXPECT_EQ(a.rejected_samples(), 19u);
  // An invalid sample (no return) is fine and gives an invalid cell.
  a.begin(s.info);
  Sample no_return = base;
  no_return.valid = false;
  no_return.range_m = 0.0f;
  a.add(std::span<const Sample>(&no_return, 1));
  a.add(s.samples);  // its slot is taken by the no-return
  const Frame with_no_return = a.finish();
  EXPECT_EQ(a.rejected_in_frame(), 1u);
  EXPECT_EQ(with_no_return.valid(0, 0), 0);
  EXPECT_EQ(with_no_return.range_m(0, 0), 0.0f);
  EXPECT_EQ(with_no_return.missing_samples, 0u);
}

TEST(FrameAssembler, PlanOfAnotherLengthIsNotHidden) {
  const ScanGeometry g;
  const ScannedFrame full = synthetic_scan(g, 0, uniform_plan(g), azimuth_scene);
  ScanInfo short_info = full.info;
  short_info.plan.elevation_rad.resize(78);
  FrameAssembler a(g);
  a.begin(short_info);
  a.add(full.samples);
  const Frame f = a.finish();
  EXPECT_EQ(f.height(), 78);
  EXPECT_EQ(a.rejected_in_frame(), 2u * 450u);  // lines 78 and 79 have no row
  EXPECT_TRUE(f.complete);

  ScanInfo long_info = full.info;
  long_info.plan.elevation_rad.push_back(long_info.plan.elevation_rad.back() - 0.001);
  a.begin(long_info);
  a.add(full.samples);
  const Frame l = a.finish();
  EXPECT_EQ(l.height(), 81);
  EXPECT_FALSE(l.complete);
  EXPECT_EQ(l.missing_samples, 450u);
  EXPECT_EQ(cv::countNonZero(l.missing.row(80)), 450);
  EXPECT_EQ(a.rejected_in_frame(), 0u);
}

TEST(FrameAssembler, TruthFollowsTheSamples) {
  const ScanGeometry g;
  // Moving object: azimuth in (0, 10) deg and elevation above 0.
  const auto scene = [](double az, double el) {
    const bool moving = az > 0.0 && az < deg_to_rad(10.0) && el > 0.0;
    return SceneValue{3.0f, 0.5f, true, moving};
  };
  const Frame f = assemble(g, synthetic_scan(g, 0, uniform_plan(g), scene, true));
  ASSERT_TRUE(f.has_truth());
  // Columns whose chosen sample lies in (0, 10) deg, by hand: column 174 (centre 10.1) takes
  // 10.0784 deg (outside), 175 and 176 (centres 9.9, 9.7) both take 9.7991, column 224 (0.1)
  // takes 0.1431 and 225 (-0.1) takes -0.1431 (outside): columns 175..224, 50 of them, in rows
  // 0..39 (elevation above 0).
  EXPECT_EQ(f.truth(0, 200), kTruthMoving);
  EXPECT_EQ(f.truth(39, 224), kTruthMoving);
  EXPECT_EQ(f.truth(40, 200), kTruthBackground);
  EXPECT_EQ(f.truth(0, 225), kTruthBackground);
  EXPECT_EQ(f.truth(0, 100), kTruthBackground);
  EXPECT_EQ(f.truth(0, 174), kTruthBackground);
  EXPECT_EQ(f.truth(0, 175), kTruthMoving);
  // The object ids come with the truth (the synthetic scan's moving object is id 1).
  ASSERT_EQ(f.truth_object.size(), f.truth.size());
  EXPECT_EQ(f.truth_object(0, 200), 1);
  EXPECT_EQ(f.truth_object(0, 174), kNoObject);
  EXPECT_EQ(f.truth_object(40, 200), kNoObject);
  for (int r = 0; r < 80; ++r) {
    for (int c = 0; c < 450; ++c) {
      const bool moving = r < 40 && c >= 175 && c <= 224;
      ASSERT_EQ(f.truth(r, c), moving ? kTruthMoving : kTruthBackground) << r << ", " << c;
    }
  }
  // Samples without truth make a frame without truth.
  EXPECT_FALSE(assemble(g, synthetic_scan(g, 0, uniform_plan(g), scene, false)).has_truth());
}

TEST(FrameAssembler, FinishReusesHandedBackBuffers) {
  const ScanGeometry g;
  FrameAssembler a(g);
  ScannedFrame s = synthetic_scan(g, 0, uniform_plan(g), azimuth_scene, true);
  s.samples.resize(79 * 450);  // line 79 lost: incomplete, the missing mask exists too
  a.begin(s.info);
  a.add(s.samples);
  Frame f = a.finish();
  ASSERT_FALSE(f.complete);
  const void* range = f.range_m.data;
  const void* intensity = f.intensity.data;
  const void* valid = f.valid.data;
  const void* truth = f.truth.data;
  const void* missing = f.missing.data;

  a.begin(s.info);
  a.add(s.samples);
  f = a.finish(std::move(f));
  EXPECT_EQ(f.range_m.data, range);
  EXPECT_EQ(f.intensity.data, intensity);
  EXPECT_EQ(f.valid.data, valid);
  EXPECT_EQ(f.truth.data, truth);
  EXPECT_EQ(f.missing.data, missing);

  // A complete frame drops the missing mask (kept as a spare), the next incomplete one gets
  // the same buffer back.
  const ScannedFrame whole = synthetic_scan(g, 0, uniform_plan(g), azimuth_scene, true);
  a.begin(whole.info);
  a.add(whole.samples);
  Frame complete = a.finish(std::move(f));
  EXPECT_TRUE(complete.complete);
  EXPECT_TRUE(complete.missing.empty());
  EXPECT_EQ(complete.range_m.data, range);
  a.begin(s.info);
  a.add(s.samples);
  const Frame again = a.finish(std::move(complete));
  EXPECT_EQ(again.missing.data, missing);
}

TEST(FrameAssembler, SharedBuffersAreNeverOverwritten) {
  const ScanGeometry g;
  FrameAssembler a(g);
  const ScannedFrame s0 = synthetic_scan(g, 0, uniform_plan(g), azimuth_scene);
  const ScannedFrame s2 = synthetic_scan(g, 2, uniform_plan(g), [](double, double) {
    return SceneValue{9.0f, 0.1f, true, false};
  });
  a.begin(s0.info);
  a.add(s0.samples);
  const Frame kept = a.finish();
  const float before = kept.range_m(10, 10);
  Frame copy = kept;  // shares the buffers with `kept`
  a.begin(s2.info);
  a.add(s2.samples);
  const Frame next = a.finish(std::move(copy));
  EXPECT_NE(next.range_m.data, kept.range_m.data);
  EXPECT_EQ(kept.range_m(10, 10), before);
  EXPECT_EQ(next.range_m(10, 10), 9.0f);
}

TEST(FramePoints, KnownRangeAndAngles) {
  Frame f;
  f.row_elevation_rad = {deg_to_rad(-10.0)};
  f.col_azimuth_rad = {deg_to_rad(30.0), 0.0, deg_to_rad(-90.0)};
  f.range_m = cv::Mat1f(1, 3);
  f.range_m << 2.0f, 0.0f, 4.0f;
  f.valid = cv::Mat1b(1, 3);
  f.valid << 255, 0, 255;
  const std::vector<Eigen::Vector3f> p = frame_points(f);
  ASSERT_EQ(p.size(), 2u);
  // 2 m at az 30, el -10: (2 cos10 cos30, 2 cos10 sin30, -2 sin10).
  EXPECT_NEAR(p[0].x(), 1.705737, 1e-5);
  EXPECT_NEAR(p[0].y(), 0.984808, 1e-5);
  EXPECT_NEAR(p[0].z(), -0.347296, 1e-5);
  // 4 m at az -90 (right, -y), el -10.
  EXPECT_NEAR(p[1].x(), 0.0, 1e-5);
  EXPECT_NEAR(p[1].y(), -3.939231, 1e-5);
  EXPECT_NEAR(p[1].z(), -0.694593, 1e-5);
}

TEST(FramePoints, ReceivedFramePointsLieAtTheirSampleRange) {
  const ScanGeometry g;
  const Frame f = assemble(g, synthetic_scan(g, 0, zoomed_plan(g), azimuth_scene));
  const std::vector<Eigen::Vector3f> p = frame_points(f);
  ASSERT_EQ(p.size(), 36000u);
  // Row 39 (band line 19, elevation 5 - 19.5 * 0.25 = 0.125 deg), column 0: range 5 + 44.8825
  // deg in radians.
  const Eigen::Vector3f q = p[39 * 450 + 0];
  EXPECT_NEAR(q.norm(), 5.0 + deg_to_rad(44.8825), 1e-4);
  EXPECT_NEAR(rad_to_deg(std::asin(q.z() / q.norm())), 0.125, 1e-4);
  EXPECT_NEAR(rad_to_deg(std::atan2(q.y(), q.x())), 44.9, 1e-4);  // the column centre
}

}  // namespace
}  // namespace fovea::receiver
