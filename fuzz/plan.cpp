// libFuzzer target: mirror-plan validation (fovea::check_plan, core/include/fovea/core/
// mirror_plan.hpp) and the scanner geometry it checks against.
//
// Input: up to 9 little-endian f64 of a ScannerConfig (fov_h_deg, fov_v_deg, sample_rate_hz,
// frame_rate_hz, mirror_frequency_hz, blanking_share, optical_resolution_deg,
// max_line_step_deg, flyback_s; missing ones keep their defaults), then one mode byte, then:
//   mode even: the plan's elevations as raw f64 (the count is whatever the input holds);
//   mode odd:  the uniform plan, patched by (u16 line, f64 elevation) records (so the line
//              count matches and the element checks get explored).
// Properties (a violation aborts):
//   - ScannerConfig::validate() either throws ConfigError naming a scanner.* field or yields a
//     geometry whose counts are positive and consistent (no float-to-int overflow: UBSan);
//   - check_plan accepts exactly the plans an independent re-implementation of the documented
//     rules accepts, and a rejection always says why.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "fovea/core/errors.hpp"
#include "fovea/core/mirror_plan.hpp"
#include "fovea/core/scan_geometry.hpp"

namespace {

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "fuzz_plan: property violated: %s\n", what);
  std::abort();
}

double read_f64(const std::uint8_t* p) {
  double v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// The documented rules, written independently of core/src/mirror_plan.cpp.
bool plan_ok(const fovea::MirrorPlan& plan, const fovea::ScanGeometry& g) {
  const auto& el = plan.elevation_rad;
  if (el.size() != static_cast<std::size_t>(g.lines_per_frame())) return false;
  const double half = 0.5 * g.fov_v_rad() + 1e-12;
  const double step = g.config().max_line_step_deg * M_PI / 180.0;
  for (std::size_t i = 0; i < el.size(); ++i) {
    if (!std::isfinite(el[i]) || std::fabs(el[i]) > half) return false;
    if (i > 0 && el[i] > el[i - 1]) return false;
    if (i > 0 && step > 0.0 && el[i - 1] - el[i] > step + 1e-12) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fovea::ScannerConfig config;
  double* fields[9] = {&config.fov_h_deg,
                       &config.fov_v_deg,
                       &config.sample_rate_hz,
                       &config.frame_rate_hz,
                       &config.mirror_frequency_hz,
                       &config.blanking_share,
                       &config.optical_resolution_deg,
                       &config.max_line_step_deg,
                       &config.flyback_s};
  std::size_t at = 0;
  for (double* f : fields) {
    if (size - at < 8) break;
    *f = read_f64(data + at);
    at += 8;
  }
  const std::uint8_t mode = at < size ? data[at++] : 0;

  std::optional<fovea::ScanGeometry> geometry;
  try {
    geometry.emplace(config);
  } catch (const fovea::ConfigError& e) {
    if (e.field().rfind("scanner.", 0) != 0) fail("ConfigError names no scanner.* field");
    return 0;
  }
  const fovea::ScanGeometry& g = *geometry;
  if (g.lines_per_frame() < 2 || g.samples_per_line() < 2 || g.active_samples_per_line() < 2 ||
      g.samples_per_frame() < 1 || !(g.amplitude_rad() >= 0.0) ||
      !std::isfinite(g.amplitude_rad())) {
    // (amplitude 0 is possible: a denormal fov_h_deg such as 2e-322 underflows in radians; the
    // geometry is degenerate but defined, every azimuth 0)
    fail("a validated config gives an inconsistent geometry");
  }
  // Keep one execution cheap: the uniform plan allocates lines_per_frame doubles.
  if (g.lines_per_frame() > (1 << 20)) return 0;

  fovea::MirrorPlan plan;
  if (mode % 2 == 0) {
    for (; size - at >= 8; at += 8) plan.elevation_rad.push_back(read_f64(data + at));
  } else {
    plan = fovea::uniform_plan(g);
    if (!plan_ok(plan, g)) fail("the uniform plan fails the documented rules");
    if (auto why = fovea::check_plan(plan, g)) fail("check_plan rejects the uniform plan");
    for (; size - at >= 10; at += 10) {
      std::uint16_t line;
      std::memcpy(&line, data + at, 2);
      plan.elevation_rad[line % plan.elevation_rad.size()] = read_f64(data + at + 2);
    }
  }
  const std::optional<std::string> why = fovea::check_plan(plan, g);
  if (why.has_value() == plan_ok(plan, g)) fail("check_plan disagrees with the documented rules");
  if (why && why->empty()) fail("a rejection without a reason");
  return 0;
}
