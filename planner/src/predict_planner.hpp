#pragma once
// Prediction wrapper (PredictConfig in planner.hpp). Private: created by make_planner when
// predict.enabled is set.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "fovea/planner/planner.hpp"

namespace fovea::planner::detail {

/// A constant-velocity Kalman filter of one scalar (radians) and its rate (radians / s).
struct ScalarTrack {
  Eigen::Vector2d x = Eigen::Vector2d::Zero();  ///< value, rate
  Eigen::Matrix2d p = Eigen::Matrix2d::Zero();  ///< covariance
  void start(double value, double value_var, double rate_var);
  /// Propagates by dt seconds with white-acceleration noise of variance q (rad^2 / s^4).
  void predict(double dt, double q);
  void update(double measured, double r);
  /// The state dt seconds ahead, without changing the track: value and its variance.
  std::pair<double, double> ahead(double dt, double q) const;
};

class PredictPlanner final : public Planner {
 public:
  PredictPlanner(std::unique_ptr<Planner> base, const PlannerConfig& config);
  std::string_view name() const override { return name_; }
  PlanResult plan(const SaliencyMap& map, const ScanGeometry& geometry,
                  std::uint64_t sequence) override;
  PlanResult plan(const SaliencyMap& map, const ScanGeometry& geometry, std::uint64_t sequence,
                  const PlanContext& context) override;

 private:
  struct Track {
    ScalarTrack centre, extent;
    double time_s = 0.0;  ///< time of the state
    int missed = 0;       ///< maps since the last measurement
  };
  /// Updates the tracks from the base planner's regions of the map made at `map_time_s`.
  void update_tracks(const std::vector<ElevationInterval>& measured, double map_time_s);

  std::unique_ptr<Planner> base_;
  PlannerConfig config_;
  std::string name_;
  std::vector<Track> tracks_;
  std::vector<int> measured_track_;  ///< per measured region of the last map, its track
  std::vector<ElevationInterval> measured_;  ///< regions of the last map (margin removed)
  std::optional<std::uint64_t> last_frame_;
  double last_time_s_ = 0.0;
};

}  // namespace fovea::planner::detail
