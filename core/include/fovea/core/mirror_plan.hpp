#pragma once
// A mirror plan: the elevation of every scan line of one frame (paper Section 4.1), in scan
// order (top first). The sensor alternates uniform and zoomed frames (paper Figure 3): even
// frame numbers are uniform, odd ones zoomed.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fovea/core/scan_geometry.hpp"

namespace fovea {

enum class FrameKind : std::uint8_t { uniform = 0, zoomed = 1 };

const char* to_string(FrameKind kind) noexcept;
/// Kind of sensor frame `frame` in the alternating regime: even uniform, odd zoomed.
constexpr FrameKind kind_of_frame(std::uint64_t frame) noexcept {
  return frame % 2 == 0 ? FrameKind::uniform : FrameKind::zoomed;
}

struct MirrorPlan {
  FrameKind kind = FrameKind::uniform;
  std::uint64_t sequence = 0;                ///< plan number, increasing per plan sent
  std::int64_t source_uniform_frame = -1;    ///< uniform frame it was computed from; -1: none
  std::vector<double> elevation_rad;         ///< one per line, top first, non-increasing
};

/// The uniform plan: lines evenly spread over the vertical field.
MirrorPlan uniform_plan(const ScanGeometry& geometry, std::uint64_t sequence = 0);

/// Checks a plan against the mirror's constraints: line count equals lines_per_frame, every
/// elevation finite and inside the field, non-increasing, and (if configured) no step between
/// successive lines larger than max_line_step_deg. Returns the reason when invalid.
std::optional<std::string> check_plan(const MirrorPlan& plan, const ScanGeometry& geometry);

}  // namespace fovea
