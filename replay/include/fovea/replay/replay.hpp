#pragma once
// Range-sequence replay as a sensor::World: during sensor frame k the scanner samples
// recording frame k (the last frame is held beyond the end) at the commanded angles. Values are interpolated
// bilinearly between the four neighbouring pixels only when their ranges agree (within
// `edge_jump_m`); across a depth edge the nearest pixel is taken, so no range is smeared
// between foreground and background. Ground truth is taken from the nearest pixel's mask.

#include <filesystem>
#include <memory>

#include "fovea/core/scan_geometry.hpp"
#include "fovea/sensor/world.hpp"

namespace fovea::io {
class RangeSequenceReader;
}

namespace fovea::replay {

struct ReplayConfig {
  double edge_jump_m = 0.15;  ///< neighbours further apart than this are not interpolated
  void validate() const;
};

/// Opens a sequence folder for replay. Throws FormatError on a bad sequence.
std::shared_ptr<const sensor::World> make_replay_world(const std::filesystem::path& folder,
                                                       const ReplayConfig& config = {});

/// The scanner defaults for a recording: its field of view and frame rate, everything else at
/// `base` (TACO defaults): the sample budget per frame follows from the sample rate. Throws
/// ConfigError (from ScannerConfig::validate) when the recording's frame rate gives no whole
/// number of samples per frame.
ScannerConfig scanner_for_world(const sensor::WorldInfo& info, ScannerConfig base = {});

}  // namespace fovea::replay
