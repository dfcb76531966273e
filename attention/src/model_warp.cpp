// Motion compensation of a per-pixel range model: forward projection with a z-buffer (the
// mechanism is described in fovea/attention/model_warp.hpp).

#include "fovea/attention/model_warp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "isa_builds.hpp"
#include "lanes.hpp"

// The warp's one body and its helpers are inlined into each build (isa_builds.hpp).

// GCC's (and Clang's) vector extensions for the scatter's four candidates of a point.
#if defined(__GNUC__)
#define FOVEA_WARP_VECTOR 1
#else
#define FOVEA_WARP_VECTOR 0
#endif

namespace fovea::attention {
namespace {

constexpr float kNoDepth = std::numeric_limits<float>::infinity();

#if FOVEA_WARP_VECTOR
using V4f = float __attribute__((vector_size(16)));
using V4i = std::int32_t __attribute__((vector_size(16)));
// |x| per lane: the sign bit cleared, as std::fabs does.
FOVEA_ISA_INLINE V4f abs4(V4f x) noexcept {
  return reinterpret_cast<V4f>(reinterpret_cast<V4i>(x) & 0x7fffffff);
}
// A point's 2 x 2 cells of one z-buffer plane as lanes (row 0, col 0), (0, 1), (1, 0), (1, 1):
// k0 and k1 index the left cell of the upper and the lower row.
template <typename V, typename T>
FOVEA_ISA_INLINE V load_2x2(const T* plane, int k0, int k1) noexcept {
  return V{plane[k0], plane[k0 + 1], plane[k1], plane[k1 + 1]};
}
template <typename V, typename T>
FOVEA_ISA_INLINE void store_2x2(T* plane, int k0, int k1, V v) noexcept {
  plane[k0] = v[0];
  plane[k0 + 1] = v[1];
  plane[k1] = v[2];
  plane[k1 + 1] = v[3];
}
#endif
// A point covers the pixels whose centres lie within three quarters of a pixel of it, on each
// axis. Measured on the moving built-in scenes: nearest-pixel only (0.5) leaves false "closer"
// lines along edges (robot-approach-moving: background saliency 0.012, 47% of potential); a
// full pixel (0.999) bloats near surfaces in the model and hides the robots (object saliency
// 0.26 and 0.55 on robot-crossing-moving and robot-approach-moving); 0.75: 0.86 and 0.73.
constexpr float kReachCols = 0.75f;
constexpr float kReachRows = 0.75f;

// atan2 for the warp, as a minimax polynomial of atan on [-1, 1] (error below 1e-5 rad, a
// few thousandths of the default grid's 0.2 deg column pitch). std::atan2 would cost about
// half of the warp's time.
// Branch-free (selects), so the projection loop vectorises.
FOVEA_ISA_INLINE float fast_atan2(float y, float x) noexcept {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float big = std::max(ax, ay), small = std::min(ax, ay);
  const float z = small / std::max(big, 1e-30f);
  const float z2 = z * z;
  const float p =
      z * (0.99997726f +
           z2 * (-0.33262347f +
                 z2 * (0.19354346f + z2 * (-0.11643287f + z2 * (0.05265332f - z2 * 0.01172120f)))));
  constexpr float kHalfPi = 1.57079633f, kPi = 3.14159265f;
  const float a1 = detail::select(ay > ax, kHalfPi - p, p);
  const float a2 = detail::select(x < 0.0f, kPi - a1, a1);
  return std::copysign(a2, y);
}

// Even spacing of a strictly monotonic list: first entry and inverse pitch, or false.
bool evenly_spaced(const std::vector<double>& values, float& first, float& inv_pitch) {
  const std::size_t n = values.size();
  first = static_cast<float>(values.front());
  inv_pitch = 0.0f;
  if (n < 2) return true;
  const double pitch = (values.back() - values.front()) / static_cast<double>(n - 1);
  inv_pitch = static_cast<float>(1.0 / pitch);
  for (std::size_t i = 0; i < n; ++i) {
    if (std::abs(values[i] - (values.front() + pitch * static_cast<double>(i))) >
        1e-6 * std::abs(pitch)) {
      return false;
    }
  }
  return true;
}

// Fractional index of angle `a` in a strictly monotonic list of two or more entries, linear
// between entries and extrapolated with the end intervals beyond them.
float searched_index(const std::vector<double>& angles, double a) {
  const bool increasing = angles.back() > angles.front();
  const auto before = [increasing](double x, double y) { return increasing ? x < y : x > y; };
  const auto it = std::lower_bound(angles.begin(), angles.end(), a, before);
  const std::size_t hi =
      std::clamp<std::size_t>(static_cast<std::size_t>(it - angles.begin()), 1, angles.size() - 1);
  const double a0 = angles[hi - 1], a1 = angles[hi];
  return static_cast<float>(static_cast<double>(hi - 1) + (a - a0) / (a1 - a0));
}

void check_axis(const std::vector<double>& angles, const char* what) {
  if (angles.empty()) throw std::invalid_argument(std::string("ModelWarp: no ") + what);
  for (std::size_t i = 0; i < angles.size(); ++i) {
    if (!std::isfinite(angles[i])) {
      throw std::invalid_argument(std::string("ModelWarp: non-finite ") + what + " angle");
    }
    if (i >= 2 && (angles[i] - angles[i - 1]) * (angles[1] - angles[0]) <= 0.0) {
      throw std::invalid_argument(std::string("ModelWarp: ") + what + " not strictly monotonic");
    }
  }
  if (angles.size() >= 2 && angles[1] == angles[0]) {
    throw std::invalid_argument(std::string("ModelWarp: ") + what + " not strictly monotonic");
  }
}

// The model's range gradient along one axis at a pixel, metres per pixel, from its neighbours
// before (b) and after (a) it; has_b / has_a: those neighbours have a model (b and a are then
// their means; otherwise any finite value). Every case computed and selected, branch-free, so
// the row loop vectorises (the branches were mispredicted at every depth edge and cost a
// quarter of the warp).
FOVEA_ISA_INLINE float edge_aware_gradient(float m, float b, bool has_b, float a,
                                            bool has_a) noexcept {
  const float back = m - b, ahead = a - m;
  const float larger = std::max(std::fabs(back), std::fabs(ahead));
  const bool smooth = std::fabs(ahead - back) <= 0.05f + 0.25f * larger;
  const float edge = detail::select(std::fabs(back) < std::fabs(ahead), back, ahead);
  const float both = detail::select(smooth, 0.5f * (ahead + back), edge);
  return detail::select(has_a & has_b, both,
                        detail::select(has_a, ahead, detail::select(has_b, back, 0.0f)));
}

// One row of the model's gradients (ModelWarp::warp), its inner columns 1 .. w - 2: the rows
// above and below stand in by the row itself when missing (up, down false).
struct GradientRow {
  const float* __restrict m_row;
  const float* __restrict n_row;
  const float* __restrict m_up;
  const float* __restrict n_up;
  const float* __restrict m_down;
  const float* __restrict n_down;
  float* __restrict g_col;
  float* __restrict g_row;
  bool up, down;
};

// Branch-free over restrict rows, so GCC vectorises it (inside warp() it did not).
FOVEA_ISA_INLINE void gradient_row(int w, const GradientRow q) noexcept {
  for (int x = 1; x + 1 < w; ++x) {
    const bool modelled = q.n_row[x] > 0.0f;
    const bool has_l = q.n_row[x - 1] > 0.0f, has_r = q.n_row[x + 1] > 0.0f;
    const bool has_u = q.up & (q.n_up[x] > 0.0f), has_d = q.down & (q.n_down[x] > 0.0f);
    q.g_col[x] = detail::select(
        modelled, edge_aware_gradient(q.m_row[x], q.m_row[x - 1], has_l, q.m_row[x + 1], has_r),
        0.0f);
    q.g_row[x] = detail::select(
        modelled, edge_aware_gradient(q.m_row[x], q.m_up[x], has_u, q.m_down[x], has_d), 0.0f);
  }
}

// One row of the forward projection (ModelWarp::warp): the row's model points moved by the
// motion, their fractional grid position (u, v: uniform angles) and range.
struct ProjectRow {
  const float* __restrict mean;
  const float* __restrict samples;
  const float* __restrict ray_x;  // per column: R (cos az, sin az, 0)
  const float* __restrict ray_y;
  const float* __restrict ray_z;
  float* __restrict u;  // NaN: no model, or behind the sensor
  float* __restrict v;
  float* __restrict range;
  float ce, sx, sy, sz;  // the row's cos el, and sin el R e_z
  float tx, ty, tz;
  float col_first, col_inv_pitch, row_first, row_inv_pitch;
};

// Branch-free over restrict rows, so GCC vectorises it (inside warp() it did not).
FOVEA_ISA_INLINE void project_row(int w, const ProjectRow q) noexcept {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int x = 0; x < w; ++x) {
    const float m = q.mean[x];
    const float qx = m * (q.ce * q.ray_x[x] + q.sx) + q.tx;
    const float qy = m * (q.ce * q.ray_y[x] + q.sy) + q.ty;
    const float qz = m * (q.ce * q.ray_z[x] + q.sz) + q.tz;
    const float horizontal = std::sqrt(qx * qx + qy * qy);
    const float az = fast_atan2(qy, qx);
    const float el = fast_atan2(qz, horizontal);
    const bool ok = (q.samples[x] > 0.0f) & (m > 0.0f) & (qx > 0.0f);
    q.u[x] = detail::select(ok, (az - q.col_first) * q.col_inv_pitch, nan);
    q.v[x] = (el - q.row_first) * q.row_inv_pitch;
    q.range[x] = std::sqrt(horizontal * horizontal + qz * qz);
  }
}

}  // namespace

void ModelWarp::set_grid(const std::vector<double>& row_elevation_rad,
                         const std::vector<double>& col_azimuth_rad) {
  check_axis(row_elevation_rad, "row elevation");
  check_axis(col_azimuth_rad, "column azimuth");
  height_ = static_cast<int>(row_elevation_rad.size());
  width_ = static_cast<int>(col_azimuth_rad.size());
  row_elevation_rad_ = row_elevation_rad;
  col_azimuth_rad_ = col_azimuth_rad;
  rows_uniform_ = evenly_spaced(row_elevation_rad_, row_first_, row_inv_pitch_);
  cols_uniform_ = evenly_spaced(col_azimuth_rad_, col_first_, col_inv_pitch_);
  const auto h = static_cast<std::size_t>(height_), w = static_cast<std::size_t>(width_);
  row_cos_.resize(h);
  row_sin_.resize(h);
  for (std::size_t i = 0; i < h; ++i) {
    row_cos_[i] = static_cast<float>(std::cos(row_elevation_rad[i]));
    row_sin_[i] = static_cast<float>(std::sin(row_elevation_rad[i]));
  }
  col_cos_.resize(w);
  col_sin_.resize(w);
  for (std::size_t j = 0; j < w; ++j) {
    col_cos_[j] = static_cast<float>(std::cos(col_azimuth_rad[j]));
    col_sin_[j] = static_cast<float>(std::sin(col_azimuth_rad[j]));
  }
  const std::size_t n = h * w;
  model_.assign(3 * n, 0.0f);
  label_.assign(n, 0);
  grad_col_.assign(w, 0.0f);  // row buffers: warp() works one row at a time
  grad_row_.assign(w, 0.0f);
  depth_.assign(n, kNoDepth);
  offset_.assign(n, 0.0f);
  source_.assign(n, -1);
  u_.assign(w, 0.0f);
  v_.assign(w, 0.0f);
  range_.assign(w, 0.0f);
  won_.assign((n + 63) / 64, 0u);
  ray_x_.assign(w, 0.0f);
  ray_y_.assign(w, 0.0f);
  ray_z_.assign(w, 0.0f);
}

ModelWarp::Build ModelWarp::widest_build() noexcept {
  if (detail::cpu_runs_avx512()) return Build::avx512;
  if (detail::cpu_runs_avx2()) return Build::avx2;
  return Build::baseline;
}

bool ModelWarp::use_wide_build(bool wide) noexcept {
  build_ = wide ? widest_build() : Build::baseline;
  return build_ != Build::baseline;
}

const char* ModelWarp::build_name() const noexcept {
  switch (build_) {
    case Build::avx512:
      return "avx512";
    case Build::avx2:
      return "avx2";
    case Build::baseline:
      break;
  }
  return "baseline";
}

ModelWarpCounts ModelWarp::warp(const Pose& current_from_previous, const float* mean,
                                const float* variance, const float* samples,
                                const std::uint8_t* label) {
  switch (build_) {
    case Build::avx512:
      return warp_avx512(current_from_previous, mean, variance, samples, label);
    case Build::avx2:
      return warp_avx2(current_from_previous, mean, variance, samples, label);
    case Build::baseline:
      break;
  }
  return warp_body(current_from_previous, mean, variance, samples, label);
}

FOVEA_ISA_INLINE ModelWarpCounts ModelWarp::warp_body(const Pose& current_from_previous,
                                                       const float* mean, const float* variance,
                                                       const float* samples,
                                                       const std::uint8_t* label) {
  ModelWarpCounts counts;
  const int w = width_, h = height_;
  const std::size_t n = static_cast<std::size_t>(w) * h;

  // One pass over the rows, so that the per-point planes stay in the caches: each row's
  // gradients and projection into row buffers, then that row's points scattered.
  //
  // The gradients: metres per pixel, edge-aware (header). A missing neighbour row is stood in
  // for by the row itself, flagged absent; the first and last columns have one horizontal
  // neighbour.
  //
  // The projection: per row and branch-free (so the compiler can vectorise it), each point's
  // fractional position (u, v) and range |p'|.
  //
  // The scatter: each point covers the (up to) 2 x 2 pixels whose centres lie within one pixel
  // of it, at its range corrected to each centre by the model's gradient. One surface (ranges
  // within 1% + 0.02 m): the point nearest the centre wins; otherwise the nearer surface.
  // Covering a pixel around the point (not only the nearest pixel) lets the near side of a
  // depth edge reach every pixel its surface may now cover: misregistration then shows as the
  // far surface being "farther" (relearnt, never salient), not as a false "closer" line along
  // the edge. Branch-free per candidate pixel: whether a point reaches a pixel depends on its
  // fraction of a pixel, and which of two points wins on their ranges, neither predictable; as
  // branches they cost about 60% of the warp. A candidate that is not reached writes its cell
  // back as it was. Only the grid's bounds are a branch (false only along the border).
  // Only the sources are reset (the last pass leaves every one -1): a cell without one is won by
  // its first reaching point whatever its depth and offset hold, and no later pass reads those
  // where there is no source.
  const Eigen::Matrix3f r = current_from_previous.linear().cast<float>();
  const Eigen::Vector3f t = current_from_previous.translation().cast<float>();
  const float tx = t.x(), ty = t.y(), tz = t.z();
  // R ray = ce R (ca, sa, 0) + se R e_z: the first term per column, the second per row.
  for (std::size_t j = 0; j < static_cast<std::size_t>(w); ++j) {
    ray_x_[j] = r(0, 0) * col_cos_[j] + r(0, 1) * col_sin_[j];
    ray_y_[j] = r(1, 0) * col_cos_[j] + r(1, 1) * col_sin_[j];
    ray_z_[j] = r(2, 0) * col_cos_[j] + r(2, 1) * col_sin_[j];
  }
  const float fw = static_cast<float>(w), fh = static_cast<float>(h);
  float* const depth_plane = depth_.data();
  float* const offset_plane = offset_.data();
  int* const source_plane = source_.data();
  float* __restrict g_col = grad_col_.data();
  float* __restrict g_row = grad_row_.data();
  float* __restrict u_row = u_.data();
  float* __restrict v_row = v_.data();
  float* __restrict range_row = range_.data();
  for (int y = 0; y < h; ++y) {
    const std::size_t o = static_cast<std::size_t>(y) * w;
    const float* __restrict m_row = mean + o;
    const float* __restrict n_row = samples + o;
    {
      const bool up = y > 0, down = y + 1 < h;
      const float* __restrict m_up = up ? m_row - w : m_row;
      const float* __restrict n_up = up ? n_row - w : n_row;
      const float* __restrict m_down = down ? m_row + w : m_row;
      const float* __restrict n_down = down ? n_row + w : n_row;
      const auto pixel = [&](int x, bool has_l, bool has_r) {
        const bool modelled = n_row[x] > 0.0f;
        const bool has_u = up & (n_up[x] > 0.0f), has_d = down & (n_down[x] > 0.0f);
        const float l = has_l ? m_row[x - 1] : 0.0f, rr = has_r ? m_row[x + 1] : 0.0f;
        g_col[x] =
            detail::select(modelled, edge_aware_gradient(m_row[x], l, has_l, rr, has_r), 0.0f);
        g_row[x] = detail::select(
            modelled, edge_aware_gradient(m_row[x], m_up[x], has_u, m_down[x], has_d), 0.0f);
      };
      if (w == 1) {
        pixel(0, false, false);
      } else {
        pixel(0, false, n_row[1] > 0.0f);
        gradient_row(w,
                     GradientRow{m_row, n_row, m_up, n_up, m_down, n_down, g_col, g_row, up, down});
        pixel(w - 1, n_row[w - 2] > 0.0f, false);
      }
    }
    const float ce = row_cos_[static_cast<std::size_t>(y)];
    const float sx = row_sin_[static_cast<std::size_t>(y)] * r(0, 2);
    const float sy = row_sin_[static_cast<std::size_t>(y)] * r(1, 2);
    const float sz = row_sin_[static_cast<std::size_t>(y)] * r(2, 2);
    const float* __restrict rx = ray_x_.data();
    const float* __restrict ry = ray_y_.data();
    const float* __restrict rz = ray_z_.data();
    project_row(w, ProjectRow{m_row, n_row, rx, ry, rz, u_row, v_row, range_row, ce, sx, sy, sz, tx,
                              ty, tz, col_first_, col_inv_pitch_, row_first_, row_inv_pitch_});
    if (!cols_uniform_ || !rows_uniform_) {
      // Unevenly spaced angles: the indices by search (scalar), from the same az and el.
      for (int x = 0; x < w; ++x) {
        const float m = m_row[x];
        const float qx = m * (ce * rx[x] + sx) + tx;
        const float qy = m * (ce * ry[x] + sy) + ty;
        const float qz = m * (ce * rz[x] + sz) + tz;
        const float horizontal = std::sqrt(qx * qx + qy * qy);
        const float az = fast_atan2(qy, qx);
        const float el = fast_atan2(qz, horizontal);
        const bool ok = (n_row[x] > 0.0f) & (m > 0.0f) & (qx > 0.0f);
        if (ok && !cols_uniform_) u_row[x] = w > 1 ? searched_index(col_azimuth_rad_, az) : 0.0f;
        if (!rows_uniform_) v_row[x] = h > 1 ? searched_index(row_elevation_rad_, el) : 0.0f;
      }
    }
    for (int x = 0; x < w; ++x) {
      const float u = u_row[x];
      if (std::isnan(u)) continue;
      ++counts.projected;
      const int i = static_cast<int>(o) + x;
      const float v = v_row[x];
      const float u0 = std::floor(u), v0 = std::floor(v);
      const float range = range_row[x];
      const float scale = range / m_row[x];
      const float gc = g_col[x], gr = g_row[x];
      // Per axis, the two candidate rows (columns): inside the grid, within reach, the range
      // correction's term and the distance to the centre.
      bool in_v[2], in_u[2], reach_v[2], reach_u[2];
      float term_v[2], term_u[2], off_v[2], off_u[2];
      int row[2], col[2];
      for (int d = 0; d < 2; ++d) {
        const float tv = v0 + static_cast<float>(d), tu = u0 + static_cast<float>(d);
        in_v[d] = (tv >= 0.0f) & (tv < fh);
        in_u[d] = (tu >= 0.0f) & (tu < fw);
        const float ev = tv - v, eu = tu - u;
        off_v[d] = std::fabs(ev);
        off_u[d] = std::fabs(eu);
        // A point on a centre (an exact shift) covers that pixel only.
        reach_v[d] = off_v[d] <= kReachRows;
        reach_u[d] = off_u[d] <= kReachCols;
        term_v[d] = gr * ev;
        term_u[d] = gc * eu;
        row[d] = in_v[d] ? static_cast<int>(tv) * w : 0;
        col[d] = in_u[d] ? static_cast<int>(tu) : 0;
      }
      bool inside = false;
#if FOVEA_WARP_VECTOR
      if (in_v[0] & in_v[1] & in_u[0] & in_u[1]) {
        // All four candidates inside the grid (every point but those on the border): one
        // 4-lane pass, lanes (row 0, col 0), (0, 1), (1, 0), (1, 1), the same operations in
        // the same order as the scalar path below, lane by lane.
        const int k0 = row[0] + col[0], k1 = row[1] + col[0];
        const V4i reach = V4i{reach_v[0], reach_v[0], reach_v[1], reach_v[1]} &
                          V4i{reach_u[0], reach_u[1], reach_u[0], reach_u[1]};
        inside = (reach[0] | reach[1] | reach[2] | reach[3]) != 0;
        const V4f corrected = range + scale * (V4f{term_u[0], term_u[1], term_u[0], term_u[1]} +
                                               V4f{term_v[0], term_v[0], term_v[1], term_v[1]});
        const V4f depth = corrected > 0.0f ? corrected : V4f{range, range, range, range};
        const V4f offset = V4f{off_u[0], off_u[1], off_u[0], off_u[1]} +
                           V4f{off_v[0], off_v[0], off_v[1], off_v[1]};
        const V4f old_depth = load_2x2<V4f>(depth_plane, k0, k1);
        const V4f old_offset = load_2x2<V4f>(offset_plane, k0, k1);
        const V4i old_source = load_2x2<V4i>(source_plane, k0, k1);
        const V4f same = 0.01f * (old_depth < depth ? old_depth : depth) + 0.02f;
        const V4i wins =
            (reach != 0) & ((old_source < 0) | (depth < old_depth - same) |
                            ((abs4(depth - old_depth) <= same) & (offset < old_offset)));
        store_2x2(depth_plane, k0, k1, V4f(wins ? depth : old_depth));
        store_2x2(offset_plane, k0, k1, V4f(wins ? offset : old_offset));
        store_2x2(source_plane, k0, k1, V4i(wins ? V4i{i, i, i, i} : old_source));
        counts.outside += !inside;
        continue;
      }
#endif
      for (int dv = 0; dv < 2; ++dv) {
        if (!in_v[dv]) continue;
        for (int du = 0; du < 2; ++du) {
          if (!in_u[du]) continue;
          const bool reach = reach_v[dv] & reach_u[du];
          inside |= reach;
          const float corrected = range + scale * (term_u[du] + term_v[dv]);
          const float depth = detail::select(corrected > 0.0f, corrected, range);
          const float offset = off_u[du] + off_v[dv];
          const int k = row[dv] + col[du];
          const float old_depth = depth_plane[k], old_offset = offset_plane[k];
          const int old_source = source_plane[k];
          const float same = 0.01f * std::min(depth, old_depth) + 0.02f;
          const bool wins =
              reach & ((old_source < 0) | (depth < old_depth - same) |
                       ((std::fabs(depth - old_depth) <= same) & (offset < old_offset)));
          depth_plane[k] = detail::select(wins, depth, old_depth);
          offset_plane[k] = detail::select(wins, offset, old_offset);
          source_plane[k] = wins ? i : old_source;
        }
      }
      counts.outside += !inside;
    }
  }
  // Points that won no pixel are hidden behind a nearer surface (or crowded out by their own):
  // the winners are counted in the pass below, each point once (its bit in won_, a plane of bits
  // that stays in the first-level cache).
  std::fill(won_.begin(), won_.end(), 0u);
  std::uint64_t* const won = won_.data();
  int winners = 0;

  // The warped planes. A crack between two opposite reached neighbours on one surface (ranges
  // within 10% of each other) takes their mean range, the larger variance and the fewer
  // samples; across a depth edge it takes the nearer neighbour's model.
  float* out_mean = model_.data();
  float* out_variance = model_.data() + n;
  float* out_samples = model_.data() + 2 * n;
  for (int y = 0; y < h; ++y) {
    const std::size_t o = static_cast<std::size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      const std::size_t i = o + x;
      const int s = source_[i];
      if (s >= 0) {
        ++counts.reached;
        const auto k = static_cast<std::size_t>(s);
        const std::uint64_t bit = std::uint64_t{1} << (k % 64);
        winners += (won[k / 64] & bit) == 0;
        won[k / 64] |= bit;
        out_mean[i] = depth_[i];
        out_variance[i] = variance[k];
        out_samples[i] = samples[k];
        label_[i] = label[k];
        continue;
      }
      // The pair of opposite neighbours whose nearer member is nearest.
      std::size_t a = 0, b = 0;
      bool found = false;
      const auto consider = [&](std::size_t p, std::size_t q) {
        if (source_[p] < 0 || source_[q] < 0) return;
        if (!found || std::min(depth_[p], depth_[q]) < std::min(depth_[a], depth_[b])) {
          a = p;
          b = q;
          found = true;
        }
      };
      if (x > 0 && x + 1 < w) consider(i - 1, i + 1);
      if (y > 0 && y + 1 < h) consider(i - w, i + w);
      if (!found) {
        ++counts.uncovered;
        out_mean[i] = 0.0f;
        out_variance[i] = 0.0f;
        out_samples[i] = 0.0f;
        label_[i] = 0;
        continue;
      }
      ++counts.cracks;
      if (depth_[b] < depth_[a]) std::swap(a, b);  // a: the nearer
      const auto ka = static_cast<std::size_t>(source_[a]);
      const auto kb = static_cast<std::size_t>(source_[b]);
      label_[i] = label[ka];
      if (depth_[b] - depth_[a] <= 0.1f * depth_[a]) {
        out_mean[i] = 0.5f * (depth_[a] + depth_[b]);
        out_variance[i] = std::max(variance[ka], variance[kb]);
        out_samples[i] = std::min(samples[ka], samples[kb]);
      } else {
        out_mean[i] = depth_[a];
        out_variance[i] = variance[ka];
        out_samples[i] = samples[ka];
      }
    }
    // The row above is read no more (cracks look one row up and down): its sources reset for
    // the next warp while it is in the cache.
    if (y > 0) std::fill_n(source_.begin() + static_cast<std::ptrdiff_t>(o - w), w, -1);
  }
  std::fill_n(source_.begin() + static_cast<std::ptrdiff_t>(n - w), w, -1);
  counts.occluded = counts.projected - counts.outside - winners;
  return counts;
}

// Without AVX2 (another compiler or CPU family) these are the baseline build again, never
// called (widest_build gives the baseline).
FOVEA_TARGET_AVX2 ModelWarpCounts ModelWarp::warp_avx2(const Pose& current_from_previous,
                                                            const float* mean,
                                                            const float* variance,
                                                            const float* samples,
                                                            const std::uint8_t* label) {
  return warp_body(current_from_previous, mean, variance, samples, label);
}

// The AVX-512 build: twice the lanes in the row loops, and mask registers for the scatter's
// selects.
FOVEA_TARGET_AVX512 ModelWarpCounts ModelWarp::warp_avx512(const Pose& current_from_previous,
                                                                const float* mean,
                                                                const float* variance,
                                                                const float* samples,
                                                                const std::uint8_t* label) {
  return warp_body(current_from_previous, mean, variance, samples, label);
}

}  // namespace fovea::attention
