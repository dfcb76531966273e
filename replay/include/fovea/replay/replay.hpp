#pragma once
// Range-sequence replay as a sensor::World: during sensor frame k the scanner samples
// recording frame k (the last frame is held beyond the end) at the commanded angles. Values are
// interpolated bilinearly between the four neighbouring pixels only when their ranges agree (within
// `edge_jump_m`); across a depth edge the nearest pixel is taken, so no range is smeared
// between foreground and background. Ground truth is taken from the nearest pixel's mask.
//
// The replay world in detail (make_replay_world):
//  - Frame. Sensor frame k samples recording frame min(k, frames - 1); `time_s` is not used
//    (the recording is a sequence of instants, one per frame).
//  - Pixel. The ray (azimuth, elevation), sensor axes, is mapped to a fractional pixel with
//    RangeSequenceReader::angles_pixel, using the frame's lines/ elevations when it has them.
//    Outside the recording's field: no hit.
//  - Range. A pixel has a return when 0 < range <= meta.max_range_m. When the four pixels
//    around the ray all have returns and their ranges lie within edge_jump_m of each other,
//    range and reflectivity are interpolated bilinearly (at a pixel centre this is the pixel's
//    value exactly); otherwise the nearest pixel is taken, and no hit when it has no return.
//    Next to the image border the missing neighbours are replaced by the border pixels.
//  - Reflectivity: the intensity image when the sequence has one, else 0.5.
//  - cos_incidence: 1 (a range image does not give surface normals; the scanner's grazing
//    limit therefore never drops replayed returns).
//  - Truth, from the nearest pixel of the frame's mask: 255 moving (object 1), 0 background
//    (object 0), 170 unknown (has_truth = false). A frame without a mask has has_truth = false
//    (object 0). A miss has object kNoObject and moving = false.
//  - Pose: true_pose is poses.txt's pose of the recording frame (nullopt without poses.txt).
//  - moving_extent: from the frame's mask. Every row holding a 255 pixel whose centre lies in
//    the horizontal field (|azimuth - az_center| <= fov_h / 2) contributes its elevation span,
//    from half a row above its centre to half a row below (with lines/: the midpoints to the
//    neighbouring rows; pinhole: the span of that pixel's column), clipped to the field's
//    elevations (el_center +- fov_v / 2) and merged.
//    nullopt for a frame without mask.
//  - info(): fov_h_deg / fov_v_deg are the recording's field (pinhole: the one its intrinsics
//    span, see io::SequenceMeta), az_center_deg / el_center_deg its centre (pinhole: from
//    the principal point); scanner_for_world gives the scanner that field, so the scanner
//    scans the recording where it lies.
//  - Cost and threads: a sequence that fits preload_max_mb is decoded whole when the world is
//    made; otherwise decoded frames are kept in a small LRU cache (cache_frames) behind a
//    mutex and each recording frame is decoded once while the sensor scans it. Every const
//    function may be called from several threads. A cast is a look-up plus a few multiplies.
//  - Errors: with preloading or validate_frames (the default) every frame is decoded once when
//    the world is made, so a broken frame is a FormatError there and cast() never throws. Without it a broken
//    frame throws FormatError from the first call that needs it.

#include <filesystem>
#include <memory>

#include "fovea/core/scan_geometry.hpp"
#include "fovea/sensor/world.hpp"

namespace fovea::io {
class RangeSequenceReader;
}

namespace fovea::replay {

/// validate() throws ConfigError naming "replay.<field>" and its allowed range.
struct ReplayConfig {
  /// Neighbours whose ranges differ by more than this are not interpolated, metres, [0, 1000].
  double edge_jump_m = 0.15;
  /// Decoded frames kept in memory when the sequence is not preloaded, [1, 1000].
  int cache_frames = 4;
  /// Preload (with validate_frames, which decodes every frame anyway): when all decoded frames
  /// together (range and intensity as float, mask as byte) take at most this many MiB, they
  /// are decoded once in make_replay_world and kept; cast() is then a look-up without a lock or
  /// a decode (the replay sensor's fast path: about 70 MiB for 80 frames of 366 x 254).
  /// 0 never preloads. [0, 1e6], default 512.
  double preload_max_mb = 512.0;
  /// Decode every frame once in make_replay_world (see Errors above).
  bool validate_frames = true;
  void validate() const;
};

/// Opens a sequence folder for replay. Throws FormatError on a bad sequence, ConfigError on a
/// bad config.
std::shared_ptr<const sensor::World> make_replay_world(const std::filesystem::path& folder,
                                                       const ReplayConfig& config = {});

/// The scanner defaults for a recording: its field of view and centre and its frame rate,
/// everything else at `base` (TACO defaults): the sample budget per frame follows from the
/// sample rate. Throws
/// ConfigError (from ScannerConfig::validate) when the recording's frame rate gives no whole
/// number of samples per frame.
ScannerConfig scanner_for_world(const sensor::WorldInfo& info, ScannerConfig base = {});

}  // namespace fovea::replay
