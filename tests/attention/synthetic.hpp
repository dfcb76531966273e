#pragma once
// Synthetic range frames for the attention tests: the default scanner's uniform grid
// (450 x 80, 90 x 62.5 deg), a flat wall x = const in world coordinates seen from a sensor
// pose, boxes of constant range pasted in front, and Gaussian range noise.

#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "fovea/attention/background_attention.hpp"
#include "fovea/core/frame.hpp"
#include "fovea/core/geometry.hpp"
#include "fovea/core/scan_geometry.hpp"

namespace fovea::attention::testing {

/// Row elevations and column azimuths of a uniform frame of the default scanner: rows as the
/// uniform plan (ScanGeometry::uniform_elevation_rad), columns as the receiver's grid
/// (az = fov_h / 2 - (c + 0.5) fov_h / width).
struct Grid {
  int width = 450;
  int height = 80;
  std::vector<double> elevation_rad;
  std::vector<double> azimuth_rad;
};

inline Grid default_grid(int width = 450, int height = 80) {
  const ScanGeometry geometry;
  Grid g;
  g.width = width;
  g.height = height;
  for (int i = 0; i < height; ++i)
    g.elevation_rad.push_back(geometry.uniform_elevation_rad(i, height));
  for (int j = 0; j < width; ++j) {
    g.azimuth_rad.push_back(0.5 * geometry.fov_h_rad() - (j + 0.5) * geometry.fov_h_rad() / width);
  }
  return g;
}

inline Pose translation(double x, double y = 0.0, double z = 0.0) {
  Pose p = Pose::Identity();
  p.translation() = Eigen::Vector3d(x, y, z);
  return p;
}

/// Range along every ray of `grid` to the plane x = wall_x_m (world), seen from the sensor at
/// `world_from_sensor`. Every ray of the default field hits it (x component >= cos 45 cos 31).
inline cv::Mat1f wall_range(const Grid& grid, double wall_x_m, const Pose& world_from_sensor) {
  cv::Mat1f range(grid.height, grid.width);
  const Eigen::Matrix3d r = world_from_sensor.linear();
  const double origin_x = world_from_sensor.translation().x();
  for (int i = 0; i < grid.height; ++i) {
    for (int j = 0; j < grid.width; ++j) {
      const Eigen::Vector3d d = r * ray_direction(grid.azimuth_rad[static_cast<std::size_t>(j)],
                                                  grid.elevation_rad[static_cast<std::size_t>(i)]);
      range(i, j) = static_cast<float>((wall_x_m - origin_x) / d.x());
    }
  }
  return range;
}

/// Yaw (about the sensor's z axis, counter-clockwise seen from above) by `radians`.
inline Pose yaw(double radians) {
  Pose p = Pose::Identity();
  p.linear() = Eigen::AngleAxisd(radians, Eigen::Vector3d::UnitZ()).matrix();
  return p;
}

/// The grid's column pitch, radians (the default grid: 0.2 deg).
inline double column_pitch_rad(const Grid& grid) {
  return std::abs(grid.azimuth_rad.front() - grid.azimuth_rad.back()) / (grid.width - 1);
}

/// A world-fixed patch of the plane x = plane_x_m (world), pasted over `range`: every ray of
/// `grid`, seen from `world_from_sensor`, whose world direction has an azimuth in [az_lo, az_hi]
/// and an elevation in [el_lo, el_hi] (radians, world axes) gets the range to that plane. With
/// the sensor at the origin and unrotated, the patch covers columns c whose azimuth lies in the
/// interval; a yaw of k column pitches moves it by k columns.
inline void paste_plane_patch(cv::Mat1f& range, const Grid& grid, const Pose& world_from_sensor,
                              double plane_x_m, double az_lo, double az_hi, double el_lo,
                              double el_hi) {
  const Eigen::Matrix3d r = world_from_sensor.linear();
  const double origin_x = world_from_sensor.translation().x();
  for (int i = 0; i < grid.height; ++i) {
    for (int j = 0; j < grid.width; ++j) {
      const Eigen::Vector3d d = r * ray_direction(grid.azimuth_rad[static_cast<std::size_t>(j)],
                                                  grid.elevation_rad[static_cast<std::size_t>(i)]);
      const double az = std::atan2(d.y(), d.x());
      const double el = std::asin(d.z());
      if (az < az_lo || az > az_hi || el < el_lo || el > el_hi) continue;
      range(i, j) = static_cast<float>((plane_x_m - origin_x) / d.x());
    }
  }
}

/// A world-fixed rectangle y in [y_lo, y_hi], z in [z_lo, z_hi] (metres, world) of the plane
/// x = plane_x_m, pasted over `range` where the rays of `grid` seen from `world_from_sensor`
/// hit it (in front of the sensor).
inline void paste_plane_rect(cv::Mat1f& range, const Grid& grid, const Pose& world_from_sensor,
                             double plane_x_m, double y_lo, double y_hi, double z_lo, double z_hi) {
  const Eigen::Matrix3d r = world_from_sensor.linear();
  const Eigen::Vector3d o = world_from_sensor.translation();
  for (int i = 0; i < grid.height; ++i) {
    for (int j = 0; j < grid.width; ++j) {
      const Eigen::Vector3d d = r * ray_direction(grid.azimuth_rad[static_cast<std::size_t>(j)],
                                                  grid.elevation_rad[static_cast<std::size_t>(i)]);
      const double s = (plane_x_m - o.x()) / d.x();
      const Eigen::Vector3d hit = o + s * d;
      if (s <= 0.0 || hit.y() < y_lo || hit.y() > y_hi || hit.z() < z_lo || hit.z() > z_hi) {
        continue;
      }
      range(i, j) = static_cast<float>(s);
    }
  }
}

/// The azimuth interval covering columns [c0, c1) of `grid` (between the neighbouring column
/// centres, so exactly those columns' rays fall inside), and the elevation interval covering
/// rows [r0, r1).
inline std::pair<double, double> columns_az(const Grid& grid, int c0, int c1) {
  const double half = 0.5 * column_pitch_rad(grid);
  return {grid.azimuth_rad[static_cast<std::size_t>(c1 - 1)] - half,
          grid.azimuth_rad[static_cast<std::size_t>(c0)] + half};
}
inline std::pair<double, double> rows_el(const Grid& grid, int r0, int r1) {
  const double half =
      0.5 * std::abs(grid.elevation_rad.front() - grid.elevation_rad.back()) / (grid.height - 1);
  return {grid.elevation_rad[static_cast<std::size_t>(r1 - 1)] - half,
          grid.elevation_rad[static_cast<std::size_t>(r0)] + half};
}

/// Adds N(0, sigma_m^2) to every pixel.
inline void add_noise(cv::Mat1f& range, std::mt19937& rng, double sigma_m) {
  std::normal_distribution<float> noise(0.0f, static_cast<float>(sigma_m));
  for (int i = 0; i < range.rows; ++i) {
    for (int j = 0; j < range.cols; ++j) range(i, j) += noise(rng);
  }
}

/// A frame on `grid` from a range image; valid wherever the range is > 0 and finite.
inline Frame make_frame(const Grid& grid, std::uint64_t number, const cv::Mat1f& range,
                        std::optional<Pose> odometry = std::nullopt) {
  Frame f;
  f.number = number;
  f.start_time_s = number * 0.04;
  f.end_time_s = f.start_time_s + 0.04;
  f.row_elevation_rad = grid.elevation_rad;
  f.col_azimuth_rad = grid.azimuth_rad;
  f.range_m = range.clone();
  f.intensity = cv::Mat1f(range.size(), 0.5f);
  f.valid = cv::Mat1b(range.size(), std::uint8_t{0});
  for (int i = 0; i < range.rows; ++i) {
    for (int j = 0; j < range.cols; ++j) {
      const float r = range(i, j);
      if (std::isfinite(r) && r > 0.0f) f.valid(i, j) = 255;
    }
  }
  if (odometry) f.odometry = StampedPose{f.start_time_s + 0.02, *odometry};
  return f;
}

/// Mean of `values` over the non-zero pixels of `mask` (mask empty: over all pixels).
inline double mean_in(const cv::Mat1f& values, const cv::Mat1b& mask = cv::Mat1b()) {
  return cv::mean(values, mask)[0];
}

/// A mask of `size` with `rect` set.
inline cv::Mat1b rect_mask(cv::Size size, cv::Rect rect) {
  cv::Mat1b m(size, std::uint8_t{0});
  m(rect).setTo(255);
  return m;
}

inline cv::Mat1b invert(const cv::Mat1b& mask) {
  cv::Mat1b out;
  cv::bitwise_not(mask, out);
  return out;
}

/// The background model with its defaults, motion compensation on ("background-mc") or off
/// ("background").
inline std::unique_ptr<BackgroundAttention> make_background(bool motion_compensation) {
  BackgroundModelConfig c;
  c.motion_compensation = motion_compensation;
  return make_background_attention(c);
}

/// Mean saliency on an object's pixels and on every other pixel, each a frame's mean averaged
/// over the frames added.
struct SplitSaliency {
  double object_sum = 0.0;
  double rest_sum = 0.0;
  int frames = 0;

  /// Adds one frame; `object` marks the object's pixels. With `object_in_view` false only the
  /// rest is summed (the object's mean then stays 0).
  void add(const cv::Mat1f& saliency, const cv::Mat1b& object, bool object_in_view = true) {
    if (object_in_view) object_sum += mean_in(saliency, object);
    rest_sum += mean_in(saliency, invert(object));
    ++frames;
  }
  double object_mean() const { return object_sum / frames; }
  double rest_mean() const { return rest_sum / frames; }
};

}  // namespace fovea::attention::testing
