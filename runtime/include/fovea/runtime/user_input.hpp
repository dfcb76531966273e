#pragma once
// The robot's steering (paper Figure 1, "input from the user"): what a client may ask of the
// node, validated and turned into the settings the attention thread applies from the next
// uniform frame. Pure: no threads, no sockets.

#include <cstdint>
#include <string>
#include <vector>

#include "fovea/attention/attention.hpp"
#include "fovea/core/saliency.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/planner/planner.hpp"
#include "fovea/protocol/messages.hpp"

namespace fovea::runtime {

/// What the node's attention and planning use; changed only by accepted user input.
struct SteeringSettings {
  attention::AttentionConfig attention;
  planner::PlannerConfig planner;
  bool roi_active = false;       ///< scan `roi` densely instead of the planner's choice
  ElevationInterval roi;         ///< radians, sensor axes
  std::uint32_t roi_frames = 0;  ///< uniform frames the band lasts; 0 = until withdrawn
};

/// The parameter names a set_attention input may carry, e.g.
/// "attention.background.match_sigmas", "planner.wta.threshold": the parameter tables
/// (fovea/core/param_table.hpp) of the background model, completion and the planners, each
/// under its section's prefix. Booleans take 0 or 1, integers an integral value.
std::vector<std::string> steering_parameter_names();

/// Those parameters as a markdown table (name, range, default, meaning): docs/protocol.md's
/// list is this text (a test checks it).
std::string steering_parameters_markdown();

/// Sets one named parameter (a steering_parameter_names() entry) in `settings`. Returns ""
/// when set, else why not (unknown name, a value not finite, not 0 or 1 for a boolean, not
/// integral for an integer, outside its range); `settings` is then unchanged. Rules between
/// fields are left to the configs' validate(). Used by decide_steering and by the CLI's --set.
std::string set_parameter(SteeringSettings& settings, const std::string& name, double value);

struct SteeringDecision {
  bool accepted = false;
  std::string reason;         ///< why refused, or what will be applied when accepted
  SteeringSettings settings;  ///< the settings to apply (== current when refused)
};

/// Validates `input` against the current settings, the start-up settings (what `withdraw`
/// returns to) and the sensor geometry (an ROI band must lie inside the vertical field and be
/// at least one optical resolution tall; at most 1,000,000 frames). Refuses unknown
/// algorithms, unknown parameter names, values out of their ranges (the config's validate()
/// message is the reason). A withdraw is always accepted (it is idempotent). Never throws on
/// input.
SteeringDecision decide_steering(const SteeringSettings& current, const SteeringSettings& startup,
                                 const protocol::UserInput& input, const ScanGeometry& geometry);

/// The plan for a user band: loop::band_plan, which the foveation step scans a band with.
MirrorPlan roi_band_plan(const ElevationInterval& band, const ScanGeometry& geometry,
                         std::uint64_t sequence, std::int64_t source_uniform_frame);

}  // namespace fovea::runtime
