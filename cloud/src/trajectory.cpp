#include "fovea/cloud/trajectory.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include <Eigen/Geometry>

#include "fovea/core/errors.hpp"

namespace fovea::cloud {
namespace {

namespace fs = std::filesystem;

std::vector<double> numbers(const std::string& line, const std::string& where) {
  std::vector<double> v;
  const char* p = line.data();
  const char* end = line.data() + line.size();
  while (true) {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\r' || *p == ',')) ++p;
    if (p == end) break;
    double x = 0.0;
    const auto r = std::from_chars(p, end, x);
    if (r.ec != std::errc() || !std::isfinite(x))
      throw FormatError(where, "'" + std::string(p, std::min<std::size_t>(end - p, 30)) +
                                   "' is not a finite number");
    v.push_back(x);
    p = r.ptr;
  }
  return v;
}

}  // namespace

PosesFile read_poses(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw FormatError(path.string(), "cannot be opened");
  PosesFile out;
  std::string line;
  std::size_t line_no = 0, columns = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::string where = path.string() + ":" + std::to_string(line_no);
    const std::vector<double> v = numbers(line, where);
    if (v.size() != 8 && v.size() != 12)
      throw FormatError(where, std::to_string(v.size()) +
                                   " numbers (TUM: 8, timestamp tx ty tz qx qy qz qw; KITTI: 12, "
                                   "a row-major 3 x 4 matrix)");
    if (columns != 0 && v.size() != columns)
      throw FormatError(where, "mixes " + std::to_string(columns) + "- and " +
                                   std::to_string(v.size()) + "-column lines");
    columns = v.size();
    StampedPose sp;
    if (columns == 8) {
      Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
      if (std::abs(q.norm() - 1.0) > 1e-3)
        throw FormatError(where, "quaternion is not unit length (|q| = " +
                                     std::to_string(q.norm()) + ")");
      sp.time_s = v[0];
      sp.world_from_sensor = Pose::Identity();
      sp.world_from_sensor.linear() = q.normalized().toRotationMatrix();
      sp.world_from_sensor.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    } else {
      Eigen::Matrix3d r;
      r << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
      if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-4 ||
          r.determinant() < 0.0)
        throw FormatError(where, "rotation is not orthonormal (not a rigid pose)");
      sp.world_from_sensor = Pose::Identity();
      sp.world_from_sensor.linear() = Eigen::Quaterniond(r).normalized().toRotationMatrix();
      sp.world_from_sensor.translation() = Eigen::Vector3d(v[3], v[7], v[11]);
    }
    out.poses.push_back(sp);
  }
  if (out.poses.empty()) throw FormatError(path.string(), "holds no poses");
  out.has_times = columns == 8;
  return out;
}

std::vector<double> read_timestamps(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw FormatError(path.string(), "cannot be opened");
  std::vector<double> out;
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string where = path.string() + ":" + std::to_string(line_no);
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    double t = 0.0;
    int y = 0, mo = 0, d = 0, h = 0, mi = 0;
    double s = 0.0;
    char tail = 0;
    if (std::sscanf(line.c_str() + first, "%4d-%2d-%2d %2d:%2d:%lf%c", &y, &mo, &d, &h, &mi, &s,
                    &tail) >= 6) {
      if (h > 23 || mi > 59 || !(s >= 0.0 && s < 61.0))
        throw FormatError(where, "bad time of day");
      t = h * 3600.0 + mi * 60.0 + s;
    } else {
      const std::vector<double> v = numbers(line, where);
      if (v.size() != 1)
        throw FormatError(where, "expected one time (seconds, or YYYY-MM-DD HH:MM:SS.f)");
      t = v[0];
    }
    if (!out.empty() && t < out.back())
      throw FormatError(where, "time decreases");
    out.push_back(t);
  }
  if (out.empty()) throw FormatError(path.string(), "holds no timestamps");
  return out;
}

double frame_rate_from_times(const std::vector<double>& times_s, const std::string& source) {
  if (times_s.size() < 2)
    throw FormatError(source, "fewer than two timestamps: give --frame-rate");
  std::vector<double> dt;
  for (std::size_t i = 1; i < times_s.size(); ++i) {
    const double d = times_s[i] - times_s[i - 1];
    if (!(d > 0.0))
      throw FormatError(source, "timestamps " + std::to_string(i - 1) + " and " +
                                    std::to_string(i) + " are not increasing");
    dt.push_back(d);
  }
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  return 1.0 / dt[dt.size() / 2];
}

}  // namespace fovea::cloud
