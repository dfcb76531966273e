#pragma once
// Ego-motion from the scans, after KISS-ICP (Vizzo et al., RA-L 2023): each frame's points,
// voxel-downsampled, are registered to a local map of the recent past (a voxel hash in world
// coordinates) by point-to-plane ICP (or KISS-ICP's point-to-point) with a Geman-McClure kernel,
// estimating with the pose the sensor's angular rate over the frame (the rolling shutter),
// from a constant-velocity prediction (or the odometry's delta in refine mode; the first, with
// nothing known, from several starts) and a threshold that adapts to how wrong the predictions
// have been. docs/ego-motion.md has the method and its measured accuracy and cost.
//
// Frames: poses are world_from_sensor (core/geometry.hpp), world being the first registered
// frame's sensor frame (scan mode) or the odometry's world (refine mode). Units: metres.
// Pure: no threads, files or globals. One estimator per sensor; not thread-safe.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string_view>

#include <Eigen/Core>

#include "fovea/core/frame.hpp"
#include "fovea/core/param_table.hpp"
#include "fovea/core/geometry.hpp"

namespace fovea::odometry {

/// Where a frame's odometry comes from.
///  off: the source's odometry, untouched.
///  automatic: the scan estimate on frames that carry no odometry, otherwise the source's.
///  scan: the scan estimate always; the source's odometry is ignored.
///  refine: the scan estimate with the source's odometry delta as the prediction (scan alone
///    on frames without it).
enum class EgoMotionMode : std::uint8_t { off = 0, automatic = 1, scan = 2, refine = 3 };
const char* to_string(EgoMotionMode mode) noexcept;
/// "off", "auto", "scan" or "refine"; nullopt for anything else.
std::optional<EgoMotionMode> parse_ego_motion_mode(std::string_view text) noexcept;

/// The ICP residual: along the map's local plane normal (each map voxel's best-fit plane), or
/// the whole point difference (KISS-ICP's choice).
enum class IcpMetric : std::uint8_t { point_to_plane = 0, point_to_point = 1 };

/// The registration's scale comes from the data: the map voxel is `voxel_range_share` of the
/// scale range (the 95th percentile of the first frame's point ranges, fixed until reset()),
/// and the correspondence thresholds are in voxels, so one configuration serves a room seen
/// to 10 m and a street seen to 80 m. validate() throws ConfigError naming "odometry.<field>";
/// params() is the table of the numbers, their ranges and meanings.
struct EgoMotionConfig {
  EgoMotionMode mode = EgoMotionMode::off;
  IcpMetric metric = IcpMetric::point_to_plane;
  double voxel_range_share = 0.025;
  int max_points_per_voxel = 20;
  double min_range_m = 0.2;
  double max_range_m = 200.0;
  double initial_threshold_voxels = 2.5;
  double min_threshold_voxels = 0.25;
  int max_iterations = 50;
  double convergence_voxels = 0.02;
  int min_points = 100;
  double min_inlier_share = 0.1;
  /// Smallest over largest eigenvalue of the point-to-plane information at the solution
  /// (rotation scaled by the mean range): below, the geometry does not pin all six degrees of
  /// freedom (a single plane, a corridor) and the frame is rejected as degenerate.
  double min_constraint_ratio = 1e-3;
  /// A registration whose mean point-to-plane residual exceeds this times that of the recent
  /// accepted ones is rejected as inconsistent (it slid along a weakly constrained direction).
  double max_residual_growth = 1.5;
  /// A registration whose mean residual exceeds this times the recent one (but passes) is
  /// retried from the other starts too, as a rejected one always is, and the best fit taken.
  double retry_residual_growth = 1.2;
  /// The rolling shutter: with point times (register_frame's rows), the sensor's angular rate
  /// over the frame is estimated with the pose, held to the last frame's by a prior of this
  /// weight (a share of the most the points can tell of it); 0: every frame is rigid (as a
  /// frame that is one instant, Frame::instant, always is).
  double rate_prior = 0.001;
  /// After this many consecutive rejected frames the map restarts from the current frame
  /// (which still gets no pose); 0: never.
  int reseed_after_rejections = 3;

  static ParamTable<EgoMotionConfig> params();
  void validate() const;
};

enum class RegistrationStatus : std::uint8_t {
  registered = 0,      ///< pose estimated, frame added to the map
  first_frame = 1,     ///< the map was empty: pose = the prior (or identity), map started
  too_few_points = 2,  ///< fewer than min_points after filtering and downsampling
  diverged = 3,        ///< not converged, or too few correspondences
  degenerate = 4,      ///< converged, but the geometry leaves a direction unconstrained
  inconsistent = 5,    ///< converged, but fits the map worse than recent registrations
  reseeded = 6,        ///< rejected again: the map restarted from this frame (no pose)
};
const char* to_string(RegistrationStatus status) noexcept;

/// How one frame's registration went.
struct RegistrationQuality {
  std::size_t input_points = 0;     ///< points given
  std::size_t rejected_points = 0;  ///< non-finite or outside [min_range_m, max_range_m]
  std::size_t points = 0;           ///< points registered (after downsampling)
  std::size_t inliers = 0;          ///< points with a map correspondence at the last iteration
  int iterations = 0;
  bool converged = false;
  double threshold_m = 0.0;       ///< the adaptive correspondence sigma used
  double voxel_size_m = 0.0;      ///< the map voxel (from the scale range)
  double constraint_ratio = 0.0;  ///< see EgoMotionConfig::min_constraint_ratio
  double residual_m = 0.0;            ///< mean |residual| of the inliers at the solution
  double reference_residual_m = 0.0;  ///< that of recent accepted registrations (0: none yet)
};

struct EgoMotionEstimate {
  RegistrationStatus status = RegistrationStatus::too_few_points;
  /// Set when status is registered or first_frame; nullopt when the frame was rejected (the
  /// map is then left as it was).
  std::optional<StampedPose> pose;
  RegistrationQuality quality;
  bool ok() const noexcept { return pose.has_value(); }
};

/// Counters since construction or reset().
struct EgoMotionStats {
  std::uint64_t frames = 0;
  std::uint64_t registered = 0;
  std::uint64_t too_few_points = 0;
  std::uint64_t diverged = 0;
  std::uint64_t degenerate = 0;
  std::uint64_t inconsistent = 0;
  std::uint64_t recovered = 0;  ///< registered from a retry (the prediction's was rejected or worse)
  std::uint64_t reseeds = 0;    ///< map restarts after reseed_after_rejections rejections
  std::uint64_t invalid_priors = 0;  ///< priors that failed is_valid_pose(), ignored
};

class EgoMotionEstimator {
 public:
  /// Throws ConfigError when `config` is invalid (the mode is not read here).
  explicit EgoMotionEstimator(const EgoMotionConfig& config);

  /// Registers a frame's valid cells (frame_points) at its mid time, row r taken at
  /// (r + 1/2) / height of the frame period (rows scanned top first); a frame that is one
  /// instant (Frame::instant, or no period) is registered rigid. `prior` (the source's
  /// odometry, refine mode) makes the prediction the prior's delta since the previous prior;
  /// nullopt or an invalid pose (counted) falls back to constant velocity. Never throws on data.
  EgoMotionEstimate register_frame(const Frame& frame, const std::optional<Pose>& prior = {});

  /// As register_frame, for sensor-frame points stamped `time_s` (an unorganised sweep).
  EgoMotionEstimate register_points(std::span<const Eigen::Vector3f> points, double time_s,
                                    const std::optional<Pose>& prior = {});
  /// As register_points, each point taken at `offsets_s[i]` from `time_s` (one per point, or
  /// empty: all at `time_s`); the pose is the one at `time_s`.
  EgoMotionEstimate register_points(std::span<const Eigen::Vector3f> points,
                                    std::span<const float> offsets_s, double time_s,
                                    const std::optional<Pose>& prior = {});

  /// Forgets the map, the motion model and the threshold; keeps the counters.
  void reset();

  const EgoMotionConfig& config() const noexcept { return config_; }
  const EgoMotionStats& stats() const noexcept { return stats_; }
  /// Points in the local map.
  std::size_t map_points() const noexcept;
  /// The scale range the voxel and thresholds derive from (0 until the map starts).
  double scale_range_m() const noexcept;

  ~EgoMotionEstimator();
  EgoMotionEstimator(EgoMotionEstimator&&) noexcept;
  EgoMotionEstimator& operator=(EgoMotionEstimator&&) noexcept;

 private:
  struct State;
  EgoMotionConfig config_;
  EgoMotionStats stats_;
  std::unique_ptr<State> state_;
};

/// Sets `frame.odometry` as `config.mode` says (see EgoMotionMode), using `estimator`; returns
/// the estimate when one was made. In scan mode a rejected frame gets no odometry; in
/// automatic and refine modes it keeps the source's.
std::optional<EgoMotionEstimate> apply_ego_motion(const EgoMotionConfig& config,
                                                  EgoMotionEstimator& estimator, Frame& frame);

}  // namespace fovea::odometry
