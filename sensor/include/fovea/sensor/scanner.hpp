#pragma once
// The simulated TACO scanner: mirror timing from ScanGeometry, one ray per sample at the
// sample's own timestamp (objects and the sensor move during a frame, as in front of a real
// scanner), range noise, dropouts, optional mixed pixels and mount vibration, and odometry as
// a robot would report it. Seeded and deterministic: scanning frame f with the same plan gives
// the same samples, whatever was scanned before.
//
// The model of SimulatedScanner::scan(frame, plan), paper Sections 2.2 and 3:
//  - Slots. Even frames are uniform slots and scan uniform_plan(geometry). Odd frames are
//    zoomed slots and scan `plan` when it is non-null and check_plan() accepts it (ScanInfo::plan
//    is then a copy of it, sequence and source_uniform_frame included); otherwise they scan the
//    uniform plan with ScanInfo::plan_fallback set and fallbacks() incremented.
//  - Beam. Line l is held at the plan's elevation_rad[l] (the quasi-static vertical mirror).
//    Only the active samples k = first_active_sample() .. + active_samples_per_line() - 1 are
//    emitted (blanked slots near the turnarounds emit nothing), at time
//    geometry.sample_time_s(frame, l, k) and commanded azimuth
//    geometry.sample_azimuth_rad(k, geometry.sweeps_left_to_right(frame, l)). Samples carry
//    the COMMANDED angles, in time order (line by line, k increasing).
//  - World. The world is cast at the sample's own time (rolling shutter) at the TRUE beam
//    angles: commanded + mount vibration (see NoiseConfig::vibration_sigma_deg and
//    mount_jitter_rad()). The vibration is not reported anywhere, odometry included.
//  - Returns. No return (valid = false, range 0, intensity 0) when the world misses or gives a
//    non-finite or non-positive range, the range exceeds max_range_m, the incidence is beyond
//    grazing_limit_deg (cos_incidence < cos(limit)), a random dropout fires
//    (dropout_probability), or the noisy range comes out <= 0. Otherwise
//    range = true range + N(0, range_sigma_m) and intensity = clamp(reflectivity *
//    cos_incidence, 0, 1) (Lambertian; no range falloff is modelled).
//  - Mixed pixels (mixed_pixels = true). Two extra rays are cast at +-half the optical
//    resolution in azimuth (same time, same elevation). When the central ray hits, both
//    side rays hit and their ranges differ by more than 0.3 m, then with probability
//    mixed_pixel_probability the true range is replaced by a uniform blend r_a + u (r_b - r_a),
//    u ~ U(0, 1), of the two side ranges (a beam straddling a depth edge), before the max-range
//    test and the noise; its truth then comes from the nearer side ray, its intensity and
//    incidence test from the central ray.
//  - Truth. Every emitted sample, valid or not, carries the truth of what its ray hit:
//    has_truth = world.info().has_truth && hit.has_truth, truth_object = hit.object (kNoObject
//    on a miss), truth_moving = hit.moving (false on a miss).
//  - Randomness. The noise stream of frame f is seeded from splitmix64 of (noise.seed, f), and
//    every active sample draws the same fixed set of numbers whatever its outcome, so frame f
//    is the same whatever was scanned before or in which order, and changing one threshold
//    does not reshuffle the noise of other samples. (With range_sigma_m = 0 the Gaussian draw
//    is skipped: the set is fixed per configuration; it costs a third of a replayed sample.)
//  - Instants. ScanInfo::instant is set when the world's info().moves_within_frame is false
//    (a replayed recording: each frame is one instant), so consumers take its rows as one time.
//  - Odometry. ScanInfo::odometry is the world's reported_pose (its true pose less any
//    unreported mount vibration) at the frame's mid time (start + period / 2): nullopt when
//    odometry is disabled or the world has no true pose; nullopt and
//    counted in invalid_poses() when the world's pose fails is_valid_pose(). A world whose
//    info().camera_moving is false reports its true pose exactly. Otherwise the report is
//    true_pose * E(f), E(f) = D_0 D_1 ... D_f a random walk of per-frame increments D_i seeded
//    from (odometry.seed, i): translation N(0, translation_sigma_m) in x and y and a third of
//    it in z, rotation Rz(yaw) Ry(pitch) Rx(roll) with yaw N(0, rotation_sigma_deg) and a third
//    of it in pitch and roll. The running product is cached for in-order scans; a frame
//    requested before the cached one recomputes from frame 0 (same result; O(frame) increments,
//    under a microsecond each).
//
// Cost: one world cast per active sample (three with mixed pixels), no allocation beyond the
// frame's sample vector (reserved once per scan) and the plan copied into ScanInfo; the
// scanner's own work is ~30 ns per sample (~1.1 ms per default frame), ~50 ns with vibration.

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "fovea/core/geometry.hpp"
#include "fovea/core/mirror_plan.hpp"
#include "fovea/core/sample.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/sensor/world.hpp"

namespace fovea::sensor {

/// Range-measurement and beam errors of the simulated scanner. validate() throws ConfigError
/// naming "sensor.noise.<field>" and its allowed range.
struct NoiseConfig {
  double range_sigma_m = 0.012;          ///< Gaussian range noise (SICK LMS100 error), [0, 1]
  double max_range_m = 20.0;             ///< no return beyond, (0, 1000]
  double grazing_limit_deg = 85.0;       ///< no return when incidence exceeds it, (0, 90]
  double dropout_probability = 0.001;    ///< random no-return per sample, [0, 1]
  bool mixed_pixels = false;             ///< returns between two surfaces at depth edges
  double mixed_pixel_probability = 0.5;  ///< chance a sample straddling an edge is mixed, [0, 1]
  double vibration_sigma_deg = 0.0;      ///< mount jitter (not in odometry), per axis, [0, 5]
  double vibration_hz = 15.0;            ///< jitter bandwidth, (0, 1000]
  std::uint64_t seed = 1;
  void validate() const;
};

/// Odometry as a robot reports it: the true pose with a random-walk error per frame. A static
/// sensor reports its true pose exactly (wheels that do not turn report no motion).
/// validate() throws ConfigError naming "sensor.odometry.<field>" and its allowed range.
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

/// The simulator: a World seen through the TACO scanner model (see the file comment).
/// Ownership: shares the world (which must be thread-safe for const use, as World promises).
/// Thread safety: scan() mutates the counters and the odometry cache, so one scanner must not
/// be scanned from two threads at once; the const accessors are safe.
class SimulatedScanner final : public SampleSource {
 public:
  /// Throws std::invalid_argument when `world` is null, and ConfigError when any config is
  /// invalid (ScannerConfig through ScanGeometry, then noise, then odometry) or the geometry
  /// has more than 65,536 slots per line or lines per frame (Sample::index and Sample::line
  /// are 16-bit).
  SimulatedScanner(std::shared_ptr<const World> world, const ScannerConfig& scanner,
                   const NoiseConfig& noise, const OdometryConfig& odometry);
  const ScanGeometry& geometry() const override { return geometry_; }
  /// The world's info().frames.
  std::optional<std::uint64_t> frames() const override;
  /// The world's info().has_truth.
  bool has_truth() const override;
  /// Never throws for any frame number or plan (except std::bad_alloc); see the file comment
  /// for the model. Sample::frame is the frame number modulo 2^32, and so is the frame the
  /// world is asked about.
  ScannedFrame scan(std::uint64_t frame, const MirrorPlan* plan) override;
  std::uint64_t fallbacks() const override { return fallbacks_; }
  const World& world() const { return *world_; }
  const NoiseConfig& noise() const noexcept { return noise_; }
  const OdometryConfig& odometry() const noexcept { return odometry_; }

  /// Frames whose odometry was dropped because the world's true pose failed is_valid_pose().
  std::uint64_t invalid_poses() const noexcept { return invalid_poses_; }

  /// Mount vibration at `time_s`: the angular offset (radians) added to the commanded beam
  /// angles, zero when vibration_sigma_deg is 0. Per axis a sum of kJitterTones sinusoids with
  /// frequencies uniform in [0.1, 1] vibration_hz, random phases and equal amplitudes
  /// sigma sqrt(2 / kJitterTones), so each axis has standard deviation vibration_sigma_deg over
  /// time and no content above vibration_hz. A pure function of time and noise.seed. scan()
  /// evaluates the same sum by phasor recurrence along each line (equal to ~1e-12 rad).
  Angles mount_jitter_rad(double time_s) const noexcept;
  static constexpr int kJitterTones = 8;

 private:
  struct Tone {
    double omega_rad_s = 0.0;  ///< angular frequency
    double phase_rad = 0.0;
    double amplitude_rad = 0.0;
  };
  /// E(frame) of the odometry random walk (see the file comment), using the cache.
  Pose odometry_error(std::uint64_t frame);

  std::shared_ptr<const World> world_;
  ScanGeometry geometry_;
  NoiseConfig noise_;
  OdometryConfig odometry_;
  MirrorPlan uniform_;                       ///< uniform_plan(geometry_), built once
  std::vector<double> azimuth_ltr_rad_;      ///< active azimuths left to right, from the centre
  std::vector<Tone> jitter_az_, jitter_el_;  ///< kJitterTones each when vibration is on
  std::uint64_t fallbacks_ = 0;
  std::uint64_t invalid_poses_ = 0;
  std::optional<std::uint64_t> odometry_cached_frame_;  ///< frame of odometry_cached_error_
  Pose odometry_cached_error_ = Pose::Identity();
};

}  // namespace fovea::sensor
