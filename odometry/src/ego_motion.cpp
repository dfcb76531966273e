#include "fovea/odometry/ego_motion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "fovea/core/errors.hpp"
#include "voxel_map.hpp"

namespace fovea::odometry {
namespace {

// Downsampling: registration takes one point per voxel of kSourceVoxelShare of the map voxel,
// the map one per kSourceNest^3 sub-voxels of those.
constexpr double kSourceVoxelShare = 0.75;
constexpr int kSourceNest = 3;
constexpr double kMapVoxelShare = kSourceVoxelShare / kSourceNest;
// The scale range: this percentile of the first frame's point ranges.
constexpr double kScalePercentile = 0.95;
// The map keeps voxels within this many scale ranges of the sensor.
constexpr double kMapRadiusScales = 2.0;
// The smallest map voxel the scale may give, m.
constexpr double kMinVoxelM = 0.01;
// A map voxel's plane must spread at least this share of the voxel (standard deviation) in
// both directions.
constexpr double kMinPlaneExtent = 0.15;
// The residual check's reference: accepted registrations before it applies, and the weight of
// each new one in the smoothed mean.
constexpr std::uint64_t kResidualWarmup = 3;
constexpr double kResidualSmoothing = 0.2;
// The first registration's other starts: steps of these many voxels along each sensor axis.
constexpr double kStartSteps[] = {2.0, 4.0, 8.0};

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// The registration's update as a pose: rotation vector (first three) and translation.
Pose exp_update(const Vector6d& dx) {
  Pose pose = Pose::Identity();
  const Eigen::Vector3d w = dx.head<3>();
  const double angle = w.norm();
  if (angle > 0.0) pose.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  pose.translation() = dx.tail<3>();
  return pose;
}

// The nearest rigid motion: composing poses (ICP updates, predictions) lets rounding take the
// rotation out of orthonormality, and consumers drop poses that fail is_valid_pose.
Pose orthonormalized(const Pose& pose) {
  Pose out = Pose::Identity();
  out.linear() = Eigen::Quaterniond(pose.linear()).normalized().toRotationMatrix();
  out.translation() = pose.translation();
  return out;
}

// KISS-ICP's model error of a pose deviation: its translation plus the largest displacement its
// rotation causes at max_range (Equation (4) of the paper).
double model_error(const Pose& deviation, double max_range_m) {
  const double angle = Eigen::AngleAxisd(deviation.rotation()).angle();
  return deviation.translation().norm() + 2.0 * max_range_m * std::sin(0.5 * angle);
}

// Per-point buffers of align, reused across calls.
struct IcpScratch {
  std::vector<double> ranges;
  std::vector<detail::Voxel> voxels;
  /// Point-to-plane: the plane of each point's voxel (zero normal: none), so that a point that
  /// stays in its voxel reads neither the map nor the bucket.
  std::vector<Eigen::Vector3d> normals, centroids;
};

// m += w j j^T on the upper triangle, in the order of Eigen's rankUpdate (so the same sums),
// inlined: for a 9-vector Eigen's call costs more than the arithmetic.
template <int N>
inline void add_outer_upper(Eigen::Matrix<double, N, N>& m, const Eigen::Matrix<double, N, 1>& j,
                            double w) {
  for (int c = 0; c < N; ++c) {
    const double a = w * j(c);
    for (int r = 0; r <= c; ++r) m(r, c) += a * j(r);
  }
}

struct IcpResult {
  Pose pose = Pose::Identity();
  Eigen::Vector3d rate = Eigen::Vector3d::Zero();  ///< the sensor's angular rate, rad/s
  int iterations = 0;
  bool converged = false;
  std::size_t inliers = 0;
  double constraint_ratio = 0.0;
  double residual_m = 0.0;  ///< mean |point-to-plane residual| of the inliers, last iteration
  /// Mean Geman-McClure cost r^2 / ((sigma / 3)^2 + r^2) over all the points, a point without
  /// a correspondence costing 1, last iteration: how well solutions from different starts fit.
  double cost = 1.0;
};

}  // namespace

const char* to_string(EgoMotionMode mode) noexcept {
  switch (mode) {
    case EgoMotionMode::off:
      return "off";
    case EgoMotionMode::automatic:
      return "auto";
    case EgoMotionMode::scan:
      return "scan";
    case EgoMotionMode::refine:
      return "refine";
  }
  return "?";
}

std::optional<EgoMotionMode> parse_ego_motion_mode(std::string_view text) noexcept {
  for (EgoMotionMode m :
       {EgoMotionMode::off, EgoMotionMode::automatic, EgoMotionMode::scan, EgoMotionMode::refine}) {
    if (text == to_string(m)) return m;
  }
  return std::nullopt;
}

const char* to_string(RegistrationStatus status) noexcept {
  switch (status) {
    case RegistrationStatus::registered:
      return "registered";
    case RegistrationStatus::first_frame:
      return "first_frame";
    case RegistrationStatus::too_few_points:
      return "too_few_points";
    case RegistrationStatus::diverged:
      return "diverged";
    case RegistrationStatus::degenerate:
      return "degenerate";
    case RegistrationStatus::inconsistent:
      return "inconsistent";
    case RegistrationStatus::reseeded:
      return "reseeded";
  }
  return "?";
}

ParamTable<EgoMotionConfig> EgoMotionConfig::params() {
  using C = EgoMotionConfig;
  static const Param<C> table[] = {
      real("voxel_range_share", &C::voxel_range_share, closed(0.001, 0.2),
           "map voxel as a share of the scale range (the first frame's 95th percentile range)"),
      integer("max_points_per_voxel", &C::max_points_per_voxel, closed(1, 1000),
              "map points kept per voxel"),
      real("min_range_m", &C::min_range_m, closed(0.0, 100.0),
           "points nearer are dropped (the mount, the vehicle), m"),
      real("max_range_m", &C::max_range_m, above(0.0, 10000.0), "points farther are dropped, m"),
      real("initial_threshold_voxels", &C::initial_threshold_voxels, above(0.0, 100.0),
           "correspondence sigma until the first registration, voxels"),
      real("min_threshold_voxels", &C::min_threshold_voxels, above(0.0, 100.0),
           "floor of the adaptive sigma (range noise, map spacing), voxels"),
      integer("max_iterations", &C::max_iterations, closed(1, 1000),
              "Gauss-Newton iterations per frame"),
      real("convergence_voxels", &C::convergence_voxels, above(0.0, 1.0),
           "stop when the update moves points at the scale range less than this, voxels"),
      integer("min_points", &C::min_points, closed(3, 1e6),
              "fewer registration points: rejected (too_few_points)"),
      real("min_inlier_share", &C::min_inlier_share, closed(0.0, 1.0),
           "fewer correspondences of the points: rejected (diverged)"),
      real("min_constraint_ratio", &C::min_constraint_ratio, closed(0.0, 1.0),
           "smallest over largest eigenvalue of the information: below, degenerate"),
      real("max_residual_growth", &C::max_residual_growth, closed(1.0, 100.0),
           "mean residual over that of recent registrations: above, inconsistent"),
      real("retry_residual_growth", &C::retry_residual_growth, closed(1.0, 100.0),
           "mean residual over the recent one above which the retries are tried too"),
      real("rate_prior", &C::rate_prior, closed(0.0, 1000.0),
           "weight holding the frame's angular rate to the last one's (0: rigid frames)"),
      integer("reseed_after_rejections", &C::reseed_after_rejections, closed(0, 1000),
              "consecutive rejections after which the map restarts from the frame (0: never)"),
  };
  return table;
}

void EgoMotionConfig::validate() const {
  const std::string p = "odometry.";
  if (!parse_ego_motion_mode(to_string(mode))) throw ConfigError(p + "mode", "unknown mode");
  validate_all(params(), *this, p);
  if (max_range_m <= min_range_m) {
    throw ConfigError(p + "max_range_m", "must be greater than odometry.min_range_m");
  }
}

struct EgoMotionEstimator::State {
  explicit State(const EgoMotionConfig& c) : map(1.0, c.max_points_per_voxel) {}
  detail::VoxelMap map;
  double scale_range_m = 0.0;  ///< set when the map starts
  double voxel_size_m = 0.0;
  Pose last_pose = Pose::Identity();
  Pose velocity = Pose::Identity();  ///< last_pose^-1 * the pose before, per frame
  Pose last_accepted = Pose::Identity();  ///< the last registered pose
  int rejections = 0;                     ///< consecutive rejected frames since it
  std::optional<Pose> last_prior;
  double model_sse = 0.0;  ///< adaptive threshold: sum of squared model errors
  std::uint64_t model_samples = 0;
  double residual_ref = 0.0;  ///< smoothed mean residual of accepted registrations
  std::uint64_t residual_samples = 0;
  // Scratch buffers reused across frames.
  std::vector<Eigen::Vector3d> kept, source, moved;
  std::vector<double> ranges;
  detail::VoxelSet seen, seen_coarse;
  std::vector<detail::Voxel> cells;  ///< the usable points' map-share voxels
  std::vector<std::uint32_t> cell_index, kept_cells;  ///< their points; the kept cells
  std::size_t kept_hint = 0, source_hint = 0;  ///< the last frame's counts, to size the sets
  std::vector<Eigen::Vector3f> frame_points;
  std::vector<float> frame_offsets;  ///< each frame point's time from the mid time, s
  std::vector<double> kept_offsets, source_offsets;  ///< kept's and source's times, s
  Eigen::Vector3d rate = Eigen::Vector3d::Zero();    ///< the last registered angular rate
  std::vector<float> cos_az, sin_az;
  IcpScratch icp;
};

EgoMotionEstimator::EgoMotionEstimator(const EgoMotionConfig& config)
    : config_((config.validate(), config)), state_(std::make_unique<State>(config_)) {}
EgoMotionEstimator::~EgoMotionEstimator() = default;
EgoMotionEstimator::EgoMotionEstimator(EgoMotionEstimator&&) noexcept = default;
EgoMotionEstimator& EgoMotionEstimator::operator=(EgoMotionEstimator&&) noexcept = default;

void EgoMotionEstimator::reset() { state_ = std::make_unique<State>(config_); }

std::size_t EgoMotionEstimator::map_points() const noexcept { return state_->map.size(); }

double EgoMotionEstimator::scale_range_m() const noexcept { return state_->scale_range_m; }

EgoMotionEstimate EgoMotionEstimator::register_frame(const Frame& frame,
                                                     const std::optional<Pose>& prior) {
  // frame_points with the ray directions tabled per row and column (one sincos each).
  std::vector<Eigen::Vector3f>& points = state_->frame_points;
  std::vector<float>& offsets = state_->frame_offsets;
  points.clear();
  offsets.clear();
  const int width = frame.width(), height = frame.height();
  const bool grid_ok = width > 0 && height > 0 &&
                       frame.col_azimuth_rad.size() == static_cast<std::size_t>(width) &&
                       frame.row_elevation_rad.size() == static_cast<std::size_t>(height) &&
                       frame.valid.rows == height && frame.valid.cols == width;
  if (grid_ok) {
    std::vector<float>& ca = state_->cos_az;
    std::vector<float>& sa = state_->sin_az;
    ca.resize(static_cast<std::size_t>(width));
    sa.resize(static_cast<std::size_t>(width));
    for (int c = 0; c < width; ++c) {
      ca[static_cast<std::size_t>(c)] =
          static_cast<float>(std::cos(frame.col_azimuth_rad[static_cast<std::size_t>(c)]));
      sa[static_cast<std::size_t>(c)] =
          static_cast<float>(std::sin(frame.col_azimuth_rad[static_cast<std::size_t>(c)]));
    }
    points.reserve(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
    offsets.reserve(points.capacity());
    // Rows are scanned top first, one line each, over the frame: row r at about
    // (r + 1/2) / height of the frame period. A frame that is one instant has no row times:
    // it is registered rigid.
    const bool timed = !frame.instant && frame.end_time_s > frame.start_time_s;
    const double period = frame.end_time_s - frame.start_time_s;
    for (int r = 0; r < height; ++r) {
      const auto offset = static_cast<float>(period * ((r + 0.5) / height - 0.5));
      const double el = frame.row_elevation_rad[static_cast<std::size_t>(r)];
      const float ce = static_cast<float>(std::cos(el)), se = static_cast<float>(std::sin(el));
      const float* range = frame.range_m.ptr<float>(r);
      const std::uint8_t* valid = frame.valid.ptr<std::uint8_t>(r);
      for (int c = 0; c < width; ++c) {
        if (!valid[c]) continue;
        const float rc = range[c] * ce;
        points.emplace_back(rc * ca[static_cast<std::size_t>(c)],
                            rc * sa[static_cast<std::size_t>(c)], range[c] * se);
        if (timed) offsets.push_back(offset);
      }
    }
  }
  return register_points(points, offsets, 0.5 * (frame.start_time_s + frame.end_time_s), prior);
}

EgoMotionEstimate EgoMotionEstimator::register_points(std::span<const Eigen::Vector3f> points,
                                                      double time_s,
                                                      const std::optional<Pose>& prior) {
  return register_points(points, {}, time_s, prior);
}

namespace {

// A frame's source points for ICP: sensor-frame points and, when the frame's rows were
// scanned at different times, each point's time from the frame's mid time (empty: all at it).
struct Source {
  std::span<const Eigen::Vector3d> points;
  std::span<const double> offsets_s;
};

// Where one ICP run starts: the mid-time pose and the sensor's angular rate (sensor frame,
// rad/s), which is also the centre of the rate's prior.
struct IcpStart {
  Pose pose = Pose::Identity();
  Eigen::Vector3d rate = Eigen::Vector3d::Zero();
};

// A point taken at `offset_s` from the mid time, in the mid-time sensor frame (first order:
// the rotation within a frame is a tenth of a degree).
inline Eigen::Vector3d deskewed(const Eigen::Vector3d& s, double offset_s,
                                const Eigen::Vector3d& rate) {
  return s + offset_s * rate.cross(s);
}

// ICP with a Geman-McClure kernel (KISS-ICP, Equations (5)-(7)): source points in the sensor
// frame, registered from `start` against the map. Point-to-plane: the residual to the plane
// of the map voxel the point falls in, gated at 3 sigma; with point times, the sensor's angular
// rate over the frame is estimated with the pose (the rolling shutter), held to `start.rate`
// by a prior of weight `config.rate_prior`. Point-to-point (KISS-ICP's): the difference to the
// nearest map point within 3 sigma, rigid. Also the constraint ratio (EgoMotionConfig) at the
// last iteration: point-to-plane information of the pose (kernel-weighted for point-to-plane),
// lever arms from the sensor divided by the mean range so that rotation and translation compare.
IcpResult align(const detail::VoxelMap& map, const Source& source, const IcpStart& start,
                double sigma, double voxel_size_m, double scale_range_m,
                const EgoMotionConfig& config, IcpScratch& scratch) {
  using Vector9d = Eigen::Matrix<double, 9, 1>;
  using Matrix9d = Eigen::Matrix<double, 9, 9>;
  const double max_distance = 3.0 * sigma;
  const double max_d2 = max_distance * max_distance;
  const double kernel = sigma / 3.0;
  const bool to_plane = config.metric == IcpMetric::point_to_plane;
  const bool with_rate = to_plane && !source.offsets_s.empty() && config.rate_prior > 0.0 &&
                         source.offsets_s.size() == source.points.size();
  const std::size_t n_points = source.points.size();
  // The largest point time, for the convergence test of the rate.
  double max_offset = 0.0;
  if (with_rate) {
    for (const double t : source.offsets_s) max_offset = std::max(max_offset, std::abs(t));
  }
  // Each point's range, and the voxel it fell in at the last iteration with that voxel's
  // plane: after the first iterations the updates are small and most points stay in theirs.
  scratch.ranges.resize(n_points);
  for (std::size_t i = 0; i < n_points; ++i) scratch.ranges[i] = source.points[i].norm();
  scratch.voxels.assign(n_points, detail::Voxel::Constant(std::numeric_limits<int>::min()));
  if (to_plane) {
    scratch.normals.resize(n_points);
    scratch.centroids.resize(n_points);
  }
  const double min_extent_m = kMinPlaneExtent * voxel_size_m;
  IcpResult result;
  result.pose = start.pose;
  result.rate = start.rate;
  // The pose block's information of the last iteration, for the constraint ratio.
  Matrix6d last_info = Matrix6d::Zero();
  double last_scale = 0.0;
  bool have_info = false;
  const auto finish = [&]() {
    result.constraint_ratio = 0.0;
    if (!have_info) return result;
    // Rotation rows and columns scaled by 1 / mean range (lever arms in units of it).
    Vector6d d;
    d << last_scale, last_scale, last_scale, 1.0, 1.0, 1.0;
    const Matrix6d scaled = d.asDiagonal() * last_info * d.asDiagonal();
    Eigen::SelfAdjointEigenSolver<Matrix6d> eig(scaled, Eigen::EigenvaluesOnly);
    const Vector6d& values = eig.eigenvalues();
    if (values(5) > 0.0) result.constraint_ratio = std::max(0.0, values(0)) / values(5);
    return result;
  };
  for (int it = 0; it < config.max_iterations; ++it) {
    // A pose gone that far has diverged (and its points' voxels would overflow).
    if (!(result.pose.translation().norm() < detail::kMaxTranslationM)) return finish();
    Matrix9d jtj = Matrix9d::Zero();
    Vector9d jtr = Vector9d::Zero();
    Matrix6d info = Matrix6d::Zero();
    double range_sum = 0.0, residual_sum = 0.0, cost_sum = 0.0;
    std::size_t inliers = 0, planar = 0;
    const Eigen::Vector3d origin = result.pose.translation();
    const Eigen::Matrix3d rotation = result.pose.linear();
    for (std::size_t i = 0; i < n_points; ++i) {
      const Eigen::Vector3d& s = source.points[i];
      const double offset = with_rate ? source.offsets_s[i] : 0.0;
      const Eigen::Vector3d p =
          result.pose * (with_rate ? deskewed(s, offset, result.rate) : s);
      // Point-to-plane: the plane of the map voxel the point falls in (one lookup, gated by
      // the residual); point-to-point: the nearest map point within 3 sigma.
      if (to_plane) {
        const detail::Voxel v = map.voxel(p);
        if (v != scratch.voxels[i]) {
          scratch.voxels[i] = v;
          const detail::Bucket* bucket = map.at(v);
          if (bucket != nullptr) {
            scratch.normals[i] = bucket->plane_normal(min_extent_m);
            scratch.centroids[i] = bucket->centroid;
          } else {
            scratch.normals[i].setZero();
          }
        }
        const Eigen::Vector3d& normal = scratch.normals[i];
        if (!(normal.squaredNorm() > 0.0)) continue;
        const Eigen::Vector3d& centroid = scratch.centroids[i];
        if (std::abs(normal.dot(p - centroid)) > max_distance) continue;
        range_sum += scratch.ranges[i];
        ++planar;
        // r = n.(p - c) to the voxel's plane (its centroid c, not the nearest noisy point, which
        // would pull the residual towards zero); an update exp(dx) moves p by w x p + t:
        // dr = (p x n).w + n.t; a rate change d moves it by R (offset d x s):
        // dr = offset (s x R^T n).d.
        const double r = normal.dot(p - centroid);
        residual_sum += std::abs(r);
        const double r2 = r * r;
        // One division for the cost and the weight.
        const double inv_denom = 1.0 / (kernel * kernel + r2);
        cost_sum += r2 * inv_denom;
        Vector9d j;
        j.head<3>() = p.cross(normal);
        j.segment<3>(3) = normal;
        j.tail<3>() = with_rate ? (offset * s.cross(rotation.transpose() * normal)).eval()
                                : Eigen::Vector3d::Zero();
        // Geman-McClure: rho(r) = r^2 / (k^2 + r^2), weight k^2 / (k^2 + r^2)^2.
        const double w = kernel * kernel * (inv_denom * inv_denom);
        add_outer_upper(jtj, j, w);
        jtr.noalias() += (w * r) * j;
      } else {
        const detail::Neighbour n = map.nearest(p, max_d2);
        if (n.voxel == nullptr) continue;
        const Eigen::Vector3d& normal = n.voxel->plane_normal(min_extent_m);
        const bool has_normal = normal.squaredNorm() > 0.0;
        if (has_normal) {
          range_sum += scratch.ranges[i];
          ++planar;
          Vector6d a;
          a.head<3>() = (p - origin).cross(normal);
          a.tail<3>() = normal;
          info.selfadjointView<Eigen::Upper>().rankUpdate(a);
        }
        const Eigen::Vector3d r = p - n.point;
        residual_sum += r.norm();
        cost_sum += r.squaredNorm() / (kernel * kernel + r.squaredNorm());
        // J = [-[p]x  I] for an update exp(dx) applied on the left (rotation first).
        Eigen::Matrix<double, 3, 6> j;
        j.block<3, 3>(0, 0) << 0.0, p.z(), -p.y(), -p.z(), 0.0, p.x(), p.y(), -p.x(), 0.0;
        j.block<3, 3>(0, 3).setIdentity();
        const double denom = kernel + r.squaredNorm();
        const double w = kernel * kernel / (denom * denom);
        jtj.topLeftCorner<6, 6>().selfadjointView<Eigen::Upper>().rankUpdate(j.transpose(), w);
        jtr.head<6>().noalias() += j.transpose() * w * r;
      }
      ++inliers;
    }
    result.inliers = inliers;
    result.iterations = it + 1;
    result.residual_m = inliers > 0 ? residual_sum / static_cast<double>(inliers) : 0.0;
    result.cost = n_points == 0 ? 1.0
                                : (cost_sum + static_cast<double>(n_points - inliers)) /
                                      static_cast<double>(n_points);
    if (inliers < 6) return finish();
    jtj.triangularView<Eigen::StrictlyLower>() = jtj.transpose();
    if (to_plane) {
      // The same information about the sensor: j_sensor = [I -[o]x; 0 I] j (the point-to-plane
      // Jacobian with lever arms p - o), here weighted by the kernel.
      Matrix6d a = Matrix6d::Identity();
      a.block<3, 3>(0, 3) << 0.0, origin.z(), -origin.y(), -origin.z(), 0.0, origin.x(),
          origin.y(), -origin.x(), 0.0;
      info = a * jtj.topLeftCorner<6, 6>() * a.transpose();
    } else {
      info.triangularView<Eigen::StrictlyLower>() = info.transpose();
    }
    have_info = planar >= 6;
    if (have_info) {
      last_info = info;
      last_scale = static_cast<double>(planar) / range_sum;
    }
    Vector9d dx = Vector9d::Zero();
    if (with_rate) {
      // The rate's prior: rate_prior points' worth of the kernel's weight per (rad/s)^2 of
      // rate change, times the largest point time squared and the scale range squared
      // (the displacement a rate change causes at the frame's ends and the scale range).
      const double lever = max_offset * scale_range_m;
      const double lambda = config.rate_prior * static_cast<double>(n_points) * lever * lever /
                            (kernel * kernel);
      jtj.bottomRightCorner<3, 3>().diagonal().array() += lambda;
      jtr.tail<3>() += lambda * (result.rate - start.rate);
      dx = jtj.ldlt().solve(-jtr);
    } else {
      dx.head<6>() = jtj.topLeftCorner<6, 6>().ldlt().solve(-jtr.head<6>());
    }
    if (!dx.allFinite()) return finish();
    result.pose = exp_update(dx.head<6>()) * result.pose;
    result.rate += dx.tail<3>();
    if (dx.segment<3>(3).norm() +
            (dx.head<3>().norm() + dx.tail<3>().norm() * max_offset) * scale_range_m <
        config.convergence_voxels * voxel_size_m) {
      result.converged = true;
      return finish();
    }
  }
  return finish();
}

}  // namespace

EgoMotionEstimate EgoMotionEstimator::register_points(std::span<const Eigen::Vector3f> points,
                                                      std::span<const float> offsets_s,
                                                      double time_s,
                                                      const std::optional<Pose>& prior) {
  State& s = *state_;
  // Point times only when there is one per point.
  const bool timed = !offsets_s.empty() && offsets_s.size() == points.size();
  const EgoMotionConfig& c = config_;
  ++stats_.frames;
  EgoMotionEstimate estimate;
  RegistrationQuality& q = estimate.quality;
  q.input_points = points.size();

  std::optional<Pose> good_prior;
  if (prior) {
    if (is_valid_pose(*prior)) {
      good_prior = prior;
    } else {
      ++stats_.invalid_priors;
    }
  }

  // The valid points: finite and within [min_range_m, max_range_m].
  const double min2 = c.min_range_m * c.min_range_m, max2 = c.max_range_m * c.max_range_m;
  const auto usable = [&](const Eigen::Vector3d& p) {
    const double r2 = p.squaredNorm();
    return p.allFinite() && r2 >= min2 && r2 <= max2;
  };
  if (s.map.empty()) {
    // The scale: a high percentile of the ranges (the farthest few are often stray returns).
    std::vector<double>& r = s.ranges;
    r.clear();
    for (const Eigen::Vector3f& pf : points) {
      const Eigen::Vector3d p = pf.cast<double>();
      if (usable(p)) r.push_back(p.norm());
    }
    if (r.size() >= static_cast<std::size_t>(c.min_points)) {
      const auto nth = r.begin() + static_cast<std::ptrdiff_t>(kScalePercentile * (r.size() - 1));
      std::nth_element(r.begin(), nth, r.end());
      s.scale_range_m = *nth;
      s.voxel_size_m = std::max(kMinVoxelM, c.voxel_range_share * s.scale_range_m);
      s.map.clear(s.voxel_size_m);
    }
  }
  const double voxel = s.voxel_size_m > 0.0 ? s.voxel_size_m : kMinVoxelM;
  q.voxel_size_m = s.voxel_size_m;
  // One pass: the map takes the first point of each voxel of kMapVoxelShare of its voxel
  // (KISS-ICP: a half; denser here, so that each voxel has points enough for its plane), and
  // registration the first of each voxel of kSourceVoxelShare, kSourceNest of the map's a side
  // (so that one table lookup per point serves both).
  std::vector<Eigen::Vector3d>& kept = s.kept;
  std::vector<Eigen::Vector3d>& source = s.source;
  std::vector<double>& kept_offsets = s.kept_offsets;
  std::vector<double>& source_offsets = s.source_offsets;
  kept.clear();
  source.clear();
  kept_offsets.clear();
  source_offsets.clear();
  // Sized from the last frame's counts, with room for a frame a half larger.
  s.seen.clear(s.kept_hint > 0 ? s.kept_hint + s.kept_hint / 2 : points.size() / 2);
  s.seen_coarse.clear(s.source_hint > 0 ? s.source_hint + s.source_hint / 2 : points.size() / 8);
  const double inv = 1.0 / (kMapVoxelShare * voxel);
  const auto nest = [](int v) {
    return v >= 0 ? v / kSourceNest : -((kSourceNest - 1 - v) / kSourceNest);
  };
  // In single precision until a point is kept (most are not): a non-finite coordinate makes
  // the squared range NaN or infinite, which the range test drops. Three passes, each
  // compacting its output without a branch on the data (which points are usable, and which
  // voxels new, follows no pattern the branch predictor learns): the usable points' voxels,
  // the first point of each map voxel, the first of each registration voxel.
  const auto min2f = static_cast<float>(min2), max2f = static_cast<float>(max2);
  const auto invf = static_cast<float>(inv);
  const auto floor_f = [](float x) {
    const int i = static_cast<int>(x);
    return i - static_cast<int>(x < static_cast<float>(i));
  };
  std::vector<detail::Voxel>& cells = s.cells;
  std::vector<std::uint32_t>& cell_index = s.cell_index;
  cells.resize(points.size());
  cell_index.resize(points.size());
  std::size_t usable_points = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f& pf = points[i];
    const float r2 = pf.squaredNorm();
    const bool ok = r2 >= min2f && r2 <= max2f;
    // A dropped point's voxel is computed from 0 (its coordinates may be out of int's range).
    const float x = ok ? pf.x() : 0.0f, y = ok ? pf.y() : 0.0f, z = ok ? pf.z() : 0.0f;
    cells[usable_points] = detail::Voxel(floor_f(x * invf), floor_f(y * invf), floor_f(z * invf));
    cell_index[usable_points] = static_cast<std::uint32_t>(i);
    usable_points += ok ? 1 : 0;
  }
  std::vector<std::uint32_t>& kept_cells = s.kept_cells;
  kept_cells.resize(usable_points);
  std::size_t n_kept = 0;
  for (std::size_t j = 0; j < usable_points; ++j) {
    kept_cells[n_kept] = static_cast<std::uint32_t>(j);
    n_kept += s.seen.insert_bit(cells[j]);
  }
  kept.resize(n_kept);
  kept_offsets.resize(n_kept);
  source.resize(n_kept);
  source_offsets.resize(n_kept);
  std::size_t n_source = 0;
  for (std::size_t k = 0; k < n_kept; ++k) {
    const std::size_t j = kept_cells[k];
    const std::size_t i = cell_index[j];
    const detail::Voxel& v = cells[j];
    const Eigen::Vector3d p = points[i].cast<double>();
    const double offset = timed ? static_cast<double>(offsets_s[i]) : 0.0;
    kept[k] = p;
    kept_offsets[k] = offset;
    source[n_source] = p;
    source_offsets[n_source] = offset;
    n_source += s.seen_coarse.insert_bit(detail::Voxel(nest(v.x()), nest(v.y()), nest(v.z())));
  }
  source.resize(n_source);
  source_offsets.resize(n_source);
  q.rejected_points = points.size() - usable_points;
  s.kept_hint = kept.size();
  s.source_hint = source.size();
  q.points = source.size();

  // The prediction: the prior's delta when there are two priors, else constant velocity.
  Pose prediction = s.last_pose * s.velocity;
  const bool from_prior = good_prior && s.last_prior;
  if (from_prior) prediction = s.last_pose * (s.last_prior->inverse() * *good_prior);
  prediction = orthonormalized(prediction);

  const auto reject = [&](RegistrationStatus status, std::uint64_t& counter) {
    ++counter;
    estimate.status = status;
    // The motion model coasts on the prediction; the map is left as it was.
    if (!s.map.empty()) {
      s.last_pose = prediction;
      ++s.rejections;
    }
    s.last_prior = good_prior;
    return estimate;
  };
  if (source.size() < static_cast<std::size_t>(c.min_points)) {
    return reject(RegistrationStatus::too_few_points, stats_.too_few_points);
  }

  // The track continues from `pose`: it is the last and the last registered pose, and the
  // frame's points enter the map there.
  // With the angular rate over the frame, each point enters where it was at the mid time.
  const auto settle = [&](const Pose& pose, const Eigen::Vector3d& rate) {
    s.last_pose = pose;
    s.last_accepted = pose;
    s.rejections = 0;
    s.last_prior = good_prior;
    s.rate = rate;
    s.moved.resize(kept.size());
    for (std::size_t i = 0; i < kept.size(); ++i)
      s.moved[i] = pose * deskewed(kept[i], kept_offsets[i], rate);
    s.map.add(s.moved);
    s.map.remove_far(pose.translation(), kMapRadiusScales * s.scale_range_m);
  };
  const auto accept = [&](const Pose& solution, const Eigen::Vector3d& rate,
                          RegistrationStatus status) {
    const Pose pose = orthonormalized(solution);
    ++stats_.registered;
    estimate.status = status;
    estimate.pose = StampedPose{time_s, pose};
    // The velocity per frame since the last registered pose (over the frames rejected since).
    const Pose step = s.last_accepted.inverse() * pose;
    if (s.rejections == 0) {
      s.velocity = step;
    } else {
      const double frames = static_cast<double>(s.rejections + 1);
      const Eigen::AngleAxisd rotation(step.rotation());
      s.velocity = exp_update((Vector6d() << rotation.angle() / frames * rotation.axis(),
                               step.translation() / frames)
                                  .finished());
    }
    settle(pose, rate);
    return estimate;
  };
  if (s.map.empty()) {
    s.last_pose = good_prior.value_or(Pose::Identity());
    s.last_accepted = s.last_pose;
    return accept(s.last_pose, Eigen::Vector3d::Zero(), RegistrationStatus::first_frame);
  }

  // The adaptive threshold (KISS-ICP Section III-C): sigma from past prediction errors.
  // fovea's departure: every registration teaches it (KISS-ICP skips motions below a
  // minimum, outdoor-sized), and it never falls below min_threshold_voxels.
  const double sigma =
      s.model_samples == 0
          ? c.initial_threshold_voxels * voxel
          : std::max(c.min_threshold_voxels * voxel,
                     std::sqrt(s.model_sse / static_cast<double>(s.model_samples)));
  q.threshold_m = sigma;
  q.reference_residual_m = s.residual_samples > 0 ? s.residual_ref : 0.0;
  // The checks of one ICP solution: the status it earns (registered when it passes).
  const auto judge = [&](const IcpResult& icp) {
    // A geometry that leaves a direction free is the cause whether or not ICP settled.
    if (icp.constraint_ratio < c.min_constraint_ratio) return RegistrationStatus::degenerate;
    if (!icp.converged || static_cast<double>(icp.inliers) <
                              c.min_inlier_share * static_cast<double>(source.size())) {
      return RegistrationStatus::diverged;
    }
    // A solution that fits the map worse than registrations usually do has slid along a weakly
    // constrained direction (or matched the wrong surfaces): its points would corrupt the map.
    if (s.residual_samples >= kResidualWarmup &&
        icp.residual_m > c.max_residual_growth * s.residual_ref) {
      return RegistrationStatus::inconsistent;
    }
    return RegistrationStatus::registered;
  };
  const auto report = [&](const IcpResult& icp) {
    q.iterations = icp.iterations;
    q.converged = icp.converged;
    q.inliers = icp.inliers;
    q.constraint_ratio = icp.constraint_ratio;
    q.residual_m = icp.residual_m;
  };
  // The first registration knows nothing of the motion (the prediction stands still), and a
  // step of several voxels puts the points of surfaces across the motion in voxels other than
  // their own, which leaves the direction of travel unconstrained: ICP is started also from
  // steps of kStartSteps voxels along each sensor axis, and the best-fitting solution (the
  // lowest robust cost over all the points) is where registration starts.
  const bool uninformed = s.model_samples == 0 && !from_prior;
  const Source src{source, timed ? std::span<const double>(source_offsets)
                                 : std::span<const double>()};
  // The rate starts from (and is held to) the last registered one.
  const auto from = [&](const Pose& pose) { return IcpStart{pose, s.rate}; };
  IcpStart icp_start = from(prediction);
  if (uninformed) {
    IcpResult best = align(s.map, src, from(prediction), sigma, voxel, s.scale_range_m, c, s.icp);
    for (const double step : kStartSteps) {
      for (int axis = 0; axis < 6; ++axis) {
        Pose hypothesis = prediction;
        hypothesis.translation() +=
            prediction.linear() * ((axis < 3 ? 1.0 : -1.0) * step * voxel *
                                   Eigen::Vector3d::Unit(axis % 3));
        const IcpResult trial =
            align(s.map, src, from(hypothesis), sigma, voxel, s.scale_range_m, c, s.icp);
        if (trial.converged && trial.cost < best.cost) best = trial;
      }
    }
    icp_start = from(best.pose);
  }
  IcpResult icp = align(s.map, src, icp_start, sigma, voxel, s.scale_range_m, c, s.icp);
  RegistrationStatus status = judge(icp);
  report(icp);
  bool recovered = false;
  const bool suspect = s.residual_samples >= kResidualWarmup &&
                       icp.residual_m > c.retry_residual_growth * s.residual_ref;
  if (status == RegistrationStatus::diverged || status == RegistrationStatus::inconsistent ||
      (status == RegistrationStatus::registered && suspect)) {
    // Keeping the track when the solution starts to slide, or finding it again: the
    // constant-velocity prediction extrapolates the last step's rotation (a bump of the floor,
    // a slid solution). Retry from the prediction without that rotation and, after a rejection
    // only and when no odometry says how far the sensor went, from the last registered pose
    // standing still (a lower-residual standstill on a street that constrains the driving
    // direction weakly must not win over a good frame), each first with a wider threshold (to
    // reach the basin) then the usual one (so that the checks compare); the best-fitting
    // solution that passes is taken.
    Pose level = prediction;
    level.linear() = s.last_accepted.linear();
    const bool lost = status != RegistrationStatus::registered;
    const Pose starts[] = {level, s.last_accepted};
    for (int i = 0; i < (lost && !from_prior ? 2 : 1); ++i) {
      const Pose& start = starts[i];
      const IcpResult wide =
          align(s.map, src, from(start), 2.0 * sigma, voxel, s.scale_range_m, c, s.icp);
      const IcpResult retry = align(s.map, src, IcpStart{wide.pose, wide.rate}, sigma, voxel,
                                    s.scale_range_m, c, s.icp);
      if (judge(retry) != RegistrationStatus::registered) continue;
      // The level start differs from the prediction in rotation only: a solution whose
      // correction to the prediction is beyond the correspondence gate (3 sigma) slid along
      // the scene rather than levelled the tilt.
      if (i == 0 && model_error(prediction.inverse() * retry.pose, s.scale_range_m) > 3.0 * sigma)
        continue;
      if (status != RegistrationStatus::registered || retry.residual_m < icp.residual_m) {
        icp = retry;
        status = RegistrationStatus::registered;
        recovered = true;
      }
    }
    if (recovered) {
      report(icp);
      ++stats_.recovered;
    }
  }
  if (status != RegistrationStatus::registered) {
    std::uint64_t& counter = status == RegistrationStatus::degenerate ? stats_.degenerate
                             : status == RegistrationStatus::diverged ? stats_.diverged
                                                                      : stats_.inconsistent;
    if (c.reseed_after_rejections == 0 || s.rejections + 1 < c.reseed_after_rejections) {
      return reject(status, counter);
    }
    // Lost: the map restarts from this frame where the motion model puts it (the loop reads
    // only the motion between consecutive frames, so the world may move), and the residual
    // check learns again. The frame itself gets no pose.
    ++counter;
    ++stats_.reseeds;
    estimate.status = RegistrationStatus::reseeded;
    s.map.clear(s.voxel_size_m);
    s.residual_ref = 0.0;
    s.residual_samples = 0;
    settle(prediction, s.rate);
    return estimate;
  }
  s.residual_ref = s.residual_samples == 0 ? icp.residual_m
                                           : (1.0 - kResidualSmoothing) * s.residual_ref +
                                                 kResidualSmoothing * icp.residual_m;
  ++s.residual_samples;
  // A recovered frame's prediction was wrong by construction: it does not teach the threshold.
  if (!recovered) {
    const double error = model_error(prediction.inverse() * icp.pose, s.scale_range_m);
    s.model_sse += error * error;
    ++s.model_samples;
  }
  return accept(icp.pose, icp.rate, RegistrationStatus::registered);
}

std::optional<EgoMotionEstimate> apply_ego_motion(const EgoMotionConfig& config,
                                                  EgoMotionEstimator& estimator, Frame& frame) {
  switch (config.mode) {
    case EgoMotionMode::off:
      return std::nullopt;
    case EgoMotionMode::automatic:
      if (frame.odometry) return std::nullopt;
      break;
    case EgoMotionMode::scan:
    case EgoMotionMode::refine:
      break;
  }
  std::optional<Pose> prior;
  if (config.mode == EgoMotionMode::refine && frame.odometry)
    prior = frame.odometry->world_from_sensor;
  EgoMotionEstimate estimate = estimator.register_frame(frame, prior);
  if (estimate.pose) {
    frame.odometry = estimate.pose;
  } else if (config.mode == EgoMotionMode::scan) {
    frame.odometry.reset();
  }
  return estimate;
}

}  // namespace fovea::odometry
