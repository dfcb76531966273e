// RangeSequenceReader: folder validation, frame decoding, the two projections.

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"
#include "sequence_detail.hpp"

namespace fovea::io {
namespace {

namespace fs = std::filesystem;
using detail::frame_name;

// Presence of each frame's file in one of the frame folders. Throws for stray entries and for
// files beyond the last frame. Entries are examined in name order so the error is the same on
// every file system.
std::vector<bool> list_frame_files(const fs::path& dir, const std::string& extension,
                                   std::uint32_t frames) {
  std::vector<bool> present(frames, false);
  std::vector<fs::path> entries;
  try {
    for (const auto& entry : fs::directory_iterator(dir)) entries.push_back(entry.path());
  } catch (const fs::filesystem_error& e) {
    throw FormatError(dir.string(), std::string("cannot list the folder: ") + e.what());
  }
  std::sort(entries.begin(), entries.end());
  const std::string expected = "six-digit frame names like " + frame_name(0, extension);
  for (const fs::path& path : entries) {
    const std::string name = path.filename().string();
    if (name.empty() || name.front() == '.') continue;  // hidden: .DS_Store, editors' files
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
      throw FormatError(path.string(), "unexpected folder inside " + dir.filename().string() +
                                           "/ (it holds only " + expected + ")");
    }
    const bool digits =
        name.size() == 6 + extension.size() &&
        std::all_of(name.begin(), name.begin() + 6, [](char c) { return c >= '0' && c <= '9'; }) &&
        name.compare(6, std::string::npos, extension) == 0;
    if (!digits) {
      throw FormatError(path.string(), "not a frame file name: " + dir.filename().string() +
                                           "/ holds only " + expected);
    }
    const auto index = static_cast<std::uint32_t>(std::stoul(name.substr(0, 6)));
    if (index >= frames) {
      throw FormatError(path.string(),
                        "extra frame file: sequence.json says " + std::to_string(frames) +
                            " frames, so frame files run from " + frame_name(0, extension) +
                            " to " + frame_name(frames - 1, extension));
    }
    present[index] = true;
  }
  return present;
}

// Throws for the first frame whose file is missing.
void require_every_frame(const std::vector<bool>& present, const fs::path& dir,
                         const std::string& extension, const std::string& why) {
  for (std::uint32_t i = 0; i < present.size(); ++i) {
    if (!present[i]) {
      throw FormatError((dir / frame_name(i, extension)).string(),
                        "missing frame file: " + why + " (frame files run from " +
                            frame_name(0, extension) + " without gaps)");
    }
  }
}

bool is_folder(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return false;
  if (!fs::is_directory(path, ec)) throw FormatError(path.string(), "must be a folder");
  return true;
}

std::string depth_name(int depth) {
  switch (depth) {
    case CV_8U:
      return "an 8-bit";
    case CV_16U:
      return "a 16-bit";
    case CV_8S:
      return "a signed 8-bit";
    case CV_16S:
      return "a signed 16-bit";
    case CV_32F:
      return "a 32-bit float";
    default:
      return "an unsupported";
  }
}

// Reads and decodes a PNG, checking signature, decodability, grey, bit depth and size.
cv::Mat load_png(const fs::path& path, const SequenceMeta& meta, bool allow_8, bool allow_16,
                 const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::error_code ec;
    throw FormatError(path.string(),
                      fs::exists(path, ec) ? "cannot open for reading" : "missing frame file");
  }
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() < 8 || !std::equal(kSignature, kSignature + 8, bytes.begin())) {
    throw FormatError(path.string(), "is not a PNG file (bad signature)");
  }
  // The size in the IHDR chunk (always first: bytes 16..23, big-endian) is checked before
  // decoding, so a small file claiming a huge image cannot make the decoder allocate it.
  if (bytes.size() >= 24 && std::equal(bytes.begin() + 12, bytes.begin() + 16, "IHDR")) {
    auto be32 = [&](std::size_t at) {
      return std::uint32_t{bytes[at]} << 24 | std::uint32_t{bytes[at + 1]} << 16 |
             std::uint32_t{bytes[at + 2]} << 8 | std::uint32_t{bytes[at + 3]};
    };
    const std::uint32_t w = be32(16), h = be32(20);
    if (w != static_cast<std::uint32_t>(meta.width) ||
        h != static_cast<std::uint32_t>(meta.height)) {
      throw FormatError(path.string(), "wrong image size " + std::to_string(w) + " x " +
                                           std::to_string(h) + ", sequence.json says " +
                                           std::to_string(meta.width) + " x " +
                                           std::to_string(meta.height) + " (width x height)");
    }
  }
  cv::Mat image;
  try {
    image = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw FormatError(path.string(), std::string("cannot decode the PNG: ") + e.what());
  }
  if (image.empty()) {
    throw FormatError(path.string(), "cannot decode the PNG (truncated or corrupt)");
  }
  const std::string expected = allow_8 && allow_16 ? "an 8- or 16-bit"
                               : allow_16          ? "a 16-bit"
                                                   : "an 8-bit";
  if (image.channels() != 1) {
    throw FormatError(path.string(), std::string(what) + " must be " + expected +
                                         " grey PNG, got a colour image with " +
                                         std::to_string(image.channels()) + " channels");
  }
  const bool depth_ok =
      (allow_8 && image.depth() == CV_8U) || (allow_16 && image.depth() == CV_16U);
  if (!depth_ok) {
    throw FormatError(path.string(), std::string(what) + " must be " + expected +
                                         " grey PNG, got " + depth_name(image.depth()) + " image");
  }
  if (image.cols != meta.width || image.rows != meta.height) {
    throw FormatError(path.string(), "wrong image size " + std::to_string(image.cols) + " x " +
                                         std::to_string(image.rows) + ", sequence.json says " +
                                         std::to_string(meta.width) + " x " +
                                         std::to_string(meta.height) + " (width x height)");
  }
  return image;
}

std::string trim(const std::string& line) {
  const auto first = line.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return {};
  const auto last = line.find_last_not_of(" \t\r\n");
  return line.substr(first, last - first + 1);
}

std::vector<double> read_lines_deg(const fs::path& path, const SequenceMeta& meta) {
  std::ifstream in(path);
  if (!in) throw FormatError(path.string(), "cannot open for reading");
  std::vector<double> elevation_deg;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string text = trim(line);
    if (text.empty()) continue;
    const auto value = detail::parse_double(text);
    if (!value) {
      throw FormatError(path.string(), "line " + std::to_string(number) + ": \"" + text +
                                           "\" is not a number (one elevation in degrees per row)");
    }
    elevation_deg.push_back(*value);
  }
  if (const auto problem = detail::check_lines_deg(elevation_deg, meta)) {
    throw FormatError(path.string(), *problem);
  }
  return elevation_deg;
}

std::vector<StampedPose> read_poses(const fs::path& path, std::uint32_t frames) {
  std::ifstream in(path);
  if (!in) throw FormatError(path.string(), "cannot open for reading");
  std::vector<StampedPose> poses;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string text = trim(line);
    if (text.empty() || text.front() == '#') continue;
    const std::string where = "line " + std::to_string(number) + ": ";
    std::istringstream tokens(text);
    std::vector<double> v;
    std::string token;
    while (tokens >> token) {
      const auto value = detail::parse_double(token);
      if (!value) {
        throw FormatError(path.string(), where + "\"" + token +
                                             "\" is not a number (expected \"timestamp tx ty tz "
                                             "qx qy qz qw\")");
      }
      v.push_back(*value);
    }
    if (v.size() != 8) {
      throw FormatError(path.string(), where + "has " + std::to_string(v.size()) +
                                           " values, expected 8 (\"timestamp tx ty tz qx qy qz "
                                           "qw\")");
    }
    if (!std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); })) {
      throw FormatError(path.string(), where + "holds a NaN or infinite value");
    }
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);  // (w, x, y, z)
    const double norm = q.norm();
    if (std::abs(norm - 1.0) > detail::kQuaternionTolerance) {
      throw FormatError(path.string(), where + "quaternion (qx qy qz qw) has norm " +
                                           detail::describe(norm) +
                                           ", must be a unit quaternion (within 1e-3)");
    }
    q.normalize();
    StampedPose pose;
    pose.time_s = v[0];
    pose.world_from_sensor = Pose::Identity();
    pose.world_from_sensor.linear() = q.toRotationMatrix();
    pose.world_from_sensor.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    poses.push_back(pose);
  }
  if (poses.size() != frames) {
    throw FormatError(path.string(), "has " + std::to_string(poses.size()) +
                                         " pose lines, sequence.json says " +
                                         std::to_string(frames) + " frames (one line per frame)");
  }
  return poses;
}

// Elevation spacing beyond an end row of a lines/ frame: the spacing to its neighbour, or the
// uniform spacing when that is zero (or there is no neighbour).
double end_spacing(std::span<const double> lines, bool top, double uniform_step) {
  const std::size_t n = lines.size();
  if (n < 2) return uniform_step;
  const double s = top ? lines[0] - lines[1] : lines[n - 2] - lines[n - 1];
  return s > 0.0 ? s : uniform_step;
}

}  // namespace

RangeSequenceReader::RangeSequenceReader(const std::filesystem::path& folder)
    : folder_(folder), meta_(read_meta(folder)) {
  const std::uint32_t n = meta_.frames;

  const fs::path range_dir = folder_ / "range";
  if (!is_folder(range_dir)) {
    throw FormatError(
        range_dir.string(),
        "missing folder: a range sequence needs range/ with one 16-bit PNG per frame");
  }
  require_every_frame(list_frame_files(range_dir, ".png", n), range_dir, ".png",
                      "range/ needs one PNG per frame");

  const fs::path intensity_dir = folder_ / "intensity";
  if (is_folder(intensity_dir)) {
    const auto present = list_frame_files(intensity_dir, ".png", n);
    has_intensity_ = std::find(present.begin(), present.end(), true) != present.end();
    if (has_intensity_) {
      require_every_frame(present, intensity_dir, ".png",
                          "intensity/ holds files, so it needs one for every frame");
    }
  }

  has_mask_.assign(n, false);
  const fs::path mask_dir = folder_ / "mask";
  if (is_folder(mask_dir)) has_mask_ = list_frame_files(mask_dir, ".png", n);
  frames_with_truth_ =
      static_cast<std::uint32_t>(std::count(has_mask_.begin(), has_mask_.end(), true));

  has_lines_.assign(n, false);
  const fs::path lines_dir = folder_ / "lines";
  if (is_folder(lines_dir)) has_lines_ = list_frame_files(lines_dir, ".txt", n);
  frames_with_lines_ =
      static_cast<std::uint32_t>(std::count(has_lines_.begin(), has_lines_.end(), true));
  if (frames_with_lines_ > 0 && meta_.projection != Projection::spherical) {
    const auto first = std::find(has_lines_.begin(), has_lines_.end(), true) - has_lines_.begin();
    throw FormatError((lines_dir / frame_name(static_cast<std::uint32_t>(first), ".txt")).string(),
                      "lines/ files are only allowed with the spherical projection (this "
                      "sequence is pinhole)");
  }

  const fs::path poses_path = folder_ / "poses.txt";
  std::error_code ec;
  if (fs::exists(poses_path, ec)) poses_ = read_poses(poses_path, n);

  fov_h_rad_ = deg_to_rad(meta_.fov_h_deg);
  az_center_rad_ = deg_to_rad(meta_.az_center_deg);
  az_left_rad_ = az_center_rad_ + 0.5 * fov_h_rad_;
  col_step_rad_ = fov_h_rad_ / meta_.width;
  el_top_rad_ = deg_to_rad(meta_.el_center_deg + 0.5 * meta_.fov_v_deg);
  row_step_rad_ = deg_to_rad(meta_.fov_v_deg) / meta_.height;
}

bool RangeSequenceReader::has_truth(std::uint32_t frame) const {
  return frame < has_mask_.size() && has_mask_[frame];
}

bool RangeSequenceReader::has_lines(std::uint32_t frame) const {
  return frame < has_lines_.size() && has_lines_[frame];
}

SequenceFrame RangeSequenceReader::read(std::uint32_t index) const {
  if (index >= meta_.frames) {
    throw std::out_of_range("range sequence " + folder_.string() + ": frame " +
                            std::to_string(index) + " requested, the sequence has " +
                            std::to_string(meta_.frames));
  }
  SequenceFrame frame;
  const int rows = meta_.height, cols = meta_.width;

  const cv::Mat1w counts =
      load_png(folder_ / "range" / frame_name(index, ".png"), meta_, false, true, "a range image");
  frame.range_m.create(rows, cols);
  for (int i = 0; i < rows; ++i) {
    const std::uint16_t* in = counts[i];
    float* out = frame.range_m[i];
    for (int j = 0; j < cols; ++j) {
      double r = in[j] * meta_.range_unit_m;
      if (meta_.projection == Projection::pinhole && in[j] != 0) {
        r *= detail::depth_to_range(meta_, i, j);
      }
      out[j] = static_cast<float>(r);
    }
  }

  if (has_intensity_) {
    const cv::Mat raw = load_png(folder_ / "intensity" / frame_name(index, ".png"), meta_, true,
                                 true, "an intensity image");
    raw.convertTo(frame.intensity, CV_32F, raw.depth() == CV_8U ? 1.0 / 255.0 : 1.0 / 65535.0);
  }

  if (has_truth(index)) {
    const cv::Mat raw =
        load_png(folder_ / "mask" / frame_name(index, ".png"), meta_, true, false, "a mask");
    cv::Mat1b lut(1, 256, kTruthUnknown);
    lut(0, kTruthBackground) = kTruthBackground;
    lut(0, kTruthMoving) = kTruthMoving;
    cv::LUT(raw, lut, frame.truth);
  }

  if (has_lines(index)) {
    const auto deg = read_lines_deg(folder_ / "lines" / frame_name(index, ".txt"), meta_);
    frame.row_elevation_rad.reserve(deg.size());
    for (double d : deg) frame.row_elevation_rad.push_back(deg_to_rad(d));
  }

  if (!poses_.empty()) frame.pose = poses_[index];
  return frame;
}

void RangeSequenceReader::validate_all() const {
  for (std::uint32_t i = 0; i < meta_.frames; ++i) (void)read(i);
}

Eigen::Vector3d RangeSequenceReader::pixel_ray(double row, double col) const {
  return pixel_ray(row, col, {});
}

Eigen::Vector3d RangeSequenceReader::pixel_ray(double row, double col,
                                               std::span<const double> lines) const {
  if (meta_.projection == Projection::pinhole) {
    return Eigen::Vector3d(1.0, -(col - meta_.cx) / meta_.fx, -(row - meta_.cy) / meta_.fy)
        .normalized();
  }
  const double az = az_left_rad_ - (col + 0.5) * col_step_rad_;
  double el = el_top_rad_ - (row + 0.5) * row_step_rad_;
  if (!lines.empty()) {
    const int n = static_cast<int>(lines.size());
    if (row <= 0.0 || n == 1) {
      el = lines[0] - row * end_spacing(lines, true, row_step_rad_);
    } else if (row >= n - 1) {
      el = lines[n - 1] - (row - (n - 1)) * end_spacing(lines, false, row_step_rad_);
    } else {
      const int i0 = static_cast<int>(std::floor(row));
      const double t = row - i0;
      el = lines[i0] + t * (lines[i0 + 1] - lines[i0]);
    }
  }
  return ray_direction(az, el);
}

bool RangeSequenceReader::ray_pixel(const Eigen::Vector3d& direction, double& row,
                                    double& col) const {
  return ray_pixel(direction, {}, row, col);
}

bool RangeSequenceReader::ray_pixel(const Eigen::Vector3d& direction, std::span<const double> lines,
                                    double& row, double& col) const {
  if (meta_.projection == Projection::pinhole) {
    if (!lines.empty() && lines.size() != static_cast<std::size_t>(meta_.height)) return false;
    if (!(direction.x() > 0.0)) return false;
    const double u = meta_.cx - meta_.fx * direction.y() / direction.x();
    const double v = meta_.cy - meta_.fy * direction.z() / direction.x();
    if (!(u >= -0.5 && u < meta_.width - 0.5 && v >= -0.5 && v < meta_.height - 0.5)) return false;
    row = v;
    col = u;
    return true;
  }
  const Angles a = direction_angles(direction);
  return angles_pixel(a.azimuth_rad, a.elevation_rad, lines, row, col);
}

bool RangeSequenceReader::angles_pixel(double azimuth_rad, double elevation_rad,
                                       std::span<const double> lines, double& row,
                                       double& col) const {
  if (!lines.empty() && lines.size() != static_cast<std::size_t>(meta_.height)) return false;
  if (meta_.projection == Projection::pinhole || std::abs(elevation_rad) > 0.5 * kPi) {
    const Eigen::Vector3d d = ray_direction(azimuth_rad, elevation_rad);
    if (meta_.projection == Projection::pinhole) return ray_pixel(d, lines, row, col);
    const Angles a = direction_angles(d);
    azimuth_rad = a.azimuth_rad;
    elevation_rad = a.elevation_rad;
  }
  const double w = meta_.width, h = meta_.height;
  // Azimuth relative to the field's centre, wrapped into [-pi, pi].
  // (std::remainder is the identity on [-pi, pi], the common case: skip its cost there.)
  const double offset = azimuth_rad - az_center_rad_;
  const double delta = std::abs(offset) <= kPi ? offset : std::remainder(offset, 2.0 * kPi);
  double c = (0.5 * fov_h_rad_ - delta) / col_step_rad_ - 0.5;
  if (c >= w - 0.5 && meta_.fov_h_deg >= 360.0) c -= w;  // a full circle wraps
  if (!(c >= -0.5 && c < w - 0.5)) return false;

  double r = 0.0;
  if (lines.empty()) {
    r = (el_top_rad_ - elevation_rad) / row_step_rad_ - 0.5;
  } else {
    const int n = static_cast<int>(lines.size());
    // First row strictly below the ray (rows are non-increasing).
    const auto k =
        static_cast<int>(std::partition_point(lines.begin(), lines.end(),
                                              [&](double e) { return e >= elevation_rad; }) -
                         lines.begin());
    if (k == 0) {
      r = -(elevation_rad - lines[0]) / end_spacing(lines, true, row_step_rad_);
    } else if (k == n) {
      r = (n - 1) + (lines[n - 1] - elevation_rad) / end_spacing(lines, false, row_step_rad_);
    } else {
      r = (k - 1) + (lines[k - 1] - elevation_rad) / (lines[k - 1] - lines[k]);
    }
  }
  if (!(r >= -0.5 && r < h - 0.5)) return false;
  row = r;
  col = c;
  return true;
}

}  // namespace fovea::io
