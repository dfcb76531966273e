// RangeSequenceWriter: frames to PNG/text files, sequence.json last.

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"
#include "sequence_detail.hpp"

namespace fovea::io {
namespace {

namespace fs = std::filesystem;
using detail::frame_name;

constexpr const char* kFrameFolders[] = {"range", "intensity", "mask", "lines"};

void write_png(const fs::path& path, const cv::Mat& image) {
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), image);
  } catch (const cv::Exception& e) {
    throw FormatError(path.string(), std::string("cannot write the PNG: ") + e.what());
  }
  if (!ok) throw FormatError(path.string(), "cannot write the PNG");
}

// Writes `text` to `path` through a temporary file renamed into place, so a reader never sees a
// half-written file.
void write_text(const fs::path& path, const std::string& text) {
  const fs::path temporary = path.string() + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw FormatError(temporary.string(), "cannot open for writing");
    out << text;
    out.flush();
    if (!out) throw FormatError(temporary.string(), "write failed");
  }
  std::error_code ec;
  fs::rename(temporary, path, ec);
  if (ec) throw FormatError(path.string(), "cannot rename the temporary file: " + ec.message());
}

bool folder_has_entries(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return false;
  return fs::directory_iterator(dir, ec) != fs::directory_iterator();
}

void create_folder(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw FormatError(dir.string(), "cannot create the folder: " + ec.message());
}

std::string frame_label(std::uint32_t index) { return "frame " + std::to_string(index) + ": "; }

}  // namespace

RangeSequenceWriter::RangeSequenceWriter(const std::filesystem::path& folder, SequenceMeta meta,
                                         bool overwrite)
    : RangeSequenceWriter(folder, std::move(meta), WriterOptions{overwrite, 16}) {}

RangeSequenceWriter::RangeSequenceWriter(const std::filesystem::path& folder, SequenceMeta meta,
                                         const WriterOptions& options)
    : folder_(folder), meta_(std::move(meta)), options_(options) {
  if (options_.intensity_bits != 8 && options_.intensity_bits != 16) {
    throw ConfigError("writer.intensity_bits",
                      std::to_string(options_.intensity_bits) + " must be 8 or 16");
  }
  if (const auto problem = detail::check_meta(meta_, false)) {
    throw ConfigError("sequence." + problem->key, problem->message);
  }
  if (meta_.max_range_m > detail::kMaxCount * meta_.range_unit_m) {
    throw ConfigError("sequence.max_range_m",
                      "max_range_m = " + detail::describe(meta_.max_range_m) +
                          " is beyond the largest encodable range 65535 * range_unit_m = " +
                          detail::describe(detail::kMaxCount * meta_.range_unit_m));
  }
  detail::derive_pinhole_field(meta_);

  const fs::path json_path = folder_ / "sequence.json";
  std::error_code ec;
  if (fs::exists(folder_, ec) && !fs::is_directory(folder_, ec)) {
    throw FormatError(folder_.string(), "exists and is not a folder");
  }
  const bool has_sequence = fs::exists(json_path, ec);
  const bool has_frames = folder_has_entries(folder_ / "range");
  if ((has_sequence || has_frames) && !options_.overwrite) {
    throw FormatError(has_sequence ? json_path.string() : (folder_ / "range").string(),
                      has_sequence ? "already holds a range sequence (set overwrite to replace it)"
                                   : "already holds frame files (set overwrite to replace them)");
  }
  if (options_.overwrite) {
    for (const char* name : kFrameFolders) {
      fs::remove_all(folder_ / name, ec);
      if (ec) throw FormatError((folder_ / name).string(), "cannot remove: " + ec.message());
    }
    for (const char* name : {"sequence.json", "poses.txt"}) {
      fs::remove(folder_ / name, ec);
      if (ec) throw FormatError((folder_ / name).string(), "cannot remove: " + ec.message());
    }
  }
  create_folder(folder_ / "range");
}

void RangeSequenceWriter::write(const SequenceFrame& frame) {
  if (finished_) throw std::logic_error("RangeSequenceWriter::write after finish()");
  if (written_ >= detail::kMaxFrames) {
    throw std::invalid_argument("range sequence " + folder_.string() +
                                ": at most 1000000 frames (six-digit names)");
  }
  const std::uint32_t index = written_;
  const std::string label = frame_label(index);
  const int rows = meta_.height, cols = meta_.width;
  const auto check_size = [&](const cv::Mat& m, const char* what) {
    if (m.rows != rows || m.cols != cols) {
      throw std::invalid_argument(label + what + " is " + std::to_string(m.cols) + " x " +
                                  std::to_string(m.rows) + ", the sequence is " +
                                  std::to_string(cols) + " x " + std::to_string(rows));
    }
  };

  // Validate everything before the first file is written.
  check_size(frame.range_m, "range_m");
  const bool has_intensity = !frame.intensity.empty();
  if (has_intensity) check_size(frame.intensity, "intensity");
  if (index > 0 && has_intensity != any_intensity_) {
    throw std::invalid_argument(label + (has_intensity ? "has intensity, earlier frames had none"
                                                       : "has no intensity, earlier frames had"));
  }
  if (!frame.truth.empty()) check_size(frame.truth, "truth");
  const bool has_pose = frame.pose.has_value();
  if (index > 0 && has_pose != any_pose_) {
    throw std::invalid_argument(label + (has_pose ? "has a pose, earlier frames had none"
                                                  : "has no pose, earlier frames had one"));
  }
  if (has_pose &&
      (!std::isfinite(frame.pose->time_s) || !is_valid_pose(frame.pose->world_from_sensor, 1e-4))) {
    throw std::invalid_argument(label + "pose is not a finite rigid transform");
  }
  std::vector<double> lines_deg;
  if (!frame.row_elevation_rad.empty()) {
    if (meta_.projection != Projection::spherical) {
      throw std::invalid_argument(label +
                                  "row_elevation_rad (lines/) needs the spherical projection");
    }
    for (double e : frame.row_elevation_rad) lines_deg.push_back(rad_to_deg(e));
    if (const auto problem = detail::check_lines_deg(lines_deg, meta_)) {
      throw std::invalid_argument(label + "row_elevation_rad " + *problem);
    }
  }

  cv::Mat1w counts(rows, cols);
  for (int i = 0; i < rows; ++i) {
    const float* in = frame.range_m[i];
    std::uint16_t* out = counts[i];
    for (int j = 0; j < cols; ++j) {
      const double r = in[j];
      if (r < 0.0) {
        throw std::invalid_argument(label + "negative range " + detail::describe(r) + " m at row " +
                                    std::to_string(i) + ", column " + std::to_string(j));
      }
      if (!(r > 0.0) || r > meta_.max_range_m) {  // NaN, 0, beyond max (+inf): no return
        out[j] = 0;
        continue;
      }
      const double stored =
          meta_.projection == Projection::pinhole ? r / detail::depth_to_range(meta_, i, j) : r;
      const double count = std::round(stored / meta_.range_unit_m);
      out[j] = static_cast<std::uint16_t>(std::clamp(count, 1.0, detail::kMaxCount));
    }
  }

  write_png(folder_ / "range" / frame_name(index, ".png"), counts);
  if (has_intensity) {
    if (index == 0) create_folder(folder_ / "intensity");
    const double scale = options_.intensity_bits == 8 ? 255.0 : 65535.0;
    cv::Mat encoded(rows, cols, options_.intensity_bits == 8 ? CV_8U : CV_16U);
    for (int i = 0; i < rows; ++i) {
      const float* in = frame.intensity[i];
      for (int j = 0; j < cols; ++j) {
        const double v = std::isnan(in[j]) ? 0.0 : std::clamp(static_cast<double>(in[j]), 0.0, 1.0);
        const double q = std::round(v * scale);
        if (options_.intensity_bits == 8) {
          encoded.at<std::uint8_t>(i, j) = static_cast<std::uint8_t>(q);
        } else {
          encoded.at<std::uint16_t>(i, j) = static_cast<std::uint16_t>(q);
        }
      }
    }
    write_png(folder_ / "intensity" / frame_name(index, ".png"), encoded);
  }
  if (!frame.truth.empty()) {
    create_folder(folder_ / "mask");
    cv::Mat1b lut(1, 256, kTruthUnknown);
    lut(0, kTruthBackground) = kTruthBackground;
    lut(0, kTruthMoving) = kTruthMoving;
    cv::Mat mask;
    cv::LUT(frame.truth, lut, mask);
    write_png(folder_ / "mask" / frame_name(index, ".png"), mask);
  }
  if (!lines_deg.empty()) {
    create_folder(folder_ / "lines");
    std::string text;
    for (double d : lines_deg) text += detail::format_double(d) + "\n";
    write_text(folder_ / "lines" / frame_name(index, ".txt"), text);
  }

  if (index == 0) {
    any_intensity_ = has_intensity;
    any_pose_ = has_pose;
  }
  if (has_pose) poses_.push_back(*frame.pose);
  ++written_;
}

void RangeSequenceWriter::finish() {
  if (finished_) throw std::logic_error("RangeSequenceWriter::finish called twice");
  if (written_ == 0) {
    throw std::logic_error("RangeSequenceWriter::finish: no frame written to " + folder_.string() +
                           " (a range sequence needs at least one)");
  }
  if (any_pose_) {
    std::string text = "# timestamp tx ty tz qx qy qz qw (world_from_sensor)\n";
    for (const StampedPose& pose : poses_) {
      Eigen::Quaterniond q(pose.world_from_sensor.linear());
      q.normalize();
      if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // same rotation, conventional sign
      const Eigen::Vector3d t = pose.world_from_sensor.translation();
      for (double v : {pose.time_s, t.x(), t.y(), t.z(), q.x(), q.y(), q.z()}) {
        text += detail::format_double(v) + " ";
      }
      text += detail::format_double(q.w()) + "\n";
    }
    write_text(folder_ / "poses.txt", text);
  }
  SequenceMeta meta = meta_;
  meta.frames = written_;
  write_text(folder_ / "sequence.json", detail::meta_to_json(meta));
  finished_ = true;
}

}  // namespace fovea::io
