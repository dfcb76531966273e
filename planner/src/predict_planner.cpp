#include "predict_planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "fovea/core/units.hpp"

namespace fovea::planner::detail {

void ScalarTrack::start(double value, double value_var, double rate_var) {
  x << value, 0.0;
  p << value_var, 0.0, 0.0, rate_var;
}

namespace {
// Constant-velocity transition and white-acceleration process noise over dt.
Eigen::Matrix2d transition(double dt) {
  Eigen::Matrix2d f;
  f << 1.0, dt, 0.0, 1.0;
  return f;
}
Eigen::Matrix2d process_noise(double dt, double q) {
  Eigen::Matrix2d m;
  const double dt2 = dt * dt;
  m << 0.25 * dt2 * dt2, 0.5 * dt2 * dt, 0.5 * dt2 * dt, dt2;
  return q * m;
}
}  // namespace

void ScalarTrack::predict(double dt, double q) {
  const Eigen::Matrix2d f = transition(dt);
  x = f * x;
  p = f * p * f.transpose() + process_noise(std::abs(dt), q);
}

void ScalarTrack::update(double measured, double r) {
  const double s = p(0, 0) + r;
  const Eigen::Vector2d k = p.col(0) / s;
  x += k * (measured - x(0));
  const Eigen::Matrix2d i_kh = Eigen::Matrix2d::Identity() - k * Eigen::RowVector2d(1.0, 0.0);
  p = i_kh * p;
}

std::pair<double, double> ScalarTrack::ahead(double dt, double q) const {
  ScalarTrack copy = *this;
  copy.predict(dt, q);
  return {copy.x(0), copy.p(0, 0)};
}

PredictPlanner::PredictPlanner(std::unique_ptr<Planner> base, const PlannerConfig& config)
    : base_(std::move(base)), config_(config), name_("predict+" + config.algorithm) {
  config_.validate();
}

PlanResult PredictPlanner::plan(const SaliencyMap& map, const ScanGeometry& geometry,
                                std::uint64_t sequence) {
  return plan(map, geometry, sequence, PlanContext{});
}

namespace {

// Per-row maximum saliency, NaN and negatives as 0, capped at 1 (the planners' reading).
double row_max(const cv::Mat1f& saliency, int r) {
  const float* p = saliency[r];
  float m = 0.0f;
  for (int c = 0; c < saliency.cols; ++c) {
    if (p[c] > m) m = p[c];
  }
  return std::min(static_cast<double>(m), 1.0);
}

bool inside(double y, const ElevationInterval& iv) { return y <= iv.top_rad && y >= iv.bottom_rad; }

}  // namespace

void PredictPlanner::update_tracks(const std::vector<ElevationInterval>& measured,
                                   double map_time_s) {
  const PredictConfig& pc = config_.predict;
  const double q = std::pow(deg_to_rad(pc.accel_sigma_deg_s2), 2);
  const double r = std::pow(deg_to_rad(pc.measurement_sigma_deg), 2);
  const double gate = deg_to_rad(pc.gate_deg);
  std::vector<bool> taken(tracks_.size(), false);
  measured_track_.assign(measured.size(), -1);
  // Nearest predicted centre first, within the gate (predicted band grown by gate_deg must
  // overlap the measured band).
  for (std::size_t m = 0; m < measured.size(); ++m) {
    const double c = 0.5 * (measured[m].top_rad + measured[m].bottom_rad);
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t t = 0; t < tracks_.size(); ++t) {
      if (taken[t]) continue;
      const double dt = map_time_s - tracks_[t].time_s;
      const double pc_rad = tracks_[t].centre.ahead(dt, q).first;
      const double pe = std::max(tracks_[t].extent.ahead(dt, q).first, 0.0);
      const bool overlaps = pc_rad - 0.5 * pe - gate <= measured[m].top_rad &&
                            pc_rad + 0.5 * pe + gate >= measured[m].bottom_rad;
      const double d = std::abs(pc_rad - c);
      if (overlaps && d < best_d) {
        best_d = d;
        best = static_cast<int>(t);
      }
    }
    measured_track_[m] = best;
    if (best >= 0) taken[static_cast<std::size_t>(best)] = true;
  }
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    if (!taken[t]) ++tracks_[t].missed;
  }
  for (std::size_t m = 0; m < measured.size(); ++m) {
    const double c = 0.5 * (measured[m].top_rad + measured[m].bottom_rad);
    const double e = measured[m].extent_rad();
    if (measured_track_[m] >= 0) {
      Track& t = tracks_[static_cast<std::size_t>(measured_track_[m])];
      const double dt = map_time_s - t.time_s;
      t.centre.predict(dt, q);
      t.extent.predict(dt, q);
      t.centre.update(c, r);
      t.extent.update(e, r);
      t.time_s = map_time_s;
      t.missed = 0;
    } else {
      Track t;
      const double rate_var = std::pow(deg_to_rad(pc.initial_rate_sigma_deg_s), 2);
      t.centre.start(c, r, rate_var);
      t.extent.start(e, r, rate_var);
      t.time_s = map_time_s;
      measured_track_[m] = static_cast<int>(tracks_.size());
      tracks_.push_back(t);
    }
  }
  // Drop stale tracks, keeping measured_track_ pointing at the right ones.
  std::vector<int> new_index(tracks_.size(), -1);
  std::size_t out = 0;
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    if (tracks_[t].missed > pc.max_coast) continue;
    new_index[t] = static_cast<int>(out);
    tracks_[out++] = tracks_[t];
  }
  tracks_.resize(out);
  for (int& t : measured_track_) t = t >= 0 ? new_index[static_cast<std::size_t>(t)] : -1;
}

PlanResult PredictPlanner::plan(const SaliencyMap& map, const ScanGeometry& geometry,
                                std::uint64_t sequence, const PlanContext& context) {
  const auto start = std::chrono::steady_clock::now();
  const auto finish = [&](PlanResult&& result) {
    result.compute_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return std::move(result);
  };
  PlanResult measured = base_->plan(map, geometry, sequence);
  if (!measured.error.empty() || map.saliency.empty()) return finish(std::move(measured));

  const PredictConfig& pc = config_.predict;
  const double map_time = context.map_time_s.value_or(frame_mid_time_s(geometry, map.frame));
  const double target_time =
      context.target_time_s.value_or(frame_mid_time_s(geometry, map.frame + 3));
  const int rows = map.saliency.rows;
  const auto& el = map.row_elevation_rad;

  std::vector<double> raw(static_cast<std::size_t>(rows));
  for (int i = 0; i < rows; ++i) raw[static_cast<std::size_t>(i)] = row_max(map.saliency, i);
  // Row cells: row i covers [bound[i+1], bound[i]] (half-way to its neighbours).
  std::vector<double> bound(static_cast<std::size_t>(rows) + 1);
  bound[0] = el[0] + 0.5 * (rows > 1 ? el[0] - el[1] : geometry.fov_v_rad());
  for (int i = 1; i < rows; ++i) bound[i] = 0.5 * (el[i - 1] + el[i]);
  bound[rows] = el[rows - 1] - 0.5 * (rows > 1 ? el[rows - 2] - el[rows - 1] : geometry.fov_v_rad());

  // Step 1: each region, as the cells of its rows that reach the threshold.
  const bool new_map = !last_frame_ || map.frame != *last_frame_;
  if (new_map) {
    if (last_frame_ && map.frame < *last_frame_) tracks_.clear();
    measured_.clear();
    if (measured.salient) {
      for (const ElevationInterval& region : measured.regions) {
        int first = -1, last = -1;
        for (int i = 0; i < rows; ++i) {
          if (inside(el[static_cast<std::size_t>(i)], region) &&
              raw[static_cast<std::size_t>(i)] >= config_.wta.threshold) {
            if (first < 0) first = i;
            last = i;
          }
        }
        if (first >= 0) measured_.push_back({bound[first], bound[last + 1]});
      }
    }
    update_tracks(measured_, map_time);  // step 2
    last_frame_ = map.frame;
    last_time_s_ = map_time;
  }
  if (measured_.empty()) return finish(std::move(measured));

  // Step 3: predicted bands.
  const double q = std::pow(deg_to_rad(pc.accel_sigma_deg_s2), 2);
  const double max_widen = deg_to_rad(pc.max_widen_deg);
  std::vector<ElevationInterval> predicted(measured_.size());
  for (std::size_t m = 0; m < measured_.size(); ++m) {
    const Track& t = tracks_[static_cast<std::size_t>(measured_track_[m])];
    const double dt = target_time - t.time_s;
    const auto [c, c_var] = t.centre.ahead(dt, q);
    const auto [e_raw, e_var] = t.extent.ahead(dt, q);
    const double e = std::max(e_raw, 0.0);
    // Widened by the growth of the ends' uncertainty from now to the target time (the
    // planner's margin already covers the measurement's own quantisation).
    const double var_now = t.centre.p(0, 0) + 0.25 * t.extent.p(0, 0);
    const double var_then = c_var + 0.25 * e_var;
    const double widen =
        std::min(pc.widen_sigmas * std::sqrt(std::max(var_then - var_now, 0.0)), max_widen);
    predicted[m] = {c + 0.5 * e + widen, c - 0.5 * e - widen};
  }

  // Step 4: the rewritten map (one column: the planners read the per-row maximum).
  SaliencyMap warped;
  warped.frame = map.frame;
  warped.row_elevation_rad = map.row_elevation_rad;
  warped.compute_ms = map.compute_ms;
  warped.saliency.create(rows, 1);
  const double floor_value = std::min(1.0, config_.wta.threshold / 0.6);
  for (int i = 0; i < rows; ++i) {
    const double y = el[static_cast<std::size_t>(i)];
    double value = raw[static_cast<std::size_t>(i)];
    bool in_predicted = false;
    for (std::size_t m = 0; m < predicted.size() && !in_predicted; ++m) {
      if (!inside(y, predicted[m])) continue;
      in_predicted = true;
      const ElevationInterval& from = measured_[m];
      const double c_to = 0.5 * (predicted[m].top_rad + predicted[m].bottom_rad);
      const double c_from = 0.5 * (from.top_rad + from.bottom_rad);
      const double scale =
          predicted[m].extent_rad() > 0.0 ? from.extent_rad() / predicted[m].extent_rad() : 0.0;
      const double source_y = std::clamp(c_from + (y - c_to) * scale, from.bottom_rad, from.top_rad);
      // The row whose cell holds source_y, kept inside the region's rows.
      int best = 0;
      double best_d = std::numeric_limits<double>::infinity();
      for (int j = 0; j < rows; ++j) {
        const double yj = el[static_cast<std::size_t>(j)];
        if (!inside(yj, from)) continue;
        if (std::abs(yj - source_y) < best_d) {
          best_d = std::abs(yj - source_y);
          best = j;
        }
      }
      value = std::max(raw[static_cast<std::size_t>(best)], floor_value);
    }
    if (!in_predicted) {
      for (const ElevationInterval& region : measured.regions) {
        if (inside(y, region)) value = 0.0;
      }
    }
    warped.saliency(i, 0) = static_cast<float>(value);
  }
  // Edge hints apply where a predicted band ends at the row a hint was measured at (a track
  // that has not moved the band); the measurement above goes without them, as its regions are
  // shrunk by the margin.
  PlanResult result = base_->plan(warped, geometry, sequence, context);
  return finish(std::move(result));
}

}  // namespace fovea::planner::detail
