// A folder of sweeps into a range sequence: the result is a valid sequence whose pixels hold the
// points written, side files (poses, timestamps) are used and checked, folder-level errors name
// the file.
#include <gtest/gtest.h>

#include <cmath>

#include "fovea/cloud/import.hpp"
#include "fovea/cloud/trajectory.hpp"
#include "fovea/core/errors.hpp"
#include "fovea/io/range_sequence.hpp"
#include "sweep_writers.hpp"

namespace fovea::test {
namespace {

const std::vector<double> kLasers = {2.0, 1.0, 0.0, -1.0, -2.0, -3.5, -5.0, -7.0};

// Sweep k: the laser rings at 15 m plus an object ahead at 5 m, at azimuth 0.3 + k deg and the
// laser at -1 deg.
std::vector<TestPoint> sweep_k(int k) {
  std::vector<TestPoint> pts = ring_sweep(kLasers, 0.5, 15.0);
  pts.push_back(at(0.3 + k, -1.0, 5.0, 0.9f));
  pts.push_back({0, 0, 0, 0});  // the dummy of real HDL-64E sweeps
  return pts;
}

void write_folder(const TempDir& dir, int sweeps) {
  fs::create_directories(dir / "src");
  for (int k = 0; k < sweeps; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "%010d.pcd", k);
    write_text(dir / "src" / name, pcd_binary(sweep_k(k), k == 1 ? 3906 : 0));
  }
}

TEST(Import, EvenRowsGiveAValidSequenceHoldingThePoints) {
  TempDir dir;
  write_folder(dir, 3);
  cloud::ImportOptions o;
  o.frame_rate_hz = 10.0;
  o.projection.width = 180;  // 0.5 deg columns over the forward 90 deg
  const cloud::ImportSummary s = cloud::import_folder(dir / "src", dir / "out", o);
  EXPECT_EQ(s.sweeps, 3u);
  EXPECT_EQ(s.padded_files, 1u);
  EXPECT_EQ(s.padding_bytes, 3906u);
  EXPECT_EQ(s.stats.zero_range, 3u);
  EXPECT_EQ(s.laser_rows_found, kLasers.size());
  EXPECT_EQ(s.projection.fov_h_deg, 90.0);

  const io::RangeSequenceReader r(dir / "out");
  r.validate_all();
  EXPECT_EQ(r.meta().frames, 3u);
  EXPECT_EQ(r.meta().name, "src");
  EXPECT_EQ(r.meta().frame_rate_hz, 10.0);
  EXPECT_TRUE(r.has_intensity());
  EXPECT_FALSE(r.has_poses());
  for (std::uint32_t k = 0; k < 3; ++k) {
    const io::SequenceFrame f = r.read(k);
    double row = 0, col = 0;
    ASSERT_TRUE(r.ray_pixel(ray_direction((0.3 + k) * M_PI / 180, -1.0 * M_PI / 180), row, col));
    const int i = static_cast<int>(std::lround(row)), j = static_cast<int>(std::lround(col));
    EXPECT_NEAR(f.range_m(i, j), 5.0, r.meta().range_unit_m) << k;
    EXPECT_NEAR(f.intensity(i, j), 0.9, 1e-4) << k;
  }
}

TEST(Import, LaserRowsGoToLinesAndMatchTheRings) {
  TempDir dir;
  write_folder(dir, 2);
  cloud::ImportOptions o;
  o.frame_rate_hz = 10.0;
  o.projection.rows = "lasers";
  cloud::import_folder(dir / "src", dir / "out", o);
  const io::RangeSequenceReader r(dir / "out");
  r.validate_all();
  EXPECT_EQ(r.meta().height, static_cast<int>(kLasers.size()));
  EXPECT_EQ(r.frames_with_lines(), 2u);
  const io::SequenceFrame f = r.read(0);
  ASSERT_EQ(f.row_elevation_rad.size(), kLasers.size());
  for (std::size_t i = 0; i < kLasers.size(); ++i)
    EXPECT_NEAR(f.row_elevation_rad[i] * 180 / M_PI, kLasers[i], 0.02) << i;
  // Every row is a ring at 15 m, full across, except the object's pixel.
  EXPECT_EQ(cv::countNonZero(f.range_m), f.range_m.rows * f.range_m.cols);
}

TEST(Import, PosesAndTimestampsAreUsed) {
  TempDir dir;
  write_folder(dir, 3);
  write_text(dir / "src" / "timestamps.txt",
             "2011-09-26 13:02:25.100000000\n2011-09-26 13:02:25.200000000\n"
             "2011-09-26 13:02:25.300000000\n");
  write_text(dir / "poses.txt",
             "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0.75 0 1 0 0 0 0 1 0\n1 0 0 1.5 0 1 0 0 0 0 1 0\n");
  cloud::ImportOptions o;
  o.poses = dir / "poses.txt";
  const cloud::ImportSummary s = cloud::import_folder(dir / "src", dir / "out", o);
  EXPECT_NEAR(s.frame_rate_hz, 10.0, 1e-6);
  const io::RangeSequenceReader r(dir / "out");
  ASSERT_TRUE(r.has_poses());
  EXPECT_NEAR(r.poses()[2].world_from_sensor.translation().x(), 1.5, 1e-12);
  EXPECT_NEAR(r.poses()[1].time_s, 0.1, 1e-6);
}

TEST(Import, TumPosesGiveTheFrameRate) {
  TempDir dir;
  write_folder(dir, 2);
  write_text(dir / "tum.txt", "# t tx ty tz qx qy qz qw\n5.0 0 0 0 0 0 0 1\n5.05 1 0 0 0 0 0 1\n");
  cloud::ImportOptions o;
  o.poses = dir / "tum.txt";
  const cloud::ImportSummary s = cloud::import_folder(dir / "src", dir / "out", o);
  EXPECT_NEAR(s.frame_rate_hz, 20.0, 1e-6);
}

TEST(Import, FolderLevelErrorsNameTheFile) {
  TempDir dir;
  write_folder(dir, 2);
  cloud::ImportOptions o;
  // No frame rate anywhere.
  EXPECT_THROW(cloud::import_folder(dir / "src", dir / "out", o), ConfigError);
  o.frame_rate_hz = 10.0;
  // Poses for another number of sweeps.
  write_text(dir / "poses.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n");
  o.poses = dir / "poses.txt";
  expect_format_error([&] { cloud::import_folder(dir / "src", dir / "out", o); },
                      dir / "poses.txt", "1 poses for 2 sweeps");
  write_text(dir / "poses.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n2 0 0 0 0 1 0 0 0 0 1 0\n");
  expect_format_error([&] { cloud::import_folder(dir / "src", dir / "out", o); },
                      dir / "poses.txt:2", "not orthonormal");
  o.poses.reset();
  // A sweep with other fields.
  write_text(dir / "src" / "0000000009.pcd",
             pcd_header(1, "binary", "x y z", "4 4 4", "F F F", "1 1 1") + records({}) +
                 std::string(12, '\0'));
  expect_format_error([&] { cloud::import_folder(dir / "src", dir / "out", o); },
                      dir / "src" / "0000000009.pcd", "differs from the first sweep's");
  // A bad sweep is named by the parser.
  write_text(dir / "src" / "0000000009.pcd", "VERSION 0.7\n");
  expect_format_error([&] { cloud::import_folder(dir / "src", dir / "out", o); },
                      dir / "src" / "0000000009.pcd", "no DATA line");
  // Timestamps of another count.
  fs::remove(dir / "src" / "0000000009.pcd");
  write_text(dir / "src" / "timestamps.txt", "0.1\n");
  expect_format_error([&] { cloud::import_folder(dir / "src", dir / "out", o); },
                      dir / "src" / "timestamps.txt", "1 timestamps for 2 sweeps");
}

TEST(Import, OnlyDummiesIsAnError) {
  TempDir dir;
  fs::create_directories(dir / "src");
  write_text(dir / "src" / "a.bin", kitti_bin({{0, 0, 0, 0}}));
  cloud::ImportOptions o;
  o.frame_rate_hz = 10;
  expect_format_error([&] { cloud::import_folder(dir / "src", dir / "out", o); }, dir / "src",
                      "no sweep holds a point");
}

TEST(Trajectory, PosesAndTimestampErrors) {
  TempDir dir;
  write_text(dir / "p.txt", "0 0 0 0 0 0 0 2\n");
  expect_format_error([&] { cloud::read_poses(dir / "p.txt"); }, dir / "p.txt:1",
                      "not unit length");
  write_text(dir / "p.txt", "0 0 0 0 0 0 0 1\n1 0 0 0 1 0 0 0 0 0 1 0\n");
  expect_format_error([&] { cloud::read_poses(dir / "p.txt"); }, dir / "p.txt:2", "mixes");
  write_text(dir / "p.txt", "0 0 nan 0 0 0 0 1\n");
  expect_format_error([&] { cloud::read_poses(dir / "p.txt"); }, dir / "p.txt:1",
                      "not a finite number");
  write_text(dir / "t.txt", "0.2\n0.1\n");
  expect_format_error([&] { cloud::read_timestamps(dir / "t.txt"); }, dir / "t.txt:2",
                      "time decreases");
  EXPECT_NEAR(cloud::frame_rate_from_times({0.0, 0.1, 0.2, 0.31}, "x"), 10.0, 1e-9);
  EXPECT_THROW(cloud::frame_rate_from_times({0.0, 0.0}, "x"), FormatError);
}

}  // namespace
}  // namespace fovea::test
