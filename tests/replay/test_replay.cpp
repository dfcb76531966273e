// Replay of a range sequence as a sensor::World: a synthetic recording (a wall at about 4 m, a
// box at 2 m in some pixels) written by code and cast at known angles.

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "../io/sequence_fixtures.hpp"
#include "fovea/core/sample.hpp"
#include "fovea/core/units.hpp"
#include "fovea/io/range_sequence.hpp"
#include "fovea/replay/replay.hpp"

namespace fovea::replay {
namespace {

using test::TempDir;
namespace fs = std::filesystem;
constexpr double kDeg = kPi / 180.0;

// The recording: 10 x 8 pixels over 50 x 40 deg, so a pixel is 5 x 5 deg; column j looks at
// azimuth 25 - 5 (j + 0.5) deg, row i at elevation 20 - 5 (i + 0.5) deg.
constexpr int kCols = 10, kRows = 8;
double az_rad(double col) { return (25.0 - 5.0 * (col + 0.5)) * kDeg; }
double el_rad(double row) { return (20.0 - 5.0 * (row + 0.5)) * kDeg; }

// Wall: 4 m + 1 cm per column (a smooth surface). Box at 2 m in rows 2..4 and columns
// first..first+2, moving. Frame 0: box at columns 3..5; frame 1: columns 5..7, a second moving
// pixel at (6, 0) and no return at (0, 0); frame 2: columns 1..3, no mask.
float wall_m(int col) { return 4.0f + 0.01f * col; }
int box_first_col(int frame) { return frame == 0 ? 3 : frame == 1 ? 5 : 1; }
bool in_box(int frame, int row, int col) {
  return row >= 2 && row <= 4 && col >= box_first_col(frame) && col <= box_first_col(frame) + 2;
}

io::SequenceMeta recording_meta() {
  io::SequenceMeta meta;
  meta.name = "wall-and-box";
  meta.description = "a box in front of a wall";
  meta.width = kCols;
  meta.height = kRows;
  meta.frame_rate_hz = 25.0;
  meta.range_unit_m = 0.001;
  meta.max_range_m = 10.0;
  meta.fov_h_deg = 50.0;
  meta.fov_v_deg = 40.0;
  meta.camera_motion = "moving";
  return meta;
}

fs::path write_recording(const TempDir& dir) {
  const fs::path folder = dir / "wall-and-box";
  io::RangeSequenceWriter writer(folder, recording_meta(), false);
  for (int k = 0; k < 3; ++k) {
    io::SequenceFrame f;
    f.range_m.create(kRows, kCols);
    f.intensity.create(kRows, kCols);
    cv::Mat1b truth(kRows, kCols, kTruthBackground);
    for (int i = 0; i < kRows; ++i) {
      for (int j = 0; j < kCols; ++j) {
        const bool box = in_box(k, i, j);
        f.range_m(i, j) = box ? 2.0f : wall_m(j);
        f.intensity(i, j) = box ? 0.25f : 0.75f;
        if (box) truth(i, j) = kTruthMoving;
      }
    }
    if (k == 0) truth(7, 9) = kTruthUnknown;
    if (k == 1) {
      truth(6, 0) = kTruthMoving;
      f.range_m(0, 0) = 0.0f;
    }
    if (k != 2) f.truth = truth;
    StampedPose pose;
    pose.time_s = k / 25.0;
    pose.world_from_sensor.translation() = Eigen::Vector3d(0.1 * k, 0.0, 1.0);
    f.pose = pose;
    writer.write(f);
  }
  writer.finish();
  return folder;
}

TEST(Replay, InfoComesFromTheRecording) {
  TempDir dir;
  const auto world = make_replay_world(write_recording(dir));
  const sensor::WorldInfo& info = world->info();
  EXPECT_EQ(info.name, "wall-and-box");
  EXPECT_EQ(info.description, "a box in front of a wall");
  EXPECT_EQ(info.frames, 3u);
  EXPECT_DOUBLE_EQ(info.frame_rate_hz, 25.0);
  EXPECT_DOUBLE_EQ(info.fov_h_deg, 50.0);
  EXPECT_DOUBLE_EQ(info.fov_v_deg, 40.0);
  EXPECT_DOUBLE_EQ(info.max_range_m, 10.0);
  EXPECT_TRUE(info.has_truth);
  EXPECT_TRUE(info.camera_moving);
}

TEST(Replay, PixelCentresReturnThePixelValues) {
  TempDir dir;
  const fs::path folder = write_recording(dir);
  const auto world = make_replay_world(folder);
  const io::RangeSequenceReader reader(folder);
  for (std::uint32_t k = 0; k < 3; ++k) {
    const io::SequenceFrame f = reader.read(k);
    for (int i = 0; i < kRows; ++i) {
      for (int j = 0; j < kCols; ++j) {
        SCOPED_TRACE(testing::Message() << "frame " << k << " pixel " << i << "," << j);
        const sensor::WorldHit hit = world->cast(k / 25.0, k, az_rad(j), el_rad(i));
        if (k == 1 && i == 0 && j == 0) {
          EXPECT_FALSE(hit.hit);  // no return there
          EXPECT_EQ(hit.object, kNoObject);
          continue;
        }
        ASSERT_TRUE(hit.hit);
        EXPECT_NEAR(hit.range_m, f.range_m(i, j), 1e-9);
        EXPECT_NEAR(hit.range_m, in_box(k, i, j) ? 2.0 : 4.0 + 0.01 * j, 1e-6);
        EXPECT_NEAR(hit.reflectivity, in_box(k, i, j) ? 0.25 : 0.75, 1e-4);  // 16-bit intensity
        EXPECT_DOUBLE_EQ(hit.cos_incidence, 1.0);
      }
    }
  }
}

TEST(Replay, InterpolatesBetweenPixelsOfOneSurface) {
  TempDir dir;
  const auto world = make_replay_world(write_recording(dir));
  // Halfway between columns 0 and 1 of the wall (row 0): (4.00 + 4.01) / 2.
  sensor::WorldHit hit = world->cast(0.0, 0, az_rad(0.5), el_rad(0.0));
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.range_m, 4.005, 1e-6);
  // A quarter of the way from column 7 to 8, between rows 5 and 6: 4.07 + 0.25 * 0.01.
  hit = world->cast(0.0, 0, az_rad(7.25), el_rad(5.5));
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.range_m, 4.0725, 1e-6);
  EXPECT_NEAR(hit.reflectivity, 0.75, 1e-4);
  // Between the box's own pixels the box's range.
  hit = world->cast(0.0, 0, az_rad(3.7), el_rad(2.4));
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.range_m, 2.0, 1e-6);
  EXPECT_TRUE(hit.moving);
  // Beyond the outermost centres (half a pixel from the border) the border pixels are used.
  hit = world->cast(0.0, 0, az_rad(9.3), el_rad(-0.3));
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.range_m, 4.09, 1e-6);
}

TEST(Replay, NeverSmearsAcrossADepthEdge) {
  TempDir dir;
  const auto world = make_replay_world(write_recording(dir));
  // Frame 0, row 3: wall (4.02 m) at column 2, box (2 m) at column 3. Sweep across the edge.
  for (int step = 0; step <= 20; ++step) {
    const double col = 2.0 + step * 0.05;
    if (std::abs(col - 2.5) < 1e-9) continue;  // exactly on the pixel boundary
    SCOPED_TRACE(col);
    for (double row : {3.0, 3.3, 4.2}) {  // also diagonal neighbours within the box's rows
      const sensor::WorldHit hit = world->cast(0.0, 0, az_rad(col), el_rad(row));
      ASSERT_TRUE(hit.hit);
      if (col < 2.5) {
        EXPECT_NEAR(hit.range_m, 4.02, 1e-6);
        EXPECT_FALSE(hit.moving);
        EXPECT_EQ(hit.object, 0);
      } else {
        EXPECT_NEAR(hit.range_m, 2.0, 1e-6);
        EXPECT_TRUE(hit.moving);
        EXPECT_EQ(hit.object, 1);
      }
    }
  }
  // Vertically too: row 1 (wall) against row 2 (box) at column 4.
  EXPECT_NEAR(world->cast(0.0, 0, az_rad(4.0), el_rad(1.45)).range_m, 4.04, 1e-6);
  EXPECT_NEAR(world->cast(0.0, 0, az_rad(4.0), el_rad(1.55)).range_m, 2.0, 1e-6);
  // A larger edge_jump_m lets the same pair interpolate (3 m halfway).
  ReplayConfig loose;
  loose.edge_jump_m = 2.5;
  const auto smeared = make_replay_world(dir / "wall-and-box", loose);
  EXPECT_NEAR(smeared->cast(0.0, 0, az_rad(2.5), el_rad(3.0)).range_m, 3.01, 1e-6);
  // edge_jump_m = 0 interpolates only between equal ranges: the wall's 1 cm steps are kept.
  ReplayConfig strict;
  strict.edge_jump_m = 0.0;
  const auto nearest = make_replay_world(dir / "wall-and-box", strict);
  EXPECT_NEAR(nearest->cast(0.0, 0, az_rad(0.4), el_rad(0.0)).range_m, 4.00, 1e-6);
  EXPECT_NEAR(nearest->cast(0.0, 0, az_rad(0.6), el_rad(0.0)).range_m, 4.01, 1e-6);
}

TEST(Replay, NoReturnIsNeverInterpolated) {
  TempDir dir;
  const auto world = make_replay_world(write_recording(dir));
  // Frame 1 has no return at (0, 0): nearest there is a miss, next to it the neighbour's value.
  EXPECT_FALSE(world->cast(0.0, 1, az_rad(0.4), el_rad(0.2)).hit);
  const sensor::WorldHit hit = world->cast(0.0, 1, az_rad(0.6), el_rad(0.2));
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.range_m, 4.01, 1e-6);
  // Outside the recorded field: no hit.
  EXPECT_FALSE(world->cast(0.0, 0, 25.5 * kDeg, 0.0).hit);
  EXPECT_FALSE(world->cast(0.0, 0, 0.0, -20.5 * kDeg).hit);
  EXPECT_FALSE(world->cast(0.0, 0, kPi, 0.0).hit);
}

TEST(Replay, TruthFollowsTheMask) {
  TempDir dir;
  const auto world = make_replay_world(write_recording(dir));
  sensor::WorldHit hit = world->cast(0.0, 0, az_rad(4), el_rad(3));  // box
  EXPECT_TRUE(hit.has_truth);
  EXPECT_TRUE(hit.moving);
  EXPECT_EQ(hit.object, 1);
  hit = world->cast(0.0, 0, az_rad(8), el_rad(3));  // wall
  EXPECT_TRUE(hit.has_truth);
  EXPECT_FALSE(hit.moving);
  EXPECT_EQ(hit.object, 0);
  hit = world->cast(0.0, 0, az_rad(9), el_rad(7));  // mask 170: unknown
  EXPECT_TRUE(hit.hit);
  EXPECT_FALSE(hit.has_truth);
  hit = world->cast(0.0, 1, az_rad(4), el_rad(3));  // the box has moved on in frame 1
  EXPECT_FALSE(hit.moving);
  EXPECT_NEAR(hit.range_m, 4.04, 1e-6);
  hit = world->cast(0.0, 1, az_rad(6), el_rad(3));
  EXPECT_TRUE(hit.moving);
  hit = world->cast(0.0, 2, az_rad(2), el_rad(3));  // frame 2 has no mask
  EXPECT_TRUE(hit.hit);
  EXPECT_NEAR(hit.range_m, 2.0, 1e-6);
  EXPECT_FALSE(hit.has_truth);
  EXPECT_FALSE(hit.moving);
  EXPECT_EQ(hit.object, 0);
}

TEST(Replay, FramesBeyondTheEndHoldTheLast) {
  TempDir dir;
  const auto world = make_replay_world(write_recording(dir));
  for (std::uint32_t frame : {3u, 10u, 1000u}) {
    SCOPED_TRACE(frame);
    const sensor::WorldHit hit = world->cast(frame / 25.0, frame, az_rad(2), el_rad(3));
    EXPECT_NEAR(hit.range_m, 2.0, 1e-6);  // frame 2's box at columns 1..3
    EXPECT_FALSE(hit.has_truth);
    const auto pose = world->true_pose(frame / 25.0, frame);
    ASSERT_TRUE(pose.has_value());
    EXPECT_TRUE(pose->translation().isApprox(Eigen::Vector3d(0.2, 0.0, 1.0)));
    EXPECT_FALSE(
        world->moving_extent(frame / 25.0, frame, Field{50 * kDeg, 40 * kDeg}).has_value());
  }
  const auto pose = world->true_pose(0.04, 1);
  ASSERT_TRUE(pose.has_value());
  EXPECT_TRUE(pose->translation().isApprox(Eigen::Vector3d(0.1, 0.0, 1.0)));
}

TEST(Replay, MovingExtentMatchesTheMaskRows) {
  TempDir dir;
  const auto world = make_replay_world(write_recording(dir));
  // Frame 0: box rows 2..4 span elevations 10 .. -5 deg.
  auto extent = world->moving_extent(0.0, 0, Field{50 * kDeg, 40 * kDeg});
  ASSERT_TRUE(extent.has_value());
  ASSERT_EQ(extent->size(), 1u);
  EXPECT_NEAR((*extent)[0].top_rad, 10 * kDeg, 1e-12);
  EXPECT_NEAR((*extent)[0].bottom_rad, -5 * kDeg, 1e-12);
  // Box columns 3..5 look at 7.5, 2.5, -2.5 deg: a +-2 deg field sees none of them, +-3 deg two.
  extent = world->moving_extent(0.0, 0, Field{4 * kDeg, 40 * kDeg});
  ASSERT_TRUE(extent.has_value());
  EXPECT_TRUE(extent->empty());
  extent = world->moving_extent(0.0, 0, Field{6 * kDeg, 40 * kDeg});
  ASSERT_EQ(extent->size(), 1u);
  EXPECT_NEAR((*extent)[0].top_rad, 10 * kDeg, 1e-12);
  // Clipped to the vertical field +-5 deg.
  extent = world->moving_extent(0.0, 0, Field{50 * kDeg, 10 * kDeg});
  ASSERT_EQ(extent->size(), 1u);
  EXPECT_NEAR((*extent)[0].top_rad, 5 * kDeg, 1e-12);
  EXPECT_NEAR((*extent)[0].bottom_rad, -5 * kDeg, 1e-12);
  // Frame 1: the box (rows 2..4) and a pixel at row 6 (-10 .. -15 deg), column 0 (22.5 deg).
  extent = world->moving_extent(0.04, 1, Field{50 * kDeg, 40 * kDeg});
  ASSERT_EQ(extent->size(), 2u);
  EXPECT_NEAR((*extent)[0].top_rad, 10 * kDeg, 1e-12);
  EXPECT_NEAR((*extent)[0].bottom_rad, -5 * kDeg, 1e-12);
  EXPECT_NEAR((*extent)[1].top_rad, -10 * kDeg, 1e-12);
  EXPECT_NEAR((*extent)[1].bottom_rad, -15 * kDeg, 1e-12);
  EXPECT_NEAR(total_extent_rad(*extent), 20 * kDeg, 1e-12);
  // The box's columns now look at -2.5 .. -12.5 deg, the lone pixel's at 22.5 deg.
  extent = world->moving_extent(0.04, 1, Field{4 * kDeg, 40 * kDeg});
  EXPECT_EQ(extent->size(), 0u);
  extent = world->moving_extent(0.04, 1, Field{20 * kDeg, 40 * kDeg});
  ASSERT_EQ(extent->size(), 1u);
  EXPECT_NEAR((*extent)[0].bottom_rad, -5 * kDeg, 1e-12);
  extent = world->moving_extent(0.04, 1, Field{46 * kDeg, 40 * kDeg});
  EXPECT_EQ(extent->size(), 2u);
  // Frame 2: no mask.
  EXPECT_FALSE(world->moving_extent(0.08, 2, Field{50 * kDeg, 40 * kDeg}).has_value());
}

// A zoomed frame saved as scanned: 4 x 4 pixels over 20 x 20 deg, rows at 9, 1, 0, -1 deg.
fs::path write_zoomed(const TempDir& dir) {
  io::SequenceMeta meta = recording_meta();
  meta.width = 4;
  meta.height = 4;
  meta.fov_h_deg = 20.0;
  meta.fov_v_deg = 20.0;
  const fs::path folder = dir / "zoomed";
  io::RangeSequenceWriter writer(folder, meta, false);
  io::SequenceFrame f;
  f.range_m.create(4, 4);
  for (int i = 0; i < 4; ++i) f.range_m.row(i) = 2.0f + 0.1f * i;
  f.truth = cv::Mat1b(4, 4, kTruthBackground);
  f.truth(2, 1) = kTruthMoving;
  f.truth(0, 3) = kTruthMoving;
  f.row_elevation_rad = {9 * kDeg, 1 * kDeg, 0.0, -1 * kDeg};
  writer.write(f);
  f.row_elevation_rad.clear();  // frame 1: evenly spaced rows, 7.5 .. -7.5 deg
  writer.write(f);
  writer.finish();
  return folder;
}

TEST(Replay, FramesWithLinesUseTheirRowElevations) {
  TempDir dir;
  const auto world = make_replay_world(write_zoomed(dir));
  const double az = -2.5 * kDeg;  // column 2
  // 0.75 deg lies a quarter of the way from row 1 (1 deg, 2.1 m) to row 2 (0 deg, 2.2 m).
  sensor::WorldHit hit = world->cast(0.0, 0, az, 0.75 * kDeg);
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.range_m, 2.125, 1e-6);
  EXPECT_NEAR(world->cast(0.0, 0, az, 9 * kDeg).range_m, 2.0, 1e-6);
  EXPECT_NEAR(world->cast(0.0, 0, az, -1 * kDeg).range_m, 2.3, 1e-6);
  // The same angle in frame 1 (formula rows 7.5, 2.5, -2.5, -7.5): row 1.35.
  EXPECT_NEAR(world->cast(0.0, 1, az, 0.75 * kDeg).range_m, 2.135, 1e-6);
  // Moving rows: row 2 (0 deg) spans the midpoints 0.5 .. -0.5 deg; row 0 (9 deg) spans
  // 13 .. 5 deg (half its 8 deg spacing either side), clipped to the field's 10 deg.
  auto extent = world->moving_extent(0.0, 0, Field{20 * kDeg, 20 * kDeg});
  ASSERT_TRUE(extent.has_value());
  ASSERT_EQ(extent->size(), 2u);
  EXPECT_NEAR((*extent)[0].top_rad, 10 * kDeg, 1e-12);
  EXPECT_NEAR((*extent)[0].bottom_rad, 5 * kDeg, 1e-12);
  EXPECT_NEAR((*extent)[1].top_rad, 0.5 * kDeg, 1e-12);
  EXPECT_NEAR((*extent)[1].bottom_rad, -0.5 * kDeg, 1e-12);
  extent = world->moving_extent(0.0, 1, Field{20 * kDeg, 20 * kDeg});
  ASSERT_EQ(extent->size(), 2u);
  EXPECT_NEAR((*extent)[1].top_rad, 0.0, 1e-12);  // formula row 2: 0 .. -5 deg
  EXPECT_NEAR((*extent)[1].bottom_rad, -5 * kDeg, 1e-12);
}

TEST(Replay, PinholeRecording) {
  TempDir dir;
  io::SequenceMeta meta;
  meta.width = 8;
  meta.height = 6;
  meta.frame_rate_hz = 25.0;
  meta.max_range_m = 10.0;
  meta.projection = io::Projection::pinhole;
  meta.fx = meta.fy = 50.0;
  meta.cx = 3.5;
  meta.cy = 2.5;
  {
    io::RangeSequenceWriter writer(dir / "depth", meta, false);
    io::SequenceFrame f;
    f.range_m = cv::Mat1f(6, 8, 3.0f);
    f.truth = cv::Mat1b(6, 8, kTruthBackground);
    f.truth(0, 4) = kTruthMoving;  // top row, right of the axis
    writer.write(f);
    writer.finish();
  }
  const auto world = make_replay_world(dir / "depth");
  EXPECT_NEAR(world->info().fov_h_deg, 9.147842519801722, 1e-9);  // 2 atan(4 / 50)
  EXPECT_NEAR(world->info().fov_v_deg, 6.867260724901044, 1e-9);  // 2 atan(3 / 50)
  EXPECT_FALSE(world->true_pose(0.0, 0).has_value());
  // Along the optical axis (between the four centre pixels) the range is the sphere's 3 m.
  sensor::WorldHit hit = world->cast(0.0, 0, 0.0, 0.0);
  ASSERT_TRUE(hit.hit);
  EXPECT_NEAR(hit.range_m, 3.0, 0.001);
  EXPECT_FLOAT_EQ(hit.reflectivity, 0.5f);  // no intensity
  // Pixel (0, 4): u - cx = 0.5, v - cy = -2.5: azimuth atan(-0.01), elevation of its top edge
  // atan2(3 / 50, hypot(1, 0.01)) and bottom edge atan2(2 / 50, hypot(1, 0.01)).
  const Angles a = direction_angles(Eigen::Vector3d(1.0, -0.01, 0.05));
  hit = world->cast(0.0, 0, a.azimuth_rad, a.elevation_rad);
  EXPECT_TRUE(hit.moving);
  const auto extent = world->moving_extent(0.0, 0, Field{9 * kDeg, 6.8 * kDeg});
  ASSERT_TRUE(extent.has_value());
  ASSERT_EQ(extent->size(), 1u);
  EXPECT_NEAR((*extent)[0].top_rad, 3.4 * kDeg, 1e-12);  // clipped: 3.43 deg > 3.4 deg
  EXPECT_NEAR((*extent)[0].bottom_rad, std::atan2(0.04, std::hypot(1.0, 0.01)), 1e-12);
}

TEST(Replay, ScannerForWorldTakesFieldAndRateFromTheRecording) {
  sensor::WorldInfo info;
  info.fov_h_deg = 50.0;
  info.fov_v_deg = 40.0;
  info.frame_rate_hz = 20.0;
  const ScannerConfig config = scanner_for_world(info);
  EXPECT_DOUBLE_EQ(config.fov_h_deg, 50.0);
  EXPECT_DOUBLE_EQ(config.fov_v_deg, 40.0);
  EXPECT_DOUBLE_EQ(config.frame_rate_hz, 20.0);
  EXPECT_DOUBLE_EQ(config.sample_rate_hz, 1.0e6);  // from the TACO defaults
  EXPECT_EQ(ScanGeometry(config).samples_per_frame(), 50000);
  ScannerConfig base;
  base.blanking_share = 0.2;
  EXPECT_DOUBLE_EQ(scanner_for_world(info, base).blanking_share, 0.2);

  info.frame_rate_hz = 30.0;  // 1 MHz / 30 Hz is not a whole number of samples
  try {
    (void)scanner_for_world(info);
    ADD_FAILURE() << "accepted 30 Hz at 1 MHz";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "scanner.sample_rate_hz / scanner.frame_rate_hz") << e.what();
  }
  base = ScannerConfig{};
  base.sample_rate_hz = 1.2e6;
  EXPECT_EQ(ScanGeometry(scanner_for_world(info, base)).samples_per_frame(), 40000);
  info.fov_h_deg = 360.0;  // a spinning lidar's ring is beyond the mirror's field
  EXPECT_THROW((void)scanner_for_world(info, base), ConfigError);

  TempDir dir;
  const auto world = make_replay_world(write_recording(dir));
  const ScannerConfig from_recording = scanner_for_world(world->info());
  EXPECT_DOUBLE_EQ(from_recording.fov_h_deg, 50.0);
  EXPECT_DOUBLE_EQ(from_recording.fov_v_deg, 40.0);
  EXPECT_DOUBLE_EQ(from_recording.frame_rate_hz, 25.0);
}

TEST(Replay, ConfigAndSequenceErrors) {
  TempDir dir;
  const fs::path folder = write_recording(dir);
  ReplayConfig config;
  config.edge_jump_m = -0.1;
  try {
    (void)make_replay_world(folder, config);
    ADD_FAILURE() << "accepted a negative edge_jump_m";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "replay.edge_jump_m");
  }
  config = ReplayConfig{};
  config.cache_frames = 0;
  EXPECT_THROW((void)make_replay_world(folder, config), ConfigError);

  test::expect_format_error([&] { (void)make_replay_world(dir / "missing"); }, dir / "missing",
                            "no such");
  // A truncated frame: found when the world is made (validate_frames) ...
  const fs::path png = folder / "range/000002.png";
  const std::string bytes = test::read_text(png);
  test::write_text(png, bytes.substr(0, bytes.size() / 2));
  test::expect_format_error([&] { (void)make_replay_world(folder); }, png, "truncated");
  // ... or, without it, by the first cast into that frame.
  config = ReplayConfig{};
  config.validate_frames = false;
  const auto lazy = make_replay_world(folder, config);
  EXPECT_TRUE(lazy->cast(0.0, 0, 0.0, 0.0).hit);
  test::expect_format_error([&] { (void)lazy->cast(0.0, 2, 0.0, 0.0); }, png, "truncated");
}

TEST(Replay, ConcurrentCastsAgreeWithSequentialOnes) {
  TempDir dir;
  ReplayConfig config;
  config.cache_frames = 1;  // every frame switch evicts: the cache is exercised hard
  config.preload_max_mb = 0.0;
  const auto world = make_replay_world(write_recording(dir), config);
  const auto sweep = [&](std::uint32_t first_frame) {
    double sum = 0.0;
    for (int n = 0; n < 3000; ++n) {
      const std::uint32_t frame = (first_frame + n) % 3;
      const sensor::WorldHit hit =
          world->cast(0.0, frame, az_rad(0.37 * (n % 27)), el_rad(0.29 * (n % 25)));
      sum += hit.hit ? hit.range_m + (hit.moving ? 100.0 : 0.0) : -1.0;
    }
    return sum;
  };
  const double expected_a = sweep(0), expected_b = sweep(1);
  double a = 0.0, b = 0.0;
  std::thread ta([&] { a = sweep(0); });
  std::thread tb([&] { b = sweep(1); });
  ta.join();
  tb.join();
  EXPECT_DOUBLE_EQ(a, expected_a);
  EXPECT_DOUBLE_EQ(b, expected_b);
}

TEST(Replay, PreloadedAndCachedWorldsAnswerAlike) {
  TempDir dir;
  const auto folder = write_recording(dir);
  ReplayConfig cached;
  cached.preload_max_mb = 0.0;
  cached.cache_frames = 1;
  ReplayConfig tiny;  // a limit below the recording's size: not preloaded either
  tiny.preload_max_mb = 1e-6;
  const auto preloaded = make_replay_world(folder);
  const auto lazy = make_replay_world(folder, cached);
  const auto too_big = make_replay_world(folder, tiny);
  int hits = 0, moving = 0;
  for (int n = 0; n < 2000; ++n) {
    const std::uint32_t frame = static_cast<std::uint32_t>(n % 4);  // 3 frames: the last is held
    const double az = az_rad(0.41 * (n % 29)), el = el_rad(0.31 * (n % 23));
    const sensor::WorldHit a = preloaded->cast(0.0, frame, az, el);
    for (const auto* other : {lazy.get(), too_big.get()}) {
      const sensor::WorldHit b = other->cast(0.0, frame, az, el);
      ASSERT_EQ(a.hit, b.hit) << n;
      EXPECT_EQ(a.range_m, b.range_m) << n;
      EXPECT_EQ(a.reflectivity, b.reflectivity) << n;
      EXPECT_EQ(a.moving, b.moving) << n;
      EXPECT_EQ(a.has_truth, b.has_truth) << n;
    }
    hits += a.hit;
    moving += a.moving;
  }
  EXPECT_GT(hits, 1000);  // the sweep sees the recording, and its moving box
  EXPECT_GT(moving, 0);
  const auto ea = preloaded->moving_extent(0.0, 1, Field{1.5, 1.0});
  const auto eb = lazy->moving_extent(0.0, 1, Field{1.5, 1.0});
  ASSERT_TRUE(ea && eb);
  ASSERT_EQ(ea->size(), eb->size());
  ASSERT_FALSE(ea->empty());
  for (std::size_t i = 0; i < ea->size(); ++i) {
    EXPECT_EQ((*ea)[i].top_rad, (*eb)[i].top_rad);
    EXPECT_EQ((*ea)[i].bottom_rad, (*eb)[i].bottom_rad);
  }
}

}  // namespace
}  // namespace fovea::replay
