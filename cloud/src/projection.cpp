#include "fovea/cloud/projection.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"

namespace fovea::cloud {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kMaxCounts = 65535.0;
constexpr int kMaxSide = 100000;
constexpr double kMaxPixels = 5e7;

double deg(double rad) { return rad * 180.0 / kPi; }
double rad(double deg) { return deg * kPi / 180.0; }

}  // namespace

void ProjectionConfig::validate() const {
  require_in_half_open("projection.fov_h_deg", fov_h_deg, 0.0, 360.0);
  require_in_half_open("projection.fov_v_deg", fov_v_deg, 0.0, 180.0);
  require_in_range("projection.az_center_deg", az_center_deg, -180.0, 180.0);
  require_in_range("projection.el_center_deg", el_center_deg, -90.0 + fov_v_deg / 2.0,
                   90.0 - fov_v_deg / 2.0);
  require_in_range("projection.width", width, 1, kMaxSide);
  require_in_range("projection.height", height, 1, kMaxSide);
  // A frame is a float image per channel: keep one within a few hundred megabytes.
  if (static_cast<double>(width) * height > kMaxPixels)
    throw ConfigError("projection.width", std::to_string(width) + " x " + std::to_string(height) +
                                              " pixels: width x height must be at most 50,000,000");
  require_in_half_open("projection.range_unit_m", range_unit_m, 0.0, 1e6);
  require_in_half_open("projection.max_range_m", max_range_m, 0.0, kMaxCounts * range_unit_m);
  require_in_half_open("projection.intensity_full_scale", intensity_full_scale, 0.0, 1e30);
  if (!ring_row.empty() && row_elevation_deg.empty())
    throw ConfigError("projection.ring_row", "needs row_elevation_deg (rows per laser)");
  for (std::size_t r = 0; r < ring_row.size(); ++r)
    if (ring_row[r] < -1 || ring_row[r] >= height)
      throw ConfigError("projection.ring_row", "ring " + std::to_string(r) + " -> row " +
                                                   std::to_string(ring_row[r]) +
                                                   ": must be -1 or in [0, height)");
  if (!row_elevation_deg.empty()) {
    if (row_elevation_deg.size() != static_cast<std::size_t>(height))
      throw ConfigError("projection.row_elevation_deg",
                        std::to_string(row_elevation_deg.size()) + " rows for height " +
                            std::to_string(height));
    const double top = el_center_deg + fov_v_deg / 2.0, bottom = el_center_deg - fov_v_deg / 2.0;
    for (std::size_t i = 0; i < row_elevation_deg.size(); ++i) {
      const double e = row_elevation_deg[i];
      if (!std::isfinite(e) || e > top || e < bottom)
        throw ConfigError("projection.row_elevation_deg",
                          "row " + std::to_string(i) + " = " + std::to_string(e) +
                              ": must be inside the field [" + std::to_string(bottom) + ", " +
                              std::to_string(top) + "]");
      if (i > 0 && !(e < row_elevation_deg[i - 1]))
        throw ConfigError("projection.row_elevation_deg",
                          "row " + std::to_string(i) + ": elevations must decrease (top first)");
    }
  }
}

ProjectionStats& ProjectionStats::operator+=(const ProjectionStats& o) noexcept {
  points += o.points;
  projected += o.projected;
  occluded += o.occluded;
  outside += o.outside;
  zero_range += o.zero_range;
  non_finite += o.non_finite;
  beyond_max += o.beyond_max;
  return *this;
}

// ---------------------------------------------------------------------------------------------
// Data extent and the derived defaults.

constexpr double kElBinDeg = 0.02;

void DataExtent::add(const Sweep& sweep) {
  for (std::size_t i = 0; i < sweep.points.size(); ++i) {
    const Eigen::Vector3d p = sweep.points[i].cast<double>();
    if (!p.allFinite()) continue;
    const double r = p.norm();
    if (r <= 0.0) continue;
    const double el = deg(std::atan2(p.z(), std::hypot(p.x(), p.y())));
    const double az = deg(std::atan2(p.y(), p.x()));
    range_max_m = std::max(range_max_m, r);
    ++azimuth_bins[std::clamp(static_cast<int>(std::floor(az + 180.0)), 0, 359)];
    ++elevation_bins[std::clamp(static_cast<int>(std::floor((el + 90.0) / kElBinDeg)), 0,
                                static_cast<int>(elevation_bins.size()) - 1)];
    if (sweep.has_intensity()) intensity_max = std::max(intensity_max, double(sweep.intensity[i]));
    ++points;
  }
  has_intensity = (sweeps == 0 || has_intensity) && sweep.has_intensity();
  ++sweeps;
  // Quantiles of the elevation histogram (bin edges).
  const double skip = 0.0005 * static_cast<double>(points);
  double below = 0.0;
  std::size_t lo = 0, hi = elevation_bins.size() - 1;
  for (; lo < elevation_bins.size(); ++lo) {
    below += static_cast<double>(elevation_bins[lo]);
    if (below > skip) break;
  }
  double above = 0.0;
  for (; hi > 0; --hi) {
    above += static_cast<double>(elevation_bins[hi]);
    if (above > skip) break;
  }
  if (points > 0) {
    el_min_deg = -90.0 + lo * kElBinDeg;
    el_max_deg = std::max(el_min_deg, -90.0 + (hi + 1) * kElBinDeg);
  }
}

double DataExtent::row_spacing_deg() const noexcept {
  const int first = static_cast<int>(std::lround((el_min_deg + 90.0) / kElBinDeg));
  const int last = static_cast<int>(std::lround((el_max_deg + 90.0) / kElBinDeg));  // exclusive
  for (int k = 5; k <= 100; ++k) {
    const int rows = (last - first) / k;
    if (rows < 1) return k * kElBinDeg;
    std::vector<double> count(rows, 0.0);
    double sum = 0.0;
    for (int r = 0; r < rows; ++r) {
      // From the top down, so a partial row (left out) is at the bottom.
      for (int b = last - (r + 1) * k; b < last - r * k; ++b) count[r] += double(elevation_bins[b]);
      sum += count[r];
    }
    if (*std::min_element(count.begin(), count.end()) >= 0.25 * sum / rows) return k * kElBinDeg;
  }
  return 100 * kElBinDeg;
}

double DataExtent::azimuth_coverage() const noexcept {
  const auto occupied = std::count_if(azimuth_bins.begin(), azimuth_bins.end(),
                                      [](std::uint64_t c) { return c > 0; });
  return static_cast<double>(occupied) / 360.0;
}

namespace {

// The largest circular run of occupied azimuth bins: first bin and length.
struct Run {
  int first = 0, length = 0;
};
Run largest_run(const std::vector<std::uint64_t>& bins) {
  Run best;
  const int n = static_cast<int>(bins.size());
  for (int start = 0; start < n; ++start) {
    if (bins[start] == 0 || bins[(start + n - 1) % n] != 0) continue;  // runs start after a gap
    int len = 0;
    while (len < n && bins[(start + len) % n] != 0) ++len;
    if (len > best.length) best = {start, len};
  }
  if (best.length == 0 && bins[0] != 0) best = {0, n};  // no gap at all: the full turn
  return best;
}

}  // namespace

double DataExtent::azimuth_center_deg() const noexcept {
  const Run run = largest_run(azimuth_bins);
  double c = run.first + run.length / 2.0 - 180.0;
  if (c > 180.0) c -= 360.0;
  return c;
}

namespace {

// The median elevation (degrees) of each laser index of a "ring" field; NaN where absent.
std::vector<double> ring_medians(const Sweep& sweep) {
  std::vector<std::vector<double>> by_ring(65536);
  int top = -1;
  for (std::size_t i = 0; i < sweep.points.size(); ++i) {
    const Eigen::Vector3d p = sweep.points[i].cast<double>();
    if (!p.allFinite() || p.norm() <= 0.0) continue;
    by_ring[sweep.ring[i]].push_back(deg(std::atan2(p.z(), std::hypot(p.x(), p.y()))));
    top = std::max(top, static_cast<int>(sweep.ring[i]));
  }
  std::vector<double> medians(top + 1, std::numeric_limits<double>::quiet_NaN());
  for (int r = 0; r <= top; ++r) {
    std::vector<double>& e = by_ring[r];
    if (e.empty()) continue;
    std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
    medians[r] = e[e.size() / 2];
  }
  return medians;
}

// One row per laser index of a "ring" field: the median elevation of its points, top first.
std::vector<double> rows_from_ring_field(const Sweep& sweep) {
  std::vector<double> rows;
  for (double m : ring_medians(sweep))
    if (!std::isnan(m)) rows.push_back(m);
  std::sort(rows.begin(), rows.end(), std::greater<double>());
  // Two rings at one elevation are one row to the projection (rows must decrease).
  rows.erase(std::unique(rows.begin(), rows.end(),
                         [](double a, double b) { return std::abs(a - b) < 1e-6; }),
             rows.end());
  return rows;
}

}  // namespace

ScanOrderRings find_scan_order_rings(const Sweep& sweep) {
  if (sweep.has_ring()) return {};
  // The azimuth unwrapped along the points: each full turn since the first point is the next
  // laser (a sweep cut at some azimuth, as KITTI's at the camera, starts every laser there).
  // Dummy points at the origin have no azimuth and join the turn they are in.
  std::vector<double> turn_of(sweep.points.size(), -1.0);
  double previous = std::numeric_limits<double>::quiet_NaN(), turned = 0.0;
  std::size_t steps = 0;
  for (std::size_t i = 0; i < sweep.points.size(); ++i) {
    const Eigen::Vector3d p = sweep.points[i].cast<double>();
    if (!p.allFinite() || p.norm() <= 0.0) continue;
    const double az = deg(std::atan2(p.y(), p.x()));
    if (!std::isnan(previous)) {
      turned += std::remainder(az - previous, 360.0);
      ++steps;
    }
    previous = az;
    turn_of[i] = turned;
  }
  const double direction = turned < 0.0 ? -1.0 : 1.0;
  // A turn is complete half a step before 360 deg: the next laser's first point is at the
  // first one's azimuth, up to rounding.
  const double half_step = steps > 0 ? 0.5 * std::abs(turned) / static_cast<double>(steps) : 0.0;
  const double turns = std::floor((std::abs(turned) + half_step) / 360.0) + 1.0;
  if (turns < 4.0 || turns > 1024.0) return {};
  const std::size_t n = static_cast<std::size_t>(turns);
  ScanOrderRings rings;
  std::vector<std::vector<double>> elevations(n);
  std::size_t current = 0;
  for (std::size_t i = 0; i < sweep.points.size(); ++i) {
    const Eigen::Vector3d p = sweep.points[i].cast<double>();
    if (p.allFinite() && p.norm() > 0.0) {
      const double t = std::max(0.0, direction * turn_of[i] + half_step) / 360.0;
      const std::size_t k = std::min(n - 1, static_cast<std::size_t>(t));
      // A laser's turn is one run of points: a point back in an earlier turn (azimuth jitter at
      // the cut) stays in the current one.
      current = std::max(current, k);
      elevations[current].push_back(deg(std::atan2(p.z(), std::hypot(p.x(), p.y()))));
    }
    while (rings.first_point.size() < current + 1) rings.first_point.push_back(i);
  }
  // Every turn holds a good share of the typical one's points (no laser is a handful of
  // points: those are jitter, or a cloud in another order).
  std::vector<std::size_t> counts;
  for (const auto& e : elevations) counts.push_back(e.size());
  std::vector<std::size_t> sorted = counts;
  std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.end());
  for (std::size_t c : counts)
    if (c < sorted[n / 2] / 4 || c == 0) return {};
  for (std::vector<double>& e : elevations) {
    std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
    rings.elevation_deg.push_back(e[e.size() / 2]);
  }
  // Lasers come in elevation order; a cloud in any other order has turns but no such medians.
  // A step back of under half the mean spacing is allowed: a laser mounted off the origin
  // looks higher or lower with range, so close lasers' medians may swap.
  const double mean_step = (rings.elevation_deg[n - 1] - rings.elevation_deg[0]) / (n - 1);
  if (mean_step == 0.0) return {};
  for (std::size_t k = 1; k < n; ++k) {
    const double step = rings.elevation_deg[k] - rings.elevation_deg[k - 1];
    if (step / mean_step < -0.5) return {};
  }
  return rings;
}

namespace {

// Each run of `rings` takes the index of the nearest of `ring_elevation_deg`.
void label_runs(Sweep& sweep, const ScanOrderRings& rings,
                const std::vector<double>& ring_elevation_deg) {
  sweep.ring.assign(sweep.points.size(), 0);
  for (std::size_t k = 0; k < rings.first_point.size(); ++k) {
    std::size_t best = 0;
    for (std::size_t r = 1; r < ring_elevation_deg.size(); ++r)
      if (std::abs(ring_elevation_deg[r] - rings.elevation_deg[k]) <
          std::abs(ring_elevation_deg[best] - rings.elevation_deg[k]))
        best = r;
    const std::size_t end =
        k + 1 < rings.first_point.size() ? rings.first_point[k + 1] : sweep.points.size();
    // Points before the first run (dummies at the origin) join it.
    const std::size_t begin = k == 0 ? 0 : rings.first_point[k];
    std::fill(sweep.ring.begin() + static_cast<std::ptrdiff_t>(begin),
              sweep.ring.begin() + static_cast<std::ptrdiff_t>(end),
              static_cast<std::uint16_t>(best));
  }
}

}  // namespace

bool assign_scan_order_rings(Sweep& sweep, const std::vector<double>& ring_elevation_deg) {
  if (ring_elevation_deg.empty() || ring_elevation_deg.size() > 65536) return false;
  const ScanOrderRings rings = find_scan_order_rings(sweep);
  if (rings.empty()) return false;
  label_runs(sweep, rings, ring_elevation_deg);
  return true;
}

LaserRings::LaserRings(Sweep& first) {
  const ScanOrderRings runs = find_scan_order_rings(first);
  if (!runs.empty()) {
    scan_ring_elevation_deg_ = runs.elevation_deg;
    label_runs(first, runs, scan_ring_elevation_deg_);
    from_scan_order_ = true;
  }
  rows_deg_ = find_laser_rows(first);
  ring_rows_ = find_ring_rows(first, rows_deg_);
}

bool LaserRings::apply(Sweep& sweep) const {
  return !from_scan_order_ || assign_scan_order_rings(sweep, scan_ring_elevation_deg_);
}

std::vector<int> find_ring_rows(const Sweep& sweep, const std::vector<double>& rows_deg) {
  if (!sweep.has_ring() || rows_deg.empty()) return {};
  const std::vector<double> medians = ring_medians(sweep);
  std::vector<int> out(medians.size(), -1);
  for (std::size_t r = 0; r < medians.size(); ++r) {
    if (std::isnan(medians[r])) continue;
    std::size_t best = 0;
    for (std::size_t i = 1; i < rows_deg.size(); ++i)
      if (std::abs(rows_deg[i] - medians[r]) < std::abs(rows_deg[best] - medians[r])) best = i;
    out[r] = static_cast<int>(best);
  }
  return out;
}

std::vector<double> find_laser_rows(const Sweep& sweep) {
  if (sweep.has_ring()) return rows_from_ring_field(sweep);
  // Elevation histogram in fine bins; a laser is a peak holding many points, its neighbours on
  // both sides within the smallest laser spacing dropping well below it.
  constexpr double kBinDeg = 0.02;
  constexpr double kLo = -90.0;
  const int bins = static_cast<int>(180.0 / kBinDeg);
  std::vector<double> h(bins, 0.0);
  std::size_t n = 0;
  for (const Eigen::Vector3f& pf : sweep.points) {
    const Eigen::Vector3d p = pf.cast<double>();
    if (!p.allFinite() || p.norm() <= 0.0) continue;
    const double el = deg(std::atan2(p.z(), std::hypot(p.x(), p.y())));
    h[std::clamp(static_cast<int>((el - kLo) / kBinDeg), 0, bins - 1)] += 1.0;
    ++n;
  }
  if (n < 100) return {};
  // Smooth over 3 bins, then keep local maxima within +-0.1 deg that stand out.
  std::vector<double> s(bins, 0.0);
  for (int i = 1; i + 1 < bins; ++i) s[i] = (h[i - 1] + h[i] + h[i + 1]) / 3.0;
  const int half = static_cast<int>(0.1 / kBinDeg);
  std::vector<int> peaks;
  for (int i = half; i + half < bins; ++i) {
    if (s[i] <= 0.0) continue;
    bool is_max = true;
    for (int k = -half; k <= half && is_max; ++k)
      if (k != 0 && (s[i + k] > s[i] || (k < 0 && s[i + k] == s[i]))) is_max = false;
    if (!is_max) continue;
    // A ring: the valleys on both sides fall below half the peak.
    double left = s[i], right = s[i];
    for (int k = 1; k <= 4 * half && i - k >= 0; ++k) left = std::min(left, s[i - k]);
    for (int k = 1; k <= 4 * half && i + k < bins; ++k) right = std::min(right, s[i + k]);
    if (left < 0.5 * s[i] && right < 0.5 * s[i]) peaks.push_back(i);
  }
  // A ring holds a good share of the median ring's points (a stray return is no laser); the
  // rings must hold most of the points (within +-2 bins of a peak) and be at least 4.
  auto near_peak = [&](int p) {
    double c = 0.0;
    for (int k = -2; k <= 2; ++k)
      if (p + k >= 0 && p + k < bins) c += h[p + k];
    return c;
  };
  if (!peaks.empty()) {
    std::vector<double> counts;
    for (int p : peaks) counts.push_back(near_peak(p));
    std::nth_element(counts.begin(), counts.begin() + counts.size() / 2, counts.end());
    const double median = counts[counts.size() / 2];
    std::erase_if(peaks, [&](int p) { return near_peak(p) < 0.2 * median; });
  }
  double held = 0.0;
  for (int p : peaks) held += near_peak(p);
  if (peaks.size() < 4 || peaks.size() > 1024 || held < 0.6 * static_cast<double>(n)) return {};
  std::vector<double> rows;
  for (auto it = peaks.rbegin(); it != peaks.rend(); ++it) {
    // Centroid of the peak's bins for sub-bin precision.
    double w = 0.0, m = 0.0;
    for (int k = -2; k <= 2; ++k) {
      const int b = *it + k;
      if (b < 0 || b >= bins) continue;
      w += h[b];
      m += h[b] * (kLo + (b + 0.5) * kBinDeg);
    }
    rows.push_back(m / w);
  }
  return rows;
}

namespace {

template <typename T>
T pick(const std::optional<T>& given, T derived) {
  return given ? *given : derived;
}

// The smallest of 1, 2, 5 x 10^k mm such that `range_m` fits 65535 counts.
double nice_range_unit(double range_m) {
  for (double decade = 1e-3; decade < 1e6; decade *= 10.0)
    for (double m : {1.0, 2.0, 5.0})
      if (range_m <= kMaxCounts * m * decade) return m * decade;
  return 1e6;
}

}  // namespace

ProjectionConfig derive_projection(const DataExtent& extent, const ProjectionRequest& rq,
                                   const std::vector<double>& laser_rows,
                                   const std::vector<int>& ring_rows) {
  if (rq.width && rq.resolution_h_deg)
    throw ConfigError("--width", "give either --width or --res-h, not both");
  if (rq.height && rq.resolution_v_deg)
    throw ConfigError("--height", "give either --height or --res-v, not both");
  if (rq.rows != "even" && rq.rows != "lasers")
    throw ConfigError("--rows", "'" + rq.rows + "': must be even or lasers");
  if (extent.points == 0) throw ConfigError("data", "no point with a positive finite range");
  const bool lasers = rq.rows == "lasers";
  if (lasers && laser_rows.empty())
    throw ConfigError("--rows", "lasers: the data shows no distinct laser rings; use even");
  if (lasers && (rq.height || rq.resolution_v_deg || rq.fov_v_deg || rq.el_center_deg))
    throw ConfigError("--rows", "lasers sets the rows and the vertical field; drop --height, "
                                "--res-v, --fov-v and --el-center");

  ProjectionConfig c;
  const bool full_turn = extent.azimuth_coverage() > 0.9;
  if (rq.fov_h_deg) {
    c.fov_h_deg = *rq.fov_h_deg;
  } else {
    const Run run = largest_run(extent.azimuth_bins);
    c.fov_h_deg = full_turn ? 90.0 : std::min(360.0, double(run.length));
  }
  c.az_center_deg = pick(rq.az_center_deg, full_turn ? 0.0 : extent.azimuth_center_deg());

  std::vector<double> rows_deg;
  if (lasers) {
    rows_deg = laser_rows;
    // The field reaches half a spacing beyond the end rows, as the reader's rows do.
    const double top = rows_deg.size() > 1 ? rows_deg[0] + (rows_deg[0] - rows_deg[1]) / 2 : rows_deg[0] + 0.25;
    const std::size_t m = rows_deg.size();
    const double bottom = m > 1 ? rows_deg[m - 1] - (rows_deg[m - 2] - rows_deg[m - 1]) / 2
                                : rows_deg[0] - 0.25;
    c.fov_v_deg = top - bottom;
    c.el_center_deg = (top + bottom) / 2.0;
    c.height = static_cast<int>(m);
    c.row_elevation_deg = rows_deg;
    c.ring_row = ring_rows;
  } else {
    // Default vertical resolution: the mean laser spacing when rings show, else the finest
    // spacing without empty rows.
    const double res_v = pick(rq.resolution_v_deg,
                              laser_rows.size() > 1
                                  ? (laser_rows.front() - laser_rows.back()) / (laser_rows.size() - 1)
                                  : extent.row_spacing_deg());
    if (!(res_v > 0.0)) throw ConfigError("--res-v", "must be > 0");
    const double span = extent.el_max_deg - extent.el_min_deg;
    c.fov_v_deg = pick(rq.fov_v_deg, std::min(180.0, span + res_v));
    c.el_center_deg =
        pick(rq.el_center_deg, (extent.el_max_deg + extent.el_min_deg) / 2.0);
    c.height = rq.height ? *rq.height
                         : std::max(1, static_cast<int>(std::lround(c.fov_v_deg / res_v)));
  }
  // Default horizontal resolution: a laser's azimuth spacing, points per revolution per laser
  // (the lasers found, else as many as rows of the data's own row spacing fit the extent; not
  // the requested rows, so --res-v does not change the columns).
  const double lasers_seen =
      laser_rows.size() > 1
          ? static_cast<double>(laser_rows.size())
          : std::max(1.0, (extent.el_max_deg - extent.el_min_deg) / extent.row_spacing_deg());
  const double per_laser = static_cast<double>(extent.points) /
                           std::max<std::size_t>(1, extent.sweeps) / lasers_seen;
  double res_h = 360.0 * extent.azimuth_coverage() / std::max(1.0, per_laser);
  res_h = pick(rq.resolution_h_deg, res_h);
  if (!(res_h > 0.0)) throw ConfigError("--res-h", "must be > 0");
  c.width = rq.width ? *rq.width
                     : std::max(1, static_cast<int>(std::lround(c.fov_h_deg / res_h)));

  const double largest = extent.range_max_m;
  c.range_unit_m = pick(rq.range_unit_m, nice_range_unit(largest));
  c.max_range_m = pick(rq.max_range_m,
                       std::min(kMaxCounts * c.range_unit_m, std::max(std::ceil(largest), 1.0)));
  if (!rq.range_unit_m && rq.max_range_m && *rq.max_range_m > 0)
    c.range_unit_m = std::max(c.range_unit_m, nice_range_unit(*rq.max_range_m));
  // Full scale: the smallest of 1, 255, 65535 covering the data, as sensors store intensity.
  double full = 1.0;
  if (extent.intensity_max > 1.0) full = 255.0;
  if (extent.intensity_max > 255.0) full = 65535.0;
  if (extent.intensity_max > 65535.0) full = extent.intensity_max;
  c.intensity_full_scale = pick(rq.intensity_full_scale, full);
  c.validate();
  return c;
}

// ---------------------------------------------------------------------------------------------
// Projector

Projector::Projector(ProjectionConfig config) : config_(std::move(config)) {
  config_.validate();
  az_left_rad_ = rad(config_.az_center_deg + config_.fov_h_deg / 2.0);
  col_step_rad_ = rad(config_.fov_h_deg) / config_.width;
  el_top_rad_ = rad(config_.el_center_deg + config_.fov_v_deg / 2.0);
  el_bottom_rad_ = rad(config_.el_center_deg - config_.fov_v_deg / 2.0);
  row_step_rad_ = rad(config_.fov_v_deg) / config_.height;
  for (double e : config_.row_elevation_deg) row_el_rad_.push_back(rad(e));
  for (std::size_t i = 1; i < row_el_rad_.size(); ++i)
    row_bound_rad_.push_back((row_el_rad_[i - 1] + row_el_rad_[i]) / 2.0);
  if (row_el_rad_.size() > 1) {
    // End rows reach half their spacing beyond their centre, within the field.
    const std::size_t m = row_el_rad_.size();
    el_top_rad_ = std::min(el_top_rad_, row_el_rad_[0] + (row_el_rad_[0] - row_el_rad_[1]) / 2);
    el_bottom_rad_ = std::max(el_bottom_rad_,
                              row_el_rad_[m - 1] - (row_el_rad_[m - 2] - row_el_rad_[m - 1]) / 2);
  }
}

bool Projector::pixel_of(const Eigen::Vector3f& pf, int& row, int& col) const {
  const Eigen::Vector3d p = pf.cast<double>();
  if (!p.allFinite() || p.squaredNorm() <= 0.0) return false;
  const double az = std::atan2(p.y(), p.x());
  const double el = std::atan2(p.z(), std::hypot(p.x(), p.y()));
  // Columns count from the left edge towards decreasing azimuth, wrapped into one turn.
  double d = std::fmod(az_left_rad_ - az, 2.0 * kPi);
  if (d < 0.0) d += 2.0 * kPi;
  const double c = std::floor(d / col_step_rad_);
  if (c >= config_.width) return false;
  if (el > el_top_rad_ || el < el_bottom_rad_) return false;
  if (row_el_rad_.empty()) {
    const double r = std::floor((el_top_rad_ - el) / row_step_rad_);
    if (r < 0.0 || r >= config_.height) return false;
    row = static_cast<int>(r);
  } else {
    // Boundaries decrease; the row is the number of boundaries above the point.
    const auto it = std::upper_bound(row_bound_rad_.begin(), row_bound_rad_.end(), el,
                                     std::greater<double>());
    row = static_cast<int>(it - row_bound_rad_.begin());
  }
  col = static_cast<int>(c);
  return true;
}

ProjectedSweep Projector::project(const Sweep& sweep) const {
  if (sweep.has_intensity() && sweep.intensity.size() != sweep.points.size())
    throw std::invalid_argument("cloud::Projector: sweep has " +
                                std::to_string(sweep.intensity.size()) + " intensities for " +
                                std::to_string(sweep.points.size()) + " points");
  ProjectedSweep out;
  ProjectionStats& s = out.stats;
  io::SequenceFrame& f = out.frame;
  f.range_m = cv::Mat1f(config_.height, config_.width, 0.0f);
  if (sweep.has_intensity()) f.intensity = cv::Mat1f(config_.height, config_.width, 0.0f);
  f.row_elevation_rad = row_el_rad_;
  s.points = sweep.points.size();
  for (std::size_t i = 0; i < sweep.points.size(); ++i) {
    const Eigen::Vector3f& p = sweep.points[i];
    if (!p.allFinite()) {
      ++s.non_finite;
      continue;
    }
    const double r = p.cast<double>().norm();
    if (r <= 0.0) {
      ++s.zero_range;
      continue;
    }
    if (r > config_.max_range_m) {
      ++s.beyond_max;
      continue;
    }
    int row = 0, col = 0;
    if (!pixel_of(p, row, col)) {
      ++s.outside;
      continue;
    }
    // A listed laser's point goes to its laser's row (the column is as pixel_of found it).
    if (sweep.has_ring() && sweep.ring[i] < config_.ring_row.size() &&
        config_.ring_row[sweep.ring[i]] >= 0)
      row = config_.ring_row[sweep.ring[i]];
    float& px = f.range_m(row, col);
    if (px == 0.0f) {
      ++s.projected;
    } else if (static_cast<float>(r) < px) {
      ++s.occluded;  // the farther point it replaces
    } else {
      ++s.occluded;
      continue;
    }
    px = static_cast<float>(r);
    if (sweep.has_intensity())
      f.intensity(row, col) = static_cast<float>(
          std::clamp(sweep.intensity[i] / config_.intensity_full_scale, 0.0, 1.0));
  }
  return out;
}

io::SequenceMeta Projector::meta() const {
  io::SequenceMeta m;
  m.width = config_.width;
  m.height = config_.height;
  m.range_unit_m = config_.range_unit_m;
  m.max_range_m = config_.max_range_m;
  m.projection = io::Projection::spherical;
  m.fov_h_deg = config_.fov_h_deg;
  m.fov_v_deg = config_.fov_v_deg;
  m.az_center_deg = config_.az_center_deg;
  m.el_center_deg = config_.el_center_deg;
  return m;
}

// ---------------------------------------------------------------------------------------------
// Writer

namespace {

io::SequenceMeta writer_meta(const Projector& projector, const SequenceOptions& o) {
  io::SequenceMeta m = projector.meta();
  m.name = o.name;
  m.description = o.description;
  m.frame_rate_hz = o.frame_rate_hz;
  m.camera_motion = o.camera_motion;
  return m;
}

}  // namespace

SweepSequenceWriter::SweepSequenceWriter(const std::filesystem::path& folder,
                                         Projector projector, const SequenceOptions& options)
    : projector_(std::move(projector)),
      writer_(folder, writer_meta(projector_, options),
              io::WriterOptions{options.overwrite, options.intensity_bits}) {}

ProjectionStats SweepSequenceWriter::write(const Sweep& sweep,
                                           const std::optional<StampedPose>& pose) {
  ProjectedSweep p = projector_.project(sweep);
  p.frame.pose = pose;
  writer_.write(p.frame);
  return p.stats;
}

void SweepSequenceWriter::finish() { writer_.finish(); }

}  // namespace fovea::cloud
