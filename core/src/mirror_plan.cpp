#include "fovea/core/mirror_plan.hpp"

#include <cmath>
#include <sstream>

#include "fovea/core/units.hpp"

namespace fovea {

const char* to_string(FrameKind kind) noexcept {
  return kind == FrameKind::uniform ? "uniform" : "zoomed";
}

MirrorPlan uniform_plan(const ScanGeometry& geometry, std::uint64_t sequence) {
  MirrorPlan plan;
  plan.kind = FrameKind::uniform;
  plan.sequence = sequence;
  const int n = geometry.lines_per_frame();
  plan.elevation_rad.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) plan.elevation_rad[static_cast<std::size_t>(i)] =
      geometry.uniform_elevation_rad(i, n);
  return plan;
}

std::optional<std::string> check_plan(const MirrorPlan& plan, const ScanGeometry& geometry) {
  const auto& el = plan.elevation_rad;
  std::ostringstream why;
  if (el.size() != static_cast<std::size_t>(geometry.lines_per_frame())) {
    why << "plan has " << el.size() << " lines, the scanner needs " << geometry.lines_per_frame();
    return why.str();
  }
  const ElevationInterval field = geometry.field_band();
  const double max_step = deg_to_rad(geometry.config().max_line_step_deg);
  for (std::size_t i = 0; i < el.size(); ++i) {
    if (!std::isfinite(el[i])) {
      why << "line " << i << " elevation is not finite";
      return why.str();
    }
    if (el[i] > field.top_rad + 1e-12 || el[i] < field.bottom_rad - 1e-12) {
      why << "line " << i << " elevation " << rad_to_deg(el[i]) << " deg is outside the field "
          << rad_to_deg(field.bottom_rad) << " .. " << rad_to_deg(field.top_rad) << " deg";
      return why.str();
    }
    if (i > 0 && el[i] > el[i - 1]) {
      why << "line " << i << " is above line " << i - 1 << " (lines must be in scan order, top first)";
      return why.str();
    }
    if (i > 0 && max_step > 0.0 && el[i - 1] - el[i] > max_step + 1e-12) {
      why << "step from line " << i - 1 << " to " << i << " is " << rad_to_deg(el[i - 1] - el[i])
          << " deg, more than max_line_step_deg " << geometry.config().max_line_step_deg;
      return why.str();
    }
  }
  return std::nullopt;
}

}  // namespace fovea
