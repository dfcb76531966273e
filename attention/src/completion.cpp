// Surface completion (formulas in fovea/attention/completion.hpp).

#include "fovea/attention/completion.hpp"

#include <cmath>
#include <cstddef>

#include "fovea/core/errors.hpp"
#include "stage_support.hpp"

namespace fovea::attention {
namespace {

// Neighbours whose ranges differ by more than this share of the pixel's are on two surfaces (a
// depth edge), as for the "normals" attention's default max_relative_jump: a floor seen at a
// grazing angle changes by up to 18% per row and stays one surface.
constexpr float kDepthEdge = 0.25f;

}  // namespace

ParamTable<CompletionConfig> CompletionConfig::params() {
  using C = CompletionConfig;
  static const Param<C> table[] = {
      flag("enabled", &C::enabled, "grow salient regions over the surface they are on"),
      real("min_seed_saliency", &C::min_seed_saliency, above(0, 1),
           "pixels at least this salient seed the growth"),
      real("max_slope", &C::max_slope, closed(0, 100),
           "largest range change per radian of ray angle, relative to range"),
      real("step_noise_m", &C::step_noise_m, closed(0, 10),
           "range noise allowed in a step between neighbours, metres"),
      real("max_range_spread_m", &C::max_range_spread_m, above(0, 100),
           "a grown pixel's range is within this of its seed's, metres"),
      real("max_growth", &C::max_growth, closed(0, 100),
           "pixels grown at most, as a multiple of the seeds' count"),
      integer("min_seed_rows", &C::min_seed_rows, closed(1, 1e6),
              "seeds come from salient components at least this many rows tall"),
      integer("column_pad", &C::column_pad, closed(0, 1e6),
              "growth stays within the seed's columns widened by this, columns"),
  };
  return table;
}

void CompletionConfig::validate() const { validate_all(params(), *this, "attention.completion."); }

SurfaceCompletion::SurfaceCompletion(const CompletionConfig& config) : config_(config) {
  config_.validate();
}

int SurfaceCompletion::apply(const Frame& frame, cv::Mat1f& saliency) {
  if (!well_formed(frame) || saliency.size() != frame.range_m.size() || !saliency.isContinuous() ||
      !frame.range_m.isContinuous()) {
    return 0;
  }
  const int w = frame.width(), h = frame.height();
  usable_pixels(frame, usable_);
  usable_.copyTo(valid_);
  seed_range_.create(h, w);
  queue_.clear();
  // Seeds: salient usable pixels in components at least min_seed_rows tall (a horizontal
  // depth edge flickering under vibration is one row high); usable_ becomes 0 for every pixel
  // that may not be grown into (seeds, grown pixels, invalid ones).
  seed_mask_.create(h, w);
  for (int y = 0; y < h; ++y) {
    const float* s = saliency.ptr<float>(y);
    const std::uint8_t* u = usable_.ptr<std::uint8_t>(y);
    std::uint8_t* m = seed_mask_.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) m[x] = (u[x] != 0 && s[x] >= config_.min_seed_saliency) ? 255 : 0;
  }
  labeller_.label(seed_mask_, labels_, stats_);
  for (int y = 0; y < h; ++y) {
    const float* r = frame.range_m.ptr<float>(y);
    int* label = labels_.ptr<int>(y);
    std::uint8_t* u = usable_.ptr<std::uint8_t>(y);
    float* seed = seed_range_.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      if (label[x] == 0) continue;
      u[x] = 0;  // a salient pixel is never grown into, seed or not
      if (stats_[static_cast<std::size_t>(label[x])].height < config_.min_seed_rows) {
        label[x] = 0;
        continue;
      }
      queue_.push_back(y * w + x);
      seed[x] = r[x];
    }
  }
  const auto budget =
      static_cast<std::size_t>(config_.max_growth * static_cast<double>(queue_.size()));
  const auto slope = static_cast<float>(config_.max_slope);
  const auto noise = static_cast<float>(config_.step_noise_m);
  const auto spread = static_cast<float>(config_.max_range_spread_m);
  const std::size_t seeds = queue_.size();
  float* sal = saliency.ptr<float>(0);
  const float* range = frame.range_m.ptr<float>(0);
  std::uint8_t* usable = usable_.ptr<std::uint8_t>(0);
  const std::uint8_t* valid = valid_.ptr<std::uint8_t>(0);
  float* seed_range = seed_range_.ptr<float>(0);
  int* labels = labels_.ptr<int>(0);
  // The angle between neighbouring rays along each axis (rows top first, columns left first).
  const auto row_step = [&](int y0, int y1) {
    return static_cast<float>(std::fabs(frame.row_elevation_rad[static_cast<std::size_t>(y0)] -
                                        frame.row_elevation_rad[static_cast<std::size_t>(y1)]));
  };
  const auto col_step = [&](int x0, int x1) {
    return static_cast<float>(std::fabs(frame.col_azimuth_rad[static_cast<std::size_t>(x0)] -
                                        frame.col_azimuth_rad[static_cast<std::size_t>(x1)]));
  };
  // A pixel q on a surface that faces the sensor. Vertically, the range changes across q
  // (between its neighbours above and below on q's surface: a neighbour across a depth edge
  // does not count) as a facing surface's does: the floor row under a wheel fails, even
  // where it touches the wheel's range. Horizontally, towards at least one neighbour (an
  // object's side column has the floor or the wall beside it).
  const auto on_surface = [&](int q, int n) {
    return valid[n] != 0 && std::fabs(range[n] - range[q]) <= kDepthEdge * range[q];
  };
  const auto faces = [&](int q, int qy, int qx) {
    const float rq = range[q];
    const bool up = qy > 0 && on_surface(q, q - w), down = qy + 1 < h && on_surface(q, q + w);
    if (up && down) {
      if (std::fabs(range[q - w] - range[q + w]) >
          slope * rq * row_step(qy - 1, qy + 1) + 2.0f * noise) {
        return false;
      }
    } else if (up || down) {
      const int n = up ? q - w : q + w;
      if (std::fabs(range[n] - rq) > slope * rq * row_step(qy, n / w) + noise) return false;
    }
    const auto level = [&](int n) {
      return std::fabs(range[n] - rq) <= slope * rq * col_step(qx, n % w) + noise;
    };
    const bool left = qx > 0 && valid[q - 1] != 0;
    const bool right = qx + 1 < w && valid[q + 1] != 0;
    return (!left && !right) || (left && level(q - 1)) || (right && level(q + 1));
  };
  for (std::size_t head = 0; head < queue_.size() && queue_.size() - seeds < budget; ++head) {
    const int p = queue_[head];
    const int y = p / w, x = p % w;
    const float rp = range[p];
    const auto visit = [&](int q, float dtheta) {
      if (usable[q] == 0 || queue_.size() - seeds >= budget) return;
      const float rq = range[q];
      if (std::fabs(rq - rp) > slope * rp * dtheta + noise) return;
      if (std::fabs(rq - seed_range[p]) > spread) return;
      const ComponentStats& c = stats_[static_cast<std::size_t>(labels[p])];
      const int qx = q % w;
      if (qx < c.left - config_.column_pad || qx >= c.left + c.width + config_.column_pad) return;
      if (!faces(q, q / w, qx)) return;
      usable[q] = 0;
      seed_range[q] = seed_range[p];
      labels[q] = labels[p];
      if (sal[q] < sal[p]) sal[q] = sal[p];
      queue_.push_back(q);
    };
    if (y > 0) visit(p - w, row_step(y, y - 1));
    if (y + 1 < h) visit(p + w, row_step(y, y + 1));
    if (x > 0) visit(p - 1, col_step(x, x - 1));
    if (x + 1 < w) visit(p + 1, col_step(x, x + 1));
  }
  return static_cast<int>(queue_.size() - seeds);
}

}  // namespace fovea::attention
