// Range-sequence replay world (see replay.hpp for the model).

#include "fovea/replay/replay.hpp"

#include <algorithm>
#include <cmath>
#include <list>
#include <mutex>
#include <utility>

#include "fovea/core/errors.hpp"
#include "fovea/core/frame.hpp"
#include "fovea/core/sample.hpp"
#include "fovea/io/range_sequence.hpp"

namespace fovea::replay {
namespace {

// Neighbour indices a, b = a + 1 and the weight t of b along one axis, for the fractional
// coordinate x in [-0.5, n - 0.5); beyond the outer centres both are the border pixel.
struct Axis {
  int a = 0, b = 0;
  double t = 0.0;
};
Axis axis(double x, int n) {
  Axis s;
  s.a = static_cast<int>(std::floor(x));
  s.t = x - s.a;
  if (s.a < 0) {
    s.a = 0;
    s.t = 0.0;
  }
  if (s.a >= n - 1) {
    s.a = n - 1;
    s.t = 0.0;
  }
  s.b = std::min(s.a + 1, n - 1);
  return s;
}

class ReplayWorld final : public sensor::World {
 public:
  ReplayWorld(const std::filesystem::path& folder, const ReplayConfig& config)
      : reader_(folder), config_(config) {
    const io::SequenceMeta& m = reader_.meta();
    info_.name = m.name;
    info_.description = m.description;
    info_.frames = m.frames;
    info_.frame_rate_hz = m.frame_rate_hz;
    info_.fov_h_deg = m.fov_h_deg;
    info_.fov_v_deg = m.fov_v_deg;
    info_.az_center_deg = m.az_center_deg;
    info_.el_center_deg = m.el_center_deg;
    info_.max_range_m = m.max_range_m;
    info_.has_truth = reader_.frames_with_truth() > 0;
    info_.camera_moving = m.camera_motion == "moving";
    info_.moves_within_frame = false;
    // Preload: every frame decoded once, here, and kept (validates them too).
    const std::size_t bytes_per_frame =
        static_cast<std::size_t>(m.width) * m.height * (sizeof(float) * 2 + 1);
    const double preload_mb = static_cast<double>(bytes_per_frame) * m.frames / (1024.0 * 1024.0);
    if (config_.validate_frames && config_.preload_max_mb > 0 &&
        preload_mb <= config_.preload_max_mb) {
      preloaded_.reserve(m.frames);
      for (std::uint32_t i = 0; i < m.frames; ++i) {
        preloaded_.push_back(std::make_shared<const io::SequenceFrame>(reader_.read(i)));
      }
    } else if (config_.validate_frames) {
      reader_.validate_all();
    }
  }

  const sensor::WorldInfo& info() const override { return info_; }

  sensor::WorldHit cast(double /*time_s*/, std::uint32_t frame, double azimuth_rad,
                        double elevation_rad) const override {
    std::shared_ptr<const io::SequenceFrame> keep;
    const io::SequenceFrame* f = decoded_fast(frame, keep);
    sensor::WorldHit hit;
    hit.hit = false;
    hit.object = kNoObject;
    hit.moving = false;
    hit.cos_incidence = 1.0;
    // (A decoded plane is whole or absent: data == nullptr tests it without cv::Mat::empty(),
    // which is not inline and was a tenth of a cast.)
    const bool has_intensity = f->intensity.data != nullptr, has_mask = f->truth.data != nullptr;
    hit.has_truth = has_mask;
    double row = 0.0, col = 0.0;
    if (!reader_.angles_pixel(azimuth_rad, elevation_rad, f->row_elevation_rad, row, col)) {
      return hit;
    }
    const int rows = f->range_m.rows, cols = f->range_m.cols;
    const int ni = std::clamp(static_cast<int>(std::floor(row + 0.5)), 0, rows - 1);
    const int nj = std::clamp(static_cast<int>(std::floor(col + 0.5)), 0, cols - 1);
    const double max_range = reader_.meta().max_range_m;
    const auto has_return = [&](double r) { return r > 0.0 && r <= max_range; };

    const Axis v = axis(row, rows), u = axis(col, cols);
    const double r00 = f->range_m(v.a, u.a), r01 = f->range_m(v.a, u.b);
    const double r10 = f->range_m(v.b, u.a), r11 = f->range_m(v.b, u.b);
    const bool smooth =
        has_return(r00) && has_return(r01) && has_return(r10) && has_return(r11) &&
        std::max({r00, r01, r10, r11}) - std::min({r00, r01, r10, r11}) <= config_.edge_jump_m;
    const auto bilinear = [&](const cv::Mat1f& m) {
      const double top = (1.0 - u.t) * m(v.a, u.a) + u.t * m(v.a, u.b);
      const double bottom = (1.0 - u.t) * m(v.b, u.a) + u.t * m(v.b, u.b);
      return (1.0 - v.t) * top + v.t * bottom;
    };
    if (smooth) {
      hit.range_m = bilinear(f->range_m);
      hit.reflectivity = !has_intensity ? 0.5f : static_cast<float>(bilinear(f->intensity));
    } else {
      const double r = f->range_m(ni, nj);
      if (!has_return(r)) return hit;
      hit.range_m = r;
      hit.reflectivity = !has_intensity ? 0.5f : f->intensity(ni, nj);
    }
    hit.hit = true;
    hit.object = 0;
    if (has_mask) {
      const std::uint8_t t = f->truth(ni, nj);
      hit.moving = t == kTruthMoving;
      hit.object = hit.moving ? 1 : 0;
      hit.has_truth = t != kTruthUnknown;
    }
    return hit;
  }

  std::optional<Pose> true_pose(double /*time_s*/, std::uint32_t frame) const override {
    const auto& poses = reader_.poses();
    if (poses.empty()) return std::nullopt;
    return poses[recording_frame(frame)].world_from_sensor;
  }

  std::optional<std::vector<ElevationInterval>> moving_extent(double /*time_s*/,
                                                              std::uint32_t frame,
                                                              const Field& field) const override {
    const auto f = decoded(frame);
    if (f->truth.empty()) return std::nullopt;
    const int rows = f->truth.rows, cols = f->truth.cols;
    const double half_h = 0.5 * field.fov_h_rad;
    const std::span<const double> lines = f->row_elevation_rad;
    // A column's azimuth does not depend on the row in either projection.
    std::vector<char> in_field(cols);
    for (int j = 0; j < cols; ++j) {
      in_field[j] = std::abs(direction_angles(reader_.pixel_ray(0.0, j, lines)).azimuth_rad -
                             field.az_center_rad) <= half_h;
    }
    const bool per_pixel = reader_.meta().projection == io::Projection::pinhole;
    std::vector<ElevationInterval> spans;
    for (int i = 0; i < rows; ++i) {
      const std::uint8_t* t = f->truth[i];
      for (int j = 0; j < cols; ++j) {
        if (t[j] != kTruthMoving || !in_field[j]) continue;
        const double top = direction_angles(reader_.pixel_ray(i - 0.5, j, lines)).elevation_rad;
        const double bottom = direction_angles(reader_.pixel_ray(i + 0.5, j, lines)).elevation_rad;
        ElevationInterval span{std::min(top, field.top_rad()),
                               std::max(bottom, field.bottom_rad())};
        if (span.top_rad > span.bottom_rad) spans.push_back(span);
        if (!per_pixel) break;  // spherical: every pixel of a row spans the same elevations
      }
    }
    return merge_intervals(std::move(spans));
  }

 private:
  std::uint32_t recording_frame(std::uint32_t sensor_frame) const {
    return std::min(sensor_frame, reader_.meta().frames - 1);
  }

  // The decoded recording frame for a sensor frame, from the LRU cache.
  // Preloaded: a plain look-up (no lock: the vector is immutable after construction).
  const io::SequenceFrame* decoded_fast(std::uint32_t sensor_frame,
                                        std::shared_ptr<const io::SequenceFrame>& keep) const {
    if (!preloaded_.empty()) return preloaded_[recording_frame(sensor_frame)].get();
    keep = decoded(sensor_frame);
    return keep.get();
  }

  std::shared_ptr<const io::SequenceFrame> decoded(std::uint32_t sensor_frame) const {
    const std::uint32_t k = recording_frame(sensor_frame);
    if (!preloaded_.empty()) return preloaded_[k];
    const std::lock_guard lock(mutex_);
    for (auto it = cache_.begin(); it != cache_.end(); ++it) {
      if (it->first == k) {
        cache_.splice(cache_.begin(), cache_, it);
        return cache_.front().second;
      }
    }
    auto frame = std::make_shared<const io::SequenceFrame>(reader_.read(k));
    cache_.emplace_front(k, frame);
    while (cache_.size() > static_cast<std::size_t>(config_.cache_frames)) cache_.pop_back();
    return frame;
  }

  io::RangeSequenceReader reader_;
  ReplayConfig config_;
  sensor::WorldInfo info_;
  std::vector<std::shared_ptr<const io::SequenceFrame>> preloaded_;  ///< all frames, or empty
  mutable std::mutex mutex_;
  mutable std::list<std::pair<std::uint32_t, std::shared_ptr<const io::SequenceFrame>>> cache_;
};

}  // namespace

void ReplayConfig::validate() const {
  require_in_range("replay.edge_jump_m", edge_jump_m, 0.0, 1000.0);
  require_in_range("replay.cache_frames", cache_frames, 1.0, 1000.0);
  require_in_range("replay.preload_max_mb", preload_max_mb, 0.0, 1e6);
}

std::shared_ptr<const sensor::World> make_replay_world(const std::filesystem::path& folder,
                                                       const ReplayConfig& config) {
  config.validate();
  return std::make_shared<const ReplayWorld>(folder, config);
}

ScannerConfig scanner_for_world(const sensor::WorldInfo& info, ScannerConfig base) {
  base.fov_h_deg = info.fov_h_deg;
  base.fov_v_deg = info.fov_v_deg;
  base.az_center_deg = info.az_center_deg;
  base.el_center_deg = info.el_center_deg;
  base.frame_rate_hz = info.frame_rate_hz;
  base.validate();
  return base;
}

}  // namespace fovea::replay
