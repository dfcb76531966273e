// Task-driven attention: "depth-edges" and "normals" (formulas in
// fovea/attention/task_attention.hpp).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <vector>

#include "fovea/attention/attention.hpp"
#include "stage_support.hpp"

namespace fovea::attention {
namespace {

// Starts a map on the frame's grid (saliency zero). Returns whether the frame is well formed.
bool begin_map(const Frame& frame, SaliencyMap& out) {
  out.frame = frame.number;
  out.row_elevation_rad.assign(frame.row_elevation_rad.begin(), frame.row_elevation_rad.end());
  out.saliency.create(frame.range_m.rows, frame.range_m.cols);
  out.saliency.setTo(0.0f);
  return well_formed(frame);
}

// log range where the pixel is valid (valid, not missing, finite range > 0), NaN elsewhere.
void log_range(const Frame& frame, cv::Mat1f& out) {
  out.create(frame.range_m.size());
  for (int y = 0; y < frame.range_m.rows; ++y) {
    const float* r = frame.range_m.ptr<float>(y);
    const UsableRow usable(frame, y);
    float* o = out.ptr<float>(y);
    for (int x = 0; x < frame.range_m.cols; ++x) {
      o[x] = usable(x) ? std::log(r[x]) : std::numeric_limits<float>::quiet_NaN();
    }
  }
}

inline float ramp(float value, float lo, float hi) noexcept {
  return std::clamp((value - lo) / (hi - lo), 0.0f, 1.0f);
}

// ---------------------------------------------------------------------------------------
// A stateless map of one frame (depth edges, normals): timed, on the frame's grid, no model.

class FrameMapAttention : public Attention {
 public:
  SaliencyMap process(const Frame& frame) final {
    SaliencyMap out;
    process_into(frame, out);
    return out;
  }
  void process_into(const Frame& frame, SaliencyMap& out) final {
    const Stopwatch watch;
    if (begin_map(frame, out)) compute(frame, out.saliency);
    out.compute_ms = watch.ms();
  }
  void reset() final {}

 protected:
  /// Fills `saliency` (already sized to the frame's grid by begin_map) from `frame`.
  virtual void compute(const Frame& frame, cv::Mat1f& saliency) = 0;
};

// ---------------------------------------------------------------------------------------
// "depth-edges"

// The edge excess at the centre of five log ranges a, b, c, d, e (c the pixel), or 0 when the
// pixel is not on the near side or a value is NaN (NaN comparisons are false).
inline float edge_excess(float a, float b, float c, float d, float e) noexcept {
  const float jump = std::fabs(d - b);
  const float excess = jump - 0.5f * std::fabs(e - a);
  const bool near_side = c - std::min(b, d) < 0.5f * jump;
  return (excess > 0.0f && near_side) ? excess : 0.0f;
}

class DepthEdgeAttention final : public FrameMapAttention {
 public:
  explicit DepthEdgeAttention(const DepthEdgeConfig& config) : config_(config) {
    config_.validate();
  }
  std::string_view name() const override { return "depth-edges"; }

 private:
  void compute(const Frame& frame, cv::Mat1f& saliency) override {
    log_range(frame, log_);
    const int w = log_.cols, h = log_.rows;
    const float lo = static_cast<float>(config_.min_excess);
    const float hi = static_cast<float>(config_.full_excess);
    for (int y = 0; y < h; ++y) {
      const float* row[5];
      for (int k = 0; k < 5; ++k)
        row[k] = (y - 2 + k >= 0 && y - 2 + k < h) ? log_.ptr<float>(y - 2 + k) : nullptr;
      const float* l = row[2];
      float* s = saliency.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        float excess = 0.0f;
        if (x >= 2 && x + 2 < w) excess = edge_excess(l[x - 2], l[x - 1], l[x], l[x + 1], l[x + 2]);
        if (row[0] != nullptr && row[4] != nullptr) {
          excess = std::max(excess, edge_excess(row[0][x], row[1][x], l[x], row[3][x], row[4][x]));
        }
        s[x] = ramp(excess, lo, hi);
      }
    }
  }

  DepthEdgeConfig config_;
  cv::Mat1f log_;
};

// ---------------------------------------------------------------------------------------
// "normals"

class NormalsAttention final : public FrameMapAttention {
 public:
  explicit NormalsAttention(const NormalsConfig& config) : config_(config) {
    config_.validate();
    horizontal_ = config_.mode == "horizontal";
  }
  std::string_view name() const override { return "normals"; }

 private:
  void adopt_grid(const Frame& frame) {
    const int w = frame.width(), h = frame.height();
    rays_.create(h, w);
    for (int y = 0; y < h; ++y) {
      const double el = frame.row_elevation_rad[static_cast<std::size_t>(y)];
      for (int x = 0; x < w; ++x) {
        const double az = frame.col_azimuth_rad[static_cast<std::size_t>(x)];
        rays_(y, x) = cv::Vec3f(static_cast<float>(std::cos(el) * std::cos(az)),
                                static_cast<float>(std::cos(el) * std::sin(az)),
                                static_cast<float>(std::sin(el)));
      }
    }
    rows_ = frame.row_elevation_rad;
    cols_ = frame.col_azimuth_rad;
  }

  void compute(const Frame& frame, cv::Mat1f& saliency) override {
    if (rays_.size() != frame.range_m.size() || rows_ != frame.row_elevation_rad ||
        cols_ != frame.col_azimuth_rad) {
      adopt_grid(frame);
    }
    const int w = frame.width(), h = frame.height();
    const float jump = static_cast<float>(config_.max_relative_jump);
    // Edge-aware smoothing of range along rows (5 columns), then 3D points; NaN: no point.
    points_.create(h, w);
    for (int y = 0; y < h; ++y) {
      const float* r = frame.range_m.ptr<float>(y);
      const UsableRow ok(frame, y);
      cv::Vec3f* p = points_.ptr<cv::Vec3f>(y);
      const cv::Vec3f* ray = rays_.ptr<cv::Vec3f>(y);
      for (int x = 0; x < w; ++x) {
        if (!ok(x)) {
          p[x] = cv::Vec3f(kNaN, kNaN, kNaN);
          continue;
        }
        float sum = 0.0f;
        int count = 0;
        for (int k = std::max(0, x - 2); k <= std::min(w - 1, x + 2); ++k) {
          if (ok(k) && std::fabs(r[k] - r[x]) <= jump * r[x]) {
            sum += r[k];
            ++count;
          }
        }
        p[x] = ray[x] * (sum / static_cast<float>(count));
      }
    }
    // Normals (unit, towards the sensor); NaN where any of the four neighbours is missing or
    // across a depth edge.
    normals_.create(h, w);
    const auto same_surface = [&](const cv::Vec3f& a, const cv::Vec3f& b) {
      const float ra = static_cast<float>(cv::norm(a)), rb = static_cast<float>(cv::norm(b));
      return std::fabs(ra - rb) <= jump * std::min(ra, rb);  // false for NaN
    };
    for (int y = 0; y < h; ++y) {
      cv::Vec3f* n = normals_.ptr<cv::Vec3f>(y);
      for (int x = 0; x < w; ++x) {
        n[x] = cv::Vec3f(kNaN, kNaN, kNaN);
        if (x < 2 || x + 2 >= w || y < 1 || y + 1 >= h) continue;
        const cv::Vec3f& c = points_(y, x);
        const cv::Vec3f &l = points_(y, x - 2), &r = points_(y, x + 2);
        const cv::Vec3f &u = points_(y - 1, x), &d = points_(y + 1, x);
        if (!(same_surface(c, l) && same_surface(c, r) && same_surface(c, u) &&
              same_surface(c, d))) {
          continue;
        }
        cv::Vec3f normal = (r - l).cross(d - u);
        const float length = static_cast<float>(cv::norm(normal));
        if (!(length > 0.0f)) continue;
        normal *= 1.0f / length;
        if (normal.dot(c) > 0.0f) normal = -normal;  // towards the sensor
        n[x] = normal;
      }
    }
    if (horizontal_) {
      score_horizontal(frame, saliency);
    } else {
      score_creases(saliency);
    }
  }

  void score_creases(cv::Mat1f& saliency) {
    const int w = normals_.cols, h = normals_.rows;
    const float cos_lo = static_cast<float>(std::cos(config_.crease_min_deg * kRadPerDeg));
    const float cos_hi = static_cast<float>(std::cos(config_.crease_full_deg * kRadPerDeg));
    for (int y = 1; y + 1 < h; ++y) {
      float* s = saliency.ptr<float>(y);
      for (int x = 2; x + 2 < w; ++x) {
        const cv::Vec3f& n = normals_(y, x);
        if (std::isnan(n[0])) continue;
        // The smallest cosine (largest angle) to the neighbours' normals; NaN ones are skipped.
        float least = 1.0f;
        for (const cv::Vec3f& o :
             {normals_(y, x - 2), normals_(y, x + 2), normals_(y - 1, x), normals_(y + 1, x)}) {
          const float c = n.dot(o);
          if (c < least) least = c;  // false for NaN
        }
        // The angle grows as the cosine falls: ramp on the cosine, cos_lo > cos_hi.
        s[x] = std::clamp((cos_lo - least) / (cos_lo - cos_hi), 0.0f, 1.0f);
      }
    }
  }

  void score_horizontal(const Frame& frame, cv::Mat1f& saliency) {
    Eigen::Vector3d up(0.0, 0.0, 1.0);
    if (frame.odometry && is_valid_pose(frame.odometry->world_from_sensor)) {
      up = frame.odometry->world_from_sensor.linear().transpose() * up;
    }
    const cv::Vec3f up_f(static_cast<float>(up.x()), static_cast<float>(up.y()),
                         static_cast<float>(up.z()));
    const float cos_full = static_cast<float>(std::cos(config_.horizontal_full_deg * kRadPerDeg));
    const float cos_min = static_cast<float>(std::cos(config_.horizontal_min_deg * kRadPerDeg));
    for (int y = 0; y < normals_.rows; ++y) {
      float* s = saliency.ptr<float>(y);
      const cv::Vec3f* n = normals_.ptr<cv::Vec3f>(y);
      for (int x = 0; x < normals_.cols; ++x) {
        if (std::isnan(n[x][0])) continue;
        s[x] = std::clamp((n[x].dot(up_f) - cos_min) / (cos_full - cos_min), 0.0f, 1.0f);
      }
    }
  }

  static constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  static constexpr double kRadPerDeg = std::numbers::pi / 180.0;
  NormalsConfig config_;
  bool horizontal_ = false;
  std::vector<double> rows_, cols_;
  cv::Mat3f rays_, points_, normals_;
};

}  // namespace

std::unique_ptr<Attention> make_depth_edge_attention(const DepthEdgeConfig& config) {
  return std::make_unique<DepthEdgeAttention>(config);
}

std::unique_ptr<Attention> make_normals_attention(const NormalsConfig& config) {
  return std::make_unique<NormalsAttention>(config);
}

}  // namespace fovea::attention
