#pragma once
// What the live viewer's page draws for the latest frames (paper Figures 4 and 5, Table 3), and
// its compact binary encoding (docs/viewer.md, "Snapshot encoding").
//
// Images are sent as 8-bit planes (the page colour-maps them with the lookup tables the
// snapshot carries, computed by OpenCV's colour maps, so the page's colours are the project's):
//   range      0 = no return, otherwise 1 + round(254 * min(range_m / range_scale_m, 1))
//   intensity  round(255 * intensity), 0 where no return
//   saliency   round(255 * saliency)
//   truth      CDnet values (0 background, 170 unknown, 255 moving); empty when none
// Vectors (elevations, scores, densities, histories) are float32, angles in radians.
//
// Pure data and functions: no threads, sockets or files. Thread safety: none needed (values).

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "fovea/core/frame.hpp"
#include "fovea/core/saliency.hpp"

namespace fovea::viewer {

/// A row-major 8-bit image. Empty (0 x 0) means "not available".
struct Plane8 {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> data;  ///< width * height bytes, row 0 at the top
  bool empty() const noexcept { return data.empty(); }
  bool operator==(const Plane8&) const = default;
};

/// One received frame as the page draws it.
struct FrameView {
  std::uint64_t number = 0;
  FrameKind kind = FrameKind::uniform;
  bool complete = true;
  bool plan_fallback = false;  ///< zoomed slot scanned uniform (no plan in time)
  double range_scale_m = 1.0;  ///< far end of the range colour scale, metres, > 0
  Plane8 range;                ///< encoded as in the file comment
  Plane8 intensity;
  Plane8 truth;                          ///< empty when the source has no ground truth
  std::vector<float> row_elevation_rad;  ///< per row, top first (the frame's line elevations)
  bool operator==(const FrameView&) const = default;
};

/// A region of interest, radians of elevation, top >= bottom (an ElevationInterval).
struct Region {
  double top_rad = 0.0;
  double bottom_rad = 0.0;
  bool operator==(const Region&) const = default;
};

/// One stage's time in the latest step against its budget (paper Table 3).
struct StageTime {
  std::string name;        ///< e.g. "receiver"
  double ms = 0.0;         ///< latest step, milliseconds
  double budget_ms = 0.0;  ///< the stage's deadline, milliseconds (0: none)
  bool operator==(const StageTime&) const = default;
};

/// A named counter (frames, deadline misses, drops, ...), shown as is.
struct Counter {
  std::string name;
  std::uint64_t value = 0;
  bool operator==(const Counter&) const = default;
};

/// The loop's settings the controls act on, as currently in effect.
struct ControlState {
  std::string attention = "background";
  bool heuristics = true;
  std::string planner = "wta";
  double threshold = 0.3;
  double sigma_deg = 0.8;
  double margin_deg = 0.4;
  bool paused = false;
  std::uint64_t since_frame = 0;               ///< first frame processed with these settings
  std::vector<std::string> attention_choices;  ///< names the page offers
  std::vector<std::string> planner_choices;
  bool operator==(const ControlState&) const = default;
};

/// Running histories, oldest first, all the same length (one entry per history point).
struct History {
  std::vector<float> frame;         ///< sensor frame number of each point
  std::vector<float> achieved;      ///< zoomed frames: achieved frame-rate increase (NaN: none)
  std::vector<float> maximum;       ///< zoomed frames: maximum possible increase (NaN: none)
  std::vector<float> receiver_ms;   ///< stage times of each step
  std::vector<float> attention_ms;  ///< NaN on zoomed frames (attention did not run)
  std::vector<float> planner_ms;    ///< NaN on zoomed frames
  std::vector<float> scan_ms;
  std::size_t size() const noexcept { return frame.size(); }
  bool operator==(const History&) const = default;
};

struct Snapshot {
  std::uint64_t sequence = 0;  ///< set by ViewerServer::publish (increasing per publish)
  std::string source;          ///< source name, e.g. "robot-crossing"
  double fov_h_rad = 0.0;
  double fov_v_rad = 0.0;
  /// The field's centre: the field is az_center +- fov_h / 2, el_center +- fov_v / 2 (an
  /// off-centre mount's field is not centred on 0/0).
  double az_center_rad = 0.0;
  double el_center_rad = 0.0;
  double line_period_s = 0.0;
  double frame_period_s = 0.0;
  std::uint64_t latest_frame = 0;  ///< the newest frame this snapshot reflects

  std::optional<FrameView> uniform;          ///< the latest uniform frame
  Plane8 saliency;                           ///< its saliency map (uniform frame's grid)
  bool salient = false;                      ///< the planner found a region of interest
  std::vector<Region> regions;               ///< chosen region(s) of interest
  std::vector<float> row_score;              ///< planner's filtered per-row score, per map row
  std::vector<float> density_per_deg;        ///< line density per map row, lines per degree
  std::vector<float> plan_elevation_rad;     ///< the plan made from that uniform frame
  std::optional<std::uint64_t> plan_target;  ///< the zoomed frame that plan steers

  std::optional<FrameView> zoomed;          ///< the latest zoomed frame (its rows = its plan)
  std::optional<double> increase_achieved;  ///< for that zoomed frame, when the source has truth
  std::optional<double> increase_maximum;

  std::vector<StageTime> stages;  ///< latest step
  std::vector<Counter> counters;
  History history;
  ControlState control;

  bool operator==(const Snapshot&) const = default;
};

/// Encodes a range image as described in the file comment; `valid` may be empty (range > 0 is
/// valid). Throws std::invalid_argument when sizes differ or range_scale_m <= 0.
Plane8 encode_range(const cv::Mat1f& range_m, const cv::Mat1b& valid, double range_scale_m);
/// round(255 * clamp(values, 0, 1)); `valid` (may be empty) zeroes invalid pixels. Non-finite
/// values give 0. Throws std::invalid_argument when sizes differ.
Plane8 encode_unit(const cv::Mat1f& values, const cv::Mat1b& valid = {});
/// A copy of an 8-bit image (e.g. a truth mask); empty in, empty out.
Plane8 copy_plane(const cv::Mat1b& image);

/// The page's colour lookup tables: 256 RGB triplets each (768 bytes), index = level.
/// "range" is TURBO with near = warm (level 255 - 255 * range / scale), as viz::colorize_range;
/// "saliency" is INFERNO, as viz::colorize_saliency. Computed once with cv::applyColorMap.
const std::vector<std::uint8_t>& range_lut();
const std::vector<std::uint8_t>& saliency_lut();

/// Wire format version written in every message's header.
constexpr std::uint16_t kSnapshotFormatVersion = 1;

/// The snapshot as one binary WebSocket message (docs/viewer.md). Does not throw other than
/// std::bad_alloc; a Plane8 whose data size is not width * height is sent as empty.
std::vector<std::uint8_t> encode_snapshot(const Snapshot& snapshot);

/// The inverse of encode_snapshot (for tests and native clients). Returns nullopt and sets
/// `error` (when given) for a message that is not a well-formed snapshot of this version.
std::optional<Snapshot> decode_snapshot(std::span<const std::uint8_t> message,
                                        std::string* error = nullptr);

}  // namespace fovea::viewer
