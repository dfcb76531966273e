// The simulated TACO scanner (model documented in fovea/sensor/scanner.hpp).

#include "fovea/sensor/scanner.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"
#include "scanner_random.hpp"

namespace fovea::sensor {
namespace {

using detail::derive_seed;
using detail::SplitMix64;
using detail::Stream;
using detail::unit_uniform;

// Two surfaces closer than this along the beam are one surface as far as mixing goes.
constexpr double kMixedPixelMinGap_m = 0.3;

bool usable_range(const WorldHit& hit) {
  return hit.hit && std::isfinite(hit.range_m) && hit.range_m > 0.0;
}

// One tone of the vibration sum as a rotating phasor: value = im, advanced by (step_re,
// step_im) per sample. Recurrence instead of one sin() per tone and sample keeps vibration
// cheap next to the world's casts; restarted every line, so rounding never accumulates far.
struct Phasor {
  double re = 0.0, im = 0.0, step_re = 1.0, step_im = 0.0;
  void advance() noexcept {
    const double r = re * step_re - im * step_im;
    im = re * step_im + im * step_re;
    re = r;
  }
};

// Odometry increment D_i of the random walk (see scanner.hpp).
Pose odometry_increment(const OdometryConfig& config, std::uint64_t i) {
  SplitMix64 rng(derive_seed(config.seed, Stream::odometry, i));
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double st = config.translation_sigma_m;
  const double sr = deg_to_rad(config.rotation_sigma_deg);
  // Drawn in a fixed order into named values (argument evaluation order is unspecified).
  const double x = st * gauss(rng);
  const double y = st * gauss(rng);
  const double z = st / 3.0 * gauss(rng);
  const double yaw = sr * gauss(rng);
  const double pitch = sr / 3.0 * gauss(rng);
  const double roll = sr / 3.0 * gauss(rng);
  Pose d = Pose::Identity();
  d.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  d.translation() = Eigen::Vector3d(x, y, z);
  return d;
}

}  // namespace

SimulatedScanner::SimulatedScanner(std::shared_ptr<const World> world, const ScannerConfig& scanner,
                                   const NoiseConfig& noise, const OdometryConfig& odometry)
    : world_(std::move(world)), geometry_(scanner), noise_(noise), odometry_(odometry) {
  if (!world_) throw std::invalid_argument("SimulatedScanner: world must not be null");
  // Sample::line and Sample::index are 16-bit.
  constexpr int kMaxSlots = std::numeric_limits<std::uint16_t>::max() + 1;
  if (geometry_.samples_per_line() > kMaxSlots) {
    throw ConfigError("scanner.sample_rate_hz",
                      "gives " + std::to_string(geometry_.samples_per_line()) +
                          " slots per line; Sample::index holds at most " +
                          std::to_string(kMaxSlots));
  }
  if (geometry_.lines_per_frame() > kMaxSlots) {
    throw ConfigError("scanner.mirror_frequency_hz",
                      "gives " + std::to_string(geometry_.lines_per_frame()) +
                          " lines per frame; Sample::line holds at most " +
                          std::to_string(kMaxSlots));
  }
  noise_.validate();
  odometry_.validate();
  uniform_ = uniform_plan(geometry_);
  // The sweep is symmetric about the field's centre azimuth: one table of left-to-right offsets
  // from it serves both directions.
  azimuth_ltr_rad_.resize(static_cast<std::size_t>(geometry_.active_samples_per_line()));
  for (int i = 0; i < geometry_.active_samples_per_line(); ++i) {
    azimuth_ltr_rad_[static_cast<std::size_t>(i)] =
        geometry_.sample_azimuth_rad(geometry_.first_active_sample() + i, true) -
        geometry_.az_center_rad();
  }
  if (noise_.vibration_sigma_deg > 0.0) {
    SplitMix64 rng(derive_seed(noise_.seed, Stream::vibration, 0));
    const double amplitude = deg_to_rad(noise_.vibration_sigma_deg) * std::sqrt(2.0 / kJitterTones);
    for (auto* tones : {&jitter_az_, &jitter_el_}) {
      tones->resize(kJitterTones);
      for (Tone& tone : *tones) {
        const double hz = noise_.vibration_hz * (0.1 + 0.9 * unit_uniform(rng));
        tone.omega_rad_s = 2.0 * kPi * hz;
        tone.phase_rad = 2.0 * kPi * unit_uniform(rng);
        tone.amplitude_rad = amplitude;
      }
    }
  }
}

std::optional<std::uint64_t> SimulatedScanner::frames() const { return world_->info().frames; }

bool SimulatedScanner::has_truth() const { return world_->info().has_truth; }

Angles SimulatedScanner::mount_jitter_rad(double time_s) const noexcept {
  Angles out;
  for (const Tone& t : jitter_az_) {
    out.azimuth_rad += t.amplitude_rad * std::sin(t.omega_rad_s * time_s + t.phase_rad);
  }
  for (const Tone& t : jitter_el_) {
    out.elevation_rad += t.amplitude_rad * std::sin(t.omega_rad_s * time_s + t.phase_rad);
  }
  return out;
}

Pose SimulatedScanner::odometry_error(std::uint64_t frame) {
  std::uint64_t next = 0;
  Pose error = Pose::Identity();
  if (odometry_cached_frame_ && *odometry_cached_frame_ <= frame) {
    next = *odometry_cached_frame_ + 1;
    error = odometry_cached_error_;
  }
  // Written so that frame = UINT64_MAX cannot wrap the counter.
  for (std::uint64_t i = next; i <= frame; ++i) {
    error = error * odometry_increment(odometry_, i);
    // Keep the rotation orthonormal over long walks.
    error.linear() = Eigen::Quaterniond(error.linear()).normalized().toRotationMatrix();
    if (i == frame) break;
  }
  odometry_cached_frame_ = frame;
  odometry_cached_error_ = error;
  return error;
}

ScannedFrame SimulatedScanner::scan(std::uint64_t frame, const MirrorPlan* plan) {
  ScannedFrame out;
  ScanInfo& info = out.info;
  info.frame = frame;
  info.kind = kind_of_frame(frame);
  info.start_time_s = geometry_.frame_start_s(frame);
  info.instant = !world_->info().moves_within_frame;

  // Slot: uniform frames ignore the plan; zoomed ones fall back when it is missing or invalid.
  const MirrorPlan* scanned = &uniform_;
  if (info.kind == FrameKind::zoomed) {
    if (plan != nullptr && !check_plan(*plan, geometry_)) {
      scanned = plan;
    } else {
      info.plan_fallback = true;
      ++fallbacks_;
    }
  }
  info.plan = *scanned;

  const auto frame32 = static_cast<std::uint32_t>(frame);

  // Odometry at the frame's mid time.
  if (odometry_.enabled) {
    const double mid_s = info.start_time_s + 0.5 * geometry_.frame_period_s();
    const std::optional<Pose> truth = world_->reported_pose(mid_s, frame32);
    if (truth && !is_valid_pose(*truth)) {
      ++invalid_poses_;
    } else if (truth) {
      StampedPose reported{mid_s, *truth};
      if (world_->info().camera_moving) {
        reported.world_from_sensor = *truth * odometry_error(frame);
      }
      info.odometry = reported;
    }
  }

  // Samples.
  const World& world = *world_;
  const bool world_truth = world.info().has_truth;
  const int lines = geometry_.lines_per_frame();
  const int first = geometry_.first_active_sample();
  const int end = first + geometry_.active_samples_per_line();
  const double sample_dt_s = 1.0 / geometry_.config().sample_rate_hz;
  const double cos_grazing = std::cos(deg_to_rad(noise_.grazing_limit_deg));
  const double half_resolution_rad = 0.5 * deg_to_rad(geometry_.config().optical_resolution_deg);
  const bool vibrate = !jitter_az_.empty();

  SplitMix64 rng(derive_seed(noise_.seed, Stream::frame_noise, frame));
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::array<Phasor, kJitterTones> jaz{}, jel{};

  out.samples.reserve(static_cast<std::size_t>(lines) * static_cast<std::size_t>(end - first));
  const bool range_noise = noise_.range_sigma_m > 0.0;
  for (int l = 0; l < lines; ++l) {
    const double el_cmd = scanned->elevation_rad[static_cast<std::size_t>(l)];
    const bool left_to_right = geometry_.sweeps_left_to_right(frame, l);
    if (vibrate) {
      const double t0 = geometry_.sample_time_s(frame, l, first);
      for (int j = 0; j < kJitterTones; ++j) {
        const auto init = [&](const Tone& tone, Phasor& p) {
          const double a = tone.omega_rad_s * t0 + tone.phase_rad;
          p.re = tone.amplitude_rad * std::cos(a);
          p.im = tone.amplitude_rad * std::sin(a);
          p.step_re = std::cos(tone.omega_rad_s * sample_dt_s);
          p.step_im = std::sin(tone.omega_rad_s * sample_dt_s);
        };
        init(jitter_az_[static_cast<std::size_t>(j)], jaz[static_cast<std::size_t>(j)]);
        init(jitter_el_[static_cast<std::size_t>(j)], jel[static_cast<std::size_t>(j)]);
      }
    }
    for (int k = first; k < end; ++k) {
      const double t = geometry_.sample_time_s(frame, l, k);
      const double az_ltr = azimuth_ltr_rad_[static_cast<std::size_t>(k - first)];
      const double az_cmd = geometry_.az_center_rad() + (left_to_right ? az_ltr : -az_ltr);
      double az = az_cmd, el = el_cmd;
      if (vibrate) {
        for (int j = 0; j < kJitterTones; ++j) {
          az += jaz[static_cast<std::size_t>(j)].im;
          el += jel[static_cast<std::size_t>(j)].im;
          jaz[static_cast<std::size_t>(j)].advance();
          jel[static_cast<std::size_t>(j)].advance();
        }
      }
      const WorldHit hit = world.cast(t, frame32, az, el);
      // A fixed set of draws per sample, whatever happens to it (see scanner.hpp).
      const double u_dropout = unit_uniform(rng);
      const double n_range = range_noise ? gauss(rng) : 0.0;
      const double u_mixed = unit_uniform(rng);
      const double u_blend = unit_uniform(rng);

      Sample s;
      s.time_s = t;
      s.frame = frame32;
      s.line = static_cast<std::uint16_t>(l);
      s.index = static_cast<std::uint16_t>(k);
      s.azimuth_rad = static_cast<float>(az_cmd);
      s.elevation_rad = static_cast<float>(el_cmd);
      s.has_truth = world_truth && hit.has_truth;
      if (hit.hit) {
        s.truth_object = hit.object;
        s.truth_moving = hit.moving;
      }

      bool returns = usable_range(hit);
      double range_m = hit.range_m;
      if (returns && noise_.mixed_pixels) {
        const WorldHit a = world.cast(t, frame32, az + half_resolution_rad, el);
        const WorldHit b = world.cast(t, frame32, az - half_resolution_rad, el);
        if (usable_range(a) && usable_range(b) &&
            std::abs(a.range_m - b.range_m) > kMixedPixelMinGap_m &&
            u_mixed < noise_.mixed_pixel_probability) {
          range_m = a.range_m + u_blend * (b.range_m - a.range_m);
          const WorldHit& nearer = a.range_m < b.range_m ? a : b;
          s.has_truth = world_truth && nearer.has_truth;
          s.truth_object = nearer.object;
          s.truth_moving = nearer.moving;
        }
      }
      // Written so that a NaN cos_incidence fails too.
      returns = returns && range_m <= noise_.max_range_m && hit.cos_incidence >= cos_grazing &&
                u_dropout >= noise_.dropout_probability;
      const double noisy_m = range_m + noise_.range_sigma_m * n_range;
      if (returns && noisy_m > 0.0) {
        s.valid = true;
        s.range_m = static_cast<float>(noisy_m);
        const double intensity = static_cast<double>(hit.reflectivity) * hit.cos_incidence;
        s.intensity =
            std::isfinite(intensity) ? static_cast<float>(std::clamp(intensity, 0.0, 1.0)) : 0.0f;
      }
      out.samples.push_back(s);
    }
  }
  return out;
}

}  // namespace fovea::sensor
