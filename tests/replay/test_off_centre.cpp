// A recording whose field is off-centre (a forward lidar looking down: el_center -4.75 deg)
// is scanned where it lies: the uniform frame covers every recording row, the lowest
// included, the ground-truth extent is clipped to the recording's field, and zoomed plans are
// accepted inside that field and refused outside it.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "../io/sequence_fixtures.hpp"
#include "fovea/core/mirror_plan.hpp"
#include "fovea/core/sample.hpp"
#include "fovea/core/units.hpp"
#include "fovea/io/range_sequence.hpp"
#include "fovea/replay/replay.hpp"
#include "fovea/sensor/scanner.hpp"

namespace fovea::replay {
namespace {

using test::TempDir;
namespace fs = std::filesystem;

// 60 x 25 pixels over 30 x 25 deg centred at el -4.75 deg: rows 1 deg apart from 7.25 deg
// (top edge 7.75) down to -16.75 deg (bottom edge -17.25). Row i is a flat wall at
// 2 + 0.25 i m, so a return's range names its row. The lowest three rows are moving.
constexpr int kCols = 60, kRows = 25;
constexpr double kElCenterDeg = -4.75;
double row_range_m(int row) { return 2.0 + 0.25 * row; }

fs::path write_downward_recording(const TempDir& dir, double az_center_deg = 0.0) {
  io::SequenceMeta meta;
  meta.name = "looking-down";
  meta.width = kCols;
  meta.height = kRows;
  meta.frame_rate_hz = 25.0;
  meta.range_unit_m = 0.001;
  meta.max_range_m = 20.0;
  meta.fov_h_deg = 30.0;
  meta.fov_v_deg = 25.0;
  meta.az_center_deg = az_center_deg;
  meta.el_center_deg = kElCenterDeg;
  const fs::path folder = dir / "looking-down";
  io::RangeSequenceWriter writer(folder, meta, false);
  for (int k = 0; k < 2; ++k) {
    io::SequenceFrame f;
    f.range_m.create(kRows, kCols);
    cv::Mat1b truth(kRows, kCols, kTruthBackground);
    for (int i = 0; i < kRows; ++i) {
      f.range_m.row(i).setTo(static_cast<float>(row_range_m(i)));
      if (i >= kRows - 3) truth.row(i).setTo(kTruthMoving);
    }
    f.truth = truth;
    writer.write(f);
  }
  writer.finish();
  return folder;
}

sensor::SimulatedScanner scanner_for(const fs::path& folder) {
  const auto world = make_replay_world(folder);
  sensor::NoiseConfig noise;
  noise.range_sigma_m = 0.0;
  noise.dropout_probability = 0.0;
  sensor::OdometryConfig odometry;
  odometry.enabled = false;
  return sensor::SimulatedScanner(world, scanner_for_world(world->info()), noise, odometry);
}

// The recording rows (by range) that a scanned frame's valid returns came from.
std::set<int> rows_seen(const ScannedFrame& frame) {
  std::set<int> rows;
  for (const Sample& s : frame.samples) {
    if (s.valid) rows.insert(static_cast<int>(std::lround((s.range_m - 2.0) / 0.25)));
  }
  return rows;
}

TEST(OffCentreField, ScannerTakesTheRecordingsCentre) {
  TempDir dir;
  const auto world = make_replay_world(write_downward_recording(dir, 3.0));
  EXPECT_DOUBLE_EQ(world->info().el_center_deg, kElCenterDeg);
  EXPECT_DOUBLE_EQ(world->info().az_center_deg, 3.0);
  const ScanGeometry g(scanner_for_world(world->info()));
  EXPECT_NEAR(rad_to_deg(g.field_band().top_rad), 7.75, 1e-9);
  EXPECT_NEAR(rad_to_deg(g.field_band().bottom_rad), -17.25, 1e-9);
  EXPECT_NEAR(rad_to_deg(g.uniform_elevation_rad(0, 25)), 7.25, 1e-9);
  EXPECT_NEAR(rad_to_deg(g.uniform_elevation_rad(24, 25)), -16.75, 1e-9);
  // The sweep is centred on az_center: its extremes are 3 +- 15 deg.
  double lo = 1e9, hi = -1e9;
  for (int k = g.first_active_sample(); k < g.first_active_sample() + g.active_samples_per_line();
       ++k) {
    lo = std::min(lo, rad_to_deg(g.sample_azimuth_rad(k, true)));
    hi = std::max(hi, rad_to_deg(g.sample_azimuth_rad(k, true)));
  }
  EXPECT_NEAR(lo, -12.0, 0.1);
  EXPECT_NEAR(hi, 18.0, 0.1);
}

TEST(OffCentreField, UniformFrameScansEveryRowOfTheRecording) {
  for (const double az_center : {0.0, 3.0}) {
    TempDir dir;
    auto scanner = scanner_for(write_downward_recording(dir, az_center));
    const ScannedFrame frame = scanner.scan(0, nullptr);
    ASSERT_FALSE(frame.samples.empty());
    const auto invalid = std::count_if(frame.samples.begin(), frame.samples.end(),
                                       [](const Sample& s) { return !s.valid; });
    EXPECT_EQ(invalid, 0) << "az_center " << az_center;  // no line or sample left the field
    const std::set<int> rows = rows_seen(frame);
    ASSERT_EQ(rows.size(), static_cast<std::size_t>(kRows)) << "az_center " << az_center;
    EXPECT_EQ(*rows.begin(), 0);
    EXPECT_EQ(*rows.rbegin(), kRows - 1);  // the lowest row is scanned
  }
}

TEST(OffCentreField, MovingExtentIsClippedToTheRecordingsField) {
  TempDir dir;
  const auto world = make_replay_world(write_downward_recording(dir));
  const ScanGeometry g(scanner_for_world(world->info()));
  const auto extent = world->moving_extent(0.0, 0, g.field());
  ASSERT_TRUE(extent.has_value());
  ASSERT_EQ(extent->size(), 1u);
  EXPECT_NEAR(rad_to_deg(extent->front().top_rad), -14.25, 1e-6);
  EXPECT_NEAR(rad_to_deg(extent->front().bottom_rad), -17.25, 1e-6);
}

TEST(OffCentreField, ZoomedPlansInsideTheShiftedFieldAreScanned) {
  TempDir dir;
  auto scanner = scanner_for(write_downward_recording(dir));
  const ScanGeometry& g = scanner.geometry();
  const int n = g.lines_per_frame();
  auto band_plan = [&](double top_deg, double bottom_deg) {
    MirrorPlan plan;
    plan.kind = FrameKind::zoomed;
    plan.sequence = 1;
    for (int i = 0; i < n; ++i) {
      plan.elevation_rad.push_back(deg_to_rad(top_deg + (bottom_deg - top_deg) * (i + 0.5) / n));
    }
    return plan;
  };
  // Rows 21..24 (-13.75 .. -16.75 deg): below the centred field's -12.5 deg, inside this one.
  const MirrorPlan low = band_plan(-13.5, -17.0);
  EXPECT_FALSE(check_plan(low, g).has_value()) << *check_plan(low, g);
  const ScannedFrame zoomed = scanner.scan(1, &low);
  EXPECT_FALSE(zoomed.info.plan_fallback);
  const std::set<int> rows = rows_seen(zoomed);
  EXPECT_EQ(*rows.begin(), 21);
  EXPECT_EQ(*rows.rbegin(), 24);

  // 8 .. 10 deg lies inside a centred 25 deg field but above this one's 7.75 deg top.
  const MirrorPlan high = band_plan(10.0, 8.0);
  ASSERT_TRUE(check_plan(high, g).has_value());
  EXPECT_NE(check_plan(high, g)->find("outside the field"), std::string::npos);
  const ScannedFrame refused = scanner.scan(3, &high);
  EXPECT_TRUE(refused.info.plan_fallback);
  EXPECT_EQ(scanner.fallbacks(), 1u);
}

TEST(OffCentreField, CentreOutsideTheSphereIsAConfigError) {
  ScannerConfig c;
  c.fov_v_deg = 40.0;
  c.el_center_deg = 75.0;  // top edge at 95 deg
  try {
    c.validate();
    ADD_FAILURE() << "accepted a field beyond +90 deg";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "scanner.el_center_deg") << e.what();
  }
  c.el_center_deg = 0.0;
  c.az_center_deg = std::nan("");
  EXPECT_THROW(c.validate(), ConfigError);
}

}  // namespace
}  // namespace fovea::replay
