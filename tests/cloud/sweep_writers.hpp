#pragma once
// Writers of small sweep files for the cloud tests: PCD (ascii, binary, binary_compressed with
// liblzf's compressor), PLY (ascii, binary little-endian) and KITTI .bin, from points given.

#include <lzf.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "../io/sequence_fixtures.hpp"

namespace fovea::test {

struct TestPoint {
  float x = 0, y = 0, z = 0, intensity = 0;
};

/// A point at range r along (azimuth, elevation) in degrees.
inline TestPoint at(double az_deg, double el_deg, double r, float intensity = 0.5f) {
  const double a = az_deg * std::numbers::pi / 180.0, e = el_deg * std::numbers::pi / 180.0;
  return {static_cast<float>(r * std::cos(e) * std::cos(a)),
          static_cast<float>(r * std::cos(e) * std::sin(a)), static_cast<float>(r * std::sin(e)),
          intensity};
}

inline std::string pcd_header(std::size_t n, const std::string& data,
                              const std::string& fields = "x y z intensity",
                              const std::string& sizes = "4 4 4 4",
                              const std::string& types = "F F F F",
                              const std::string& counts = "1 1 1 1") {
  std::ostringstream h;
  h << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS " << fields
    << "\nSIZE " << sizes << "\nTYPE " << types << "\nCOUNT " << counts << "\nWIDTH " << n
    << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n << "\nDATA " << data << "\n";
  return h.str();
}

inline std::string float_bytes(const std::vector<float>& v) {
  std::string s(v.size() * 4, '\0');
  if (!v.empty()) std::memcpy(s.data(), v.data(), s.size());  // an empty vector's data() may be null
  return s;
}

/// Interleaved x y z intensity float32 records.
inline std::string records(const std::vector<TestPoint>& pts) {
  std::vector<float> v;
  for (const TestPoint& p : pts) v.insert(v.end(), {p.x, p.y, p.z, p.intensity});
  return float_bytes(v);
}

inline std::string pcd_ascii(const std::vector<TestPoint>& pts) {
  std::ostringstream s;
  s.precision(9);
  s << pcd_header(pts.size(), "ascii");
  for (const TestPoint& p : pts) s << p.x << " " << p.y << " " << p.z << " " << p.intensity << "\n";
  return s.str();
}

inline std::string pcd_binary(const std::vector<TestPoint>& pts, std::size_t padding = 0) {
  return pcd_header(pts.size(), "binary") + records(pts) + std::string(padding, '\0');
}

inline std::string pcd_compressed(const std::vector<TestPoint>& pts) {
  // Field-major: all x, then all y, all z, all intensity.
  std::vector<float> v;
  for (int f = 0; f < 4; ++f)
    for (const TestPoint& p : pts) v.push_back(f == 0 ? p.x : f == 1 ? p.y : f == 2 ? p.z : p.intensity);
  const std::string raw = float_bytes(v);
  std::string out(raw.size() * 2 + 64, '\0');
  const unsigned n = lzf_compress(raw.data(), static_cast<unsigned>(raw.size()), out.data(),
                                  static_cast<unsigned>(out.size()));
  EXPECT_GT(n, 0u);
  out.resize(n);
  std::uint32_t sizes[2] = {n, static_cast<std::uint32_t>(raw.size())};
  std::string sz(8, '\0');
  std::memcpy(sz.data(), sizes, 8);
  return pcd_header(pts.size(), "binary_compressed") + sz + out;
}

inline std::string ply_header(std::size_t n, const std::string& format,
                              const std::string& props = "property float x\nproperty float y\n"
                                                         "property float z\nproperty float intensity\n") {
  return "ply\nformat " + format + " 1.0\ncomment written by a test\nelement vertex " +
         std::to_string(n) + "\n" + props + "end_header\n";
}

inline std::string ply_ascii(const std::vector<TestPoint>& pts) {
  std::ostringstream s;
  s.precision(9);
  s << ply_header(pts.size(), "ascii");
  for (const TestPoint& p : pts) s << p.x << " " << p.y << " " << p.z << " " << p.intensity << "\n";
  return s.str();
}

inline std::string ply_binary(const std::vector<TestPoint>& pts) {
  return ply_header(pts.size(), "binary_little_endian") + records(pts);
}

inline std::string kitti_bin(const std::vector<TestPoint>& pts) { return records(pts); }

inline std::span<const std::byte> bytes(const std::string& s) {
  return {reinterpret_cast<const std::byte*>(s.data()), s.size()};
}

/// A spinning lidar's sweep: `lasers` at the given elevations, one point per `az_step_deg`
/// around the full turn, every point at range `range_m`.
inline std::vector<TestPoint> ring_sweep(const std::vector<double>& elevations_deg,
                                         double az_step_deg, double range_m) {
  std::vector<TestPoint> pts;
  const int steps = static_cast<int>(std::lround(360.0 / az_step_deg));
  for (double e : elevations_deg)
    for (int k = 0; k < steps; ++k) pts.push_back(at(-180.0 + (k + 0.5) * az_step_deg, e, range_m));
  return pts;
}

}  // namespace fovea::test
