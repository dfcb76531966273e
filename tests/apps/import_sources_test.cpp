// `fovea import` of the same lidar sweeps from a folder of PCD files and from the PointCloud2
// messages of an MCAP file: both importers find the same lasers (from a "ring" field, or from
// the points' scan order when there is none) and write the same range sequence. The sweeps are
// a spinning lidar's whose lasers sit off the origin (as on an HDL-64E), so a laser's near
// returns look higher and the elevation histogram alone cannot tell the lasers apart.

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <gtest/gtest.h>

#include "fovea/io/range_sequence.hpp"
#include "fovea/mcap/writer.hpp"
#include "fovea/ros/cdr.hpp"
#include "fovea/ros/messages.hpp"

namespace {

namespace fs = std::filesystem;

constexpr std::uint32_t kSweeps = 4;
const std::vector<double> kLasers = {2.0, 1.7, 1.4, 1.1, 0.8, 0.5, 0.2, -0.1, -0.5, -1.0};

struct Point {
  Eigen::Vector3f xyz;
  std::uint16_t ring;
};

// Sweep k: laser by laser, one turn each from 10 deg; ranges 3-30 m, each laser's points lifted
// by 0.1 m (its offset from the origin), and a box 1 deg further left each sweep.
std::vector<Point> sweep(std::uint32_t k) {
  std::vector<Point> pts;
  for (std::size_t l = 0; l < kLasers.size(); ++l)
    for (int i = 0; i < 720; ++i) {
      const double az = std::remainder(10.25 + 0.5 * i, 360.0);
      const bool box = std::abs(std::remainder(az - 5.0 - k, 360.0)) < 3.0;
      const double r = box ? 4.0 : 3.0 + (i * 7) % 28;
      const double el = (kLasers[l] + 0.1 / r * 180.0 / M_PI) * M_PI / 180.0;
      const double a = az * M_PI / 180.0;
      pts.push_back({Eigen::Vector3f(static_cast<float>(r * std::cos(el) * std::cos(a)),
                                     static_cast<float>(r * std::cos(el) * std::sin(a)),
                                     static_cast<float>(r * std::sin(el))),
                     static_cast<std::uint16_t>(l)});
    }
  return pts;
}

void write_pcd(const fs::path& file, const std::vector<Point>& pts, bool ring) {
  std::ofstream out(file, std::ios::binary);
  out << "VERSION 0.7\nFIELDS x y z" << (ring ? " ring" : "") << "\nSIZE 4 4 4"
      << (ring ? " 2" : "") << "\nTYPE F F F" << (ring ? " U" : "") << "\nCOUNT 1 1 1"
      << (ring ? " 1" : "") << "\nWIDTH " << pts.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
      << "POINTS " << pts.size() << "\nDATA binary\n";
  for (const Point& p : pts) {
    out.write(reinterpret_cast<const char*>(p.xyz.data()), 12);
    if (ring) out.write(reinterpret_cast<const char*>(&p.ring), 2);
  }
}

// An unorganised PointCloud2 of x y z (float32) and, with `ring`, a uint16 ring.
std::vector<std::uint8_t> point_cloud2(const std::vector<Point>& pts, std::uint32_t k, bool ring) {
  const std::uint32_t step = ring ? 14 : 12;
  fovea::ros::CdrWriter c;
  c.i32(static_cast<std::int32_t>(100 + k / 10));
  c.u32((k % 10) * 100'000'000u);  // 10 Hz
  c.string("velodyne");
  c.u32(1);
  c.u32(static_cast<std::uint32_t>(pts.size()));
  c.sequence_length(ring ? 4 : 3);
  const char* names[] = {"x", "y", "z", "ring"};
  for (std::uint32_t f = 0; f < (ring ? 4u : 3u); ++f) {
    c.string(names[f]);
    c.u32(4 * f);
    c.u8(f < 3 ? 7 : 4);  // FLOAT32, UINT16
    c.u32(1);
  }
  c.boolean(false);
  c.u32(step);
  c.u32(step * static_cast<std::uint32_t>(pts.size()));
  std::vector<std::uint8_t> data(step * pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    std::memcpy(data.data() + i * step, pts[i].xyz.data(), 12);
    if (ring) std::memcpy(data.data() + i * step + 12, &pts[i].ring, 2);
  }
  c.bytes(data);
  c.boolean(true);
  return c.take();
}

// Runs the fovea binary; returns its exit code and puts its output in `output`.
int fovea(const std::string& args, std::string& output) {
  const std::string cmd = std::string(FOVEA_BINARY) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return -1;
  char buffer[4096];
  output.clear();
  while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

class ImportSources : public ::testing::TestWithParam<bool> {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("fovea_import_sources_" + std::to_string(::getpid()) + (GetParam() ? "_ring" : ""));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "sweeps");
    fovea::mcap::McapWriter writer(dir_ / "sweeps.mcap");
    const fovea::ros::ChannelId channel = writer.advertise(
        fovea::ros::cdr_channel("/points", fovea::ros::point_cloud2_schema()));
    for (std::uint32_t k = 0; k < kSweeps; ++k) {
      const std::vector<Point> pts = sweep(k);
      char name[16];
      std::snprintf(name, sizeof name, "%06u.pcd", k);
      write_pcd(dir_ / "sweeps" / name, pts, GetParam());
      const std::uint64_t t = 100'000'000'000ull + k * 100'000'000ull;
      writer.publish(channel, t, t, point_cloud2(pts, k, GetParam()));
    }
    writer.close();
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_P(ImportSources, FolderAndMcapFindTheSameLasersAndWriteTheSameFrames) {
  std::string folder_out, mcap_out;
  const std::string rows = " --rows lasers --max-range 40 --range-unit 0.001";
  ASSERT_EQ(fovea("import " + (dir_ / "sweeps").string() + " " + (dir_ / "from_folder").string() +
                      " --frame-rate 10" + rows,
                  folder_out),
            0)
      << folder_out;
  ASSERT_EQ(fovea("import " + (dir_ / "sweeps.mcap").string() + " " +
                      (dir_ / "from_mcap").string() + " --topic /points" + rows,
                  mcap_out),
            0)
      << mcap_out;
  const std::string lasers = "10 distinct rings in the first sweep";
  const std::string scan_order = "(from the scan order: no ring field)";
  for (const std::string* out : {&folder_out, &mcap_out}) {
    EXPECT_NE(out->find(lasers), std::string::npos) << *out;
    EXPECT_EQ(out->find(scan_order) != std::string::npos, !GetParam()) << *out;
  }

  fovea::io::RangeSequenceReader folder(dir_ / "from_folder");
  fovea::io::RangeSequenceReader mcap(dir_ / "from_mcap");
  ASSERT_EQ(folder.meta().height, static_cast<int>(kLasers.size()));
  ASSERT_EQ(mcap.meta().height, folder.meta().height);
  ASSERT_EQ(mcap.meta().width, folder.meta().width);
  ASSERT_EQ(mcap.meta().frames, kSweeps);
  for (std::uint32_t k = 0; k < kSweeps; ++k) {
    const fovea::io::SequenceFrame a = folder.read(k);
    const fovea::io::SequenceFrame b = mcap.read(k);
    EXPECT_EQ(a.row_elevation_rad, b.row_elevation_rad) << "frame " << k;
    ASSERT_EQ(a.range_m.size(), b.range_m.size());
    EXPECT_EQ(cv::norm(a.range_m, b.range_m, cv::NORM_INF), 0.0) << "frame " << k;
    // Every laser's row holds its own laser's points: no row is empty.
    for (int r = 0; r < a.range_m.rows; ++r)
      EXPECT_GT(cv::countNonZero(a.range_m.row(r)), a.range_m.cols / 2) << "frame " << k << " row " << r;
  }
}

INSTANTIATE_TEST_SUITE_P(Lasers, ImportSources, ::testing::Bool(),
                         [](const auto& info) { return info.param ? "WithRing" : "ScanOrder"; });

}  // namespace
