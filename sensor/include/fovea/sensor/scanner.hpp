#pragma once
// The simulated TACO scanner: mirror timing from ScanGeometry, one ray per sample at the
// sample's own timestamp (objects and the sensor move during a frame, as in front of a real
// scanner), range noise, dropouts, optional mixed pixels and mount vibration, and odometry as
// a robot would report it. Seeded and deterministic: scanning frame f with the same plan gives
// the same samples, whatever was scanned before.

#include <cstdint>
#include <memory>
#include <optional>

#include "fovea/core/mirror_plan.hpp"
#include "fovea/core/sample.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/sensor/world.hpp"

namespace fovea::sensor {

struct NoiseConfig {
  double range_sigma_m = 0.012;        ///< Gaussian range noise (SICK LMS100 statistical error)
  double max_range_m = 20.0;           ///< no return beyond, (0, 1000]
  double grazing_limit_deg = 85.0;     ///< no return when incidence exceeds it, (0, 90]
  double dropout_probability = 0.001;  ///< random no-return per sample, [0, 1]
  bool mixed_pixels = false;           ///< returns between two surfaces at depth edges
  double mixed_pixel_probability = 0.5;  ///< chance a sample straddling an edge is mixed, [0, 1]
  double vibration_sigma_deg = 0.0;    ///< mount jitter (not in odometry), per axis, [0, 5]
  double vibration_hz = 15.0;          ///< jitter bandwidth, (0, 1000]
  std::uint64_t seed = 1;
  void validate() const;
};

/// Odometry as a robot reports it: the true pose with a random-walk error per frame. A static
/// sensor reports its true pose exactly (wheels that do not turn report no motion).
struct OdometryConfig {
  bool enabled = true;
  double translation_sigma_m = 0.003;  ///< per-frame random-walk step (moving sensor), [0, 1]
  double rotation_sigma_deg = 0.05;    ///< per-frame random-walk step in yaw/pitch/roll, [0, 10]
  std::uint64_t seed = 2;
  void validate() const;
};

/// Live simulation, replay and (later) the TCP sensor link all implement this.
class SampleSource {
 public:
  virtual ~SampleSource() = default;
  virtual const ScanGeometry& geometry() const = 0;
  /// Frames available; nullopt when endless.
  virtual std::optional<std::uint64_t> frames() const = 0;
  /// True when samples carry ground truth.
  virtual bool has_truth() const = 0;
  /// Scans sensor frame `frame`. Uniform slots (even frames) ignore `plan` and scan uniform.
  /// Zoomed slots scan `plan` when it is non-null and passes check_plan(), and otherwise scan
  /// uniform with ScanInfo::plan_fallback set (and count it in fallbacks()).
  virtual ScannedFrame scan(std::uint64_t frame, const MirrorPlan* plan) = 0;
  /// Zoomed slots scanned uniform for lack of a valid plan.
  virtual std::uint64_t fallbacks() const = 0;
};

/// The simulator: a World seen through the TACO scanner model.
class SimulatedScanner final : public SampleSource {
 public:
  SimulatedScanner(std::shared_ptr<const World> world, const ScannerConfig& scanner,
                   const NoiseConfig& noise, const OdometryConfig& odometry);
  const ScanGeometry& geometry() const override { return geometry_; }
  std::optional<std::uint64_t> frames() const override;
  bool has_truth() const override;
  ScannedFrame scan(std::uint64_t frame, const MirrorPlan* plan) override;
  std::uint64_t fallbacks() const override { return fallbacks_; }
  const World& world() const { return *world_; }

 private:
  std::shared_ptr<const World> world_;
  ScanGeometry geometry_;
  NoiseConfig noise_;
  OdometryConfig odometry_;
  std::uint64_t fallbacks_ = 0;
};

}  // namespace fovea::sensor
