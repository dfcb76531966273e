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

struct IcpResult {
  Pose pose = Pose::Identity();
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
  std::size_t kept_hint = 0, source_hint = 0;  ///< the last frame's counts, to size the sets
  std::vector<Eigen::Vector3f> frame_points;
  std::vector<float> cos_az, sin_az;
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
  points.clear();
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
    for (int r = 0; r < height; ++r) {
      const double el = frame.row_elevation_rad[static_cast<std::size_t>(r)];
      const float ce = static_cast<float>(std::cos(el)), se = static_cast<float>(std::sin(el));
      const float* range = frame.range_m.ptr<float>(r);
      const std::uint8_t* valid = frame.valid.ptr<std::uint8_t>(r);
      for (int c = 0; c < width; ++c) {
        if (!valid[c]) continue;
        const float rc = range[c] * ce;
        points.emplace_back(rc * ca[static_cast<std::size_t>(c)],
                            rc * sa[static_cast<std::size_t>(c)], range[c] * se);
      }
    }
  }
  return register_points(points, 0.5 * (frame.start_time_s + frame.end_time_s), prior);
}

namespace {

// ICP with a Geman-McClure kernel (KISS-ICP, Equations (5)-(7)): source points in the sensor
// frame, registered from `initial` against the map. Point-to-plane: the residual to the plane
// of the map voxel the point falls in, gated at 3 sigma; point-to-point (KISS-ICP's): the
// difference to the nearest map point within 3 sigma. Also the constraint ratio
// (EgoMotionConfig) at the last iteration: point-to-plane information (kernel-weighted for
// point-to-plane), lever arms from the sensor divided by the mean range so that rotation and
// translation compare.
IcpResult align(const detail::VoxelMap& map, std::span<const Eigen::Vector3d> source,
                const Pose& initial, double sigma, double voxel_size_m,
                double scale_range_m, const EgoMotionConfig& config) {
  const double max_distance = 3.0 * sigma;
  const double max_d2 = max_distance * max_distance;
  const double kernel = sigma / 3.0;
  const bool to_plane = config.metric == IcpMetric::point_to_plane;
  IcpResult result;
  result.pose = initial;
  for (int it = 0; it < config.max_iterations; ++it) {
    // A pose gone that far has diverged (and its points' voxels would overflow).
    if (!(result.pose.translation().norm() < detail::kMaxTranslationM)) return result;
    Matrix6d jtj = Matrix6d::Zero();
    Vector6d jtr = Vector6d::Zero();
    Matrix6d info = Matrix6d::Zero();
    double range_sum = 0.0, residual_sum = 0.0, cost_sum = 0.0;
    std::size_t inliers = 0, planar = 0;
    const Eigen::Vector3d origin = result.pose.translation();
    for (const Eigen::Vector3d& s : source) {
      const Eigen::Vector3d p = result.pose * s;
      // Point-to-plane: the plane of the map voxel the point falls in (one lookup, gated by
      // the residual); point-to-point: the nearest map point within 3 sigma.
      detail::Neighbour n;
      if (to_plane) {
        n.voxel = map.at(p);
      } else {
        n = map.nearest(p, max_d2);
      }
      if (n.voxel == nullptr) continue;
      const Eigen::Vector3d& normal = n.voxel->plane_normal(kMinPlaneExtent * voxel_size_m);
      const bool has_normal = normal.squaredNorm() > 0.0;
      if (to_plane && has_normal && std::abs(normal.dot(p - n.voxel->centroid)) > max_distance) {
        continue;
      }
      if (has_normal) {
        range_sum += s.norm();
        ++planar;
      }
      if (to_plane) {
        if (!has_normal) continue;
        // r = n.(p - c) to the voxel's plane (its centroid c, not the nearest noisy point, which
        // would pull the residual towards zero); an update exp(dx) moves p by w x p + t:
        // dr = (p x n).w + n.t.
        const double r = normal.dot(p - n.voxel->centroid);
        residual_sum += std::abs(r);
        cost_sum += r * r / (kernel * kernel + r * r);
        Vector6d j;
        j.head<3>() = p.cross(normal);
        j.tail<3>() = normal;
        const double denom = kernel + r * r;
        const double w = kernel * kernel / (denom * denom);
        const Vector6d wj = w * j;
        jtj.noalias() += wj * j.transpose();
        jtr.noalias() += r * wj;
      } else {
        if (has_normal) {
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
        jtj.selfadjointView<Eigen::Upper>().rankUpdate(j.transpose(), w);
        jtr.noalias() += j.transpose() * w * r;
      }
      ++inliers;
    }
    result.inliers = inliers;
    result.iterations = it + 1;
    result.residual_m = inliers > 0 ? residual_sum / static_cast<double>(inliers) : 0.0;
    result.cost = source.empty() ? 1.0
                                 : (cost_sum + static_cast<double>(source.size() - inliers)) /
                                       static_cast<double>(source.size());
    if (inliers < 6) return result;
    // Point-to-plane accumulates the whole matrix, point-to-point its upper triangle.
    if (!to_plane) jtj.triangularView<Eigen::StrictlyLower>() = jtj.transpose();
    if (to_plane) {
      // The same information about the sensor: j_sensor = [I -[o]x; 0 I] j (the point-to-plane
      // Jacobian with lever arms p - o), here weighted by the kernel.
      Matrix6d a = Matrix6d::Identity();
      a.block<3, 3>(0, 3) << 0.0, origin.z(), -origin.y(), -origin.z(), 0.0, origin.x(),
          origin.y(), -origin.x(), 0.0;
      info = a * jtj * a.transpose();
    } else {
      info.triangularView<Eigen::StrictlyLower>() = info.transpose();
    }
    result.constraint_ratio = 0.0;
    if (planar >= 6) {
      // Rotation rows and columns scaled by 1 / mean range (lever arms in units of it).
      const double scale = static_cast<double>(planar) / range_sum;
      Vector6d d;
      d << scale, scale, scale, 1.0, 1.0, 1.0;
      const Matrix6d scaled = d.asDiagonal() * info * d.asDiagonal();
      Eigen::SelfAdjointEigenSolver<Matrix6d> eig(scaled, Eigen::EigenvaluesOnly);
      const Vector6d& values = eig.eigenvalues();
      if (values(5) > 0.0) result.constraint_ratio = std::max(0.0, values(0)) / values(5);
    }
    const Vector6d dx = jtj.ldlt().solve(-jtr);
    if (!dx.allFinite()) return result;
    result.pose = exp_update(dx) * result.pose;
    if (dx.tail<3>().norm() + dx.head<3>().norm() * scale_range_m <
        config.convergence_voxels * voxel_size_m) {
      result.converged = true;
      return result;
    }
  }
  return result;
}

}  // namespace

EgoMotionEstimate EgoMotionEstimator::register_points(std::span<const Eigen::Vector3f> points,
                                                      double time_s,
                                                      const std::optional<Pose>& prior) {
  State& s = *state_;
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
  kept.clear();
  source.clear();
  // Sized from the last frame's counts, with room for a frame a half larger.
  s.seen.clear(s.kept_hint > 0 ? s.kept_hint + s.kept_hint / 2 : points.size() / 2);
  s.seen_coarse.clear(s.source_hint > 0 ? s.source_hint + s.source_hint / 2 : points.size() / 8);
  const double inv = 1.0 / (kMapVoxelShare * voxel);
  const auto nest = [](int v) {
    return v >= 0 ? v / kSourceNest : -((kSourceNest - 1 - v) / kSourceNest);
  };
  std::size_t usable_points = 0;
  // Neighbouring cells of a row mostly share a voxel: those skip the tables.
  detail::Voxel last(std::numeric_limits<int>::min(), 0, 0);
  for (const Eigen::Vector3f& pf : points) {
    const Eigen::Vector3d p = pf.cast<double>();
    if (!usable(p)) continue;
    ++usable_points;
    const detail::Voxel v = detail::voxel_of(p, inv);
    if (v == last) continue;
    last = v;
    if (!s.seen.insert(v)) continue;
    kept.push_back(p);
    if (s.seen_coarse.insert(detail::Voxel(nest(v.x()), nest(v.y()), nest(v.z())))) {
      source.push_back(p);
    }
  }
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
  const auto settle = [&](const Pose& pose) {
    s.last_pose = pose;
    s.last_accepted = pose;
    s.rejections = 0;
    s.last_prior = good_prior;
    s.moved.resize(kept.size());
    for (std::size_t i = 0; i < kept.size(); ++i) s.moved[i] = pose * kept[i];
    s.map.add(s.moved);
    s.map.remove_far(pose.translation(), kMapRadiusScales * s.scale_range_m);
  };
  const auto accept = [&](const Pose& solution, RegistrationStatus status) {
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
    settle(pose);
    return estimate;
  };
  if (s.map.empty()) {
    s.last_pose = good_prior.value_or(Pose::Identity());
    s.last_accepted = s.last_pose;
    return accept(s.last_pose, RegistrationStatus::first_frame);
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
  Pose icp_start = prediction;
  if (uninformed) {
    IcpResult best = align(s.map, source, prediction, sigma, voxel, s.scale_range_m, c);
    for (const double step : kStartSteps) {
      for (int axis = 0; axis < 6; ++axis) {
        Pose hypothesis = prediction;
        hypothesis.translation() +=
            prediction.linear() * ((axis < 3 ? 1.0 : -1.0) * step * voxel *
                                   Eigen::Vector3d::Unit(axis % 3));
        const IcpResult trial = align(s.map, source, hypothesis, sigma, voxel,
                                      s.scale_range_m, c);
        if (trial.converged && trial.cost < best.cost) best = trial;
      }
    }
    icp_start = best.pose;
  }
  IcpResult icp = align(s.map, source, icp_start, sigma, voxel, s.scale_range_m, c);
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
          align(s.map, source, start, 2.0 * sigma, voxel, s.scale_range_m, c);
      const IcpResult retry = align(s.map, source, wide.pose, sigma, voxel, s.scale_range_m, c);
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
    settle(prediction);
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
  return accept(icp.pose, RegistrationStatus::registered);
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
