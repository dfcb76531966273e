#pragma once
// Peers: OpenCV's background subtractors behind fovea's Attention interface, so that they run
// on the same range frames as fovea's background model and are scored by the same metrics.
// A peer's foreground mask is its saliency: 1 where the subtractor says foreground
// (mask value 255), 0 elsewhere, shadows (MOG2 / KNN mask value 127) counted as not moving.
//
// Algorithms (peer_algorithms() lists those built in):
//   mog2        cv::createBackgroundSubtractorMOG2() with OpenCV's defaults
//               (history 500, varThreshold 16, detectShadows true)
//   mog2-range  MOG2 with what is specific to range data changed and nothing else:
//               varThreshold = match_sigmas^2, varInit / varMin / varMax = (initial_sigma_m)^2
//               / (min_sigma_m)^2 / (5 initial_sigma_m)^2 converted to input units (the range
//               noise model), no shadows (a range image has none); history = history_frames
//               (default OpenCV's 500)
//   knn         cv::createBackgroundSubtractorKNN() with OpenCV's defaults
//               (history 500, dist2Threshold 400, detectShadows true)
//   knn-range   KNN likewise: dist2Threshold = d^2, d = match_sigmas min_sigma_m in input
//               units but at least 1.5 units (its input is 8-bit, see below: a pixel whose
//               noise straddles a quantisation step must still match itself), no shadows;
//               history = history_frames (default OpenCV's 500)
//   mog         cv::bgsegm::createBackgroundSubtractorMOG() defaults (history 200, 5 mixtures,
//               background ratio 0.7, noise sigma auto)           [needs opencv_contrib]
//   cnt         cv::bgsegm::createBackgroundSubtractorCNT() defaults (min stability 15,
//               use history, max stability 900)                    [needs opencv_contrib]
//   gsoc        cv::bgsegm::createBackgroundSubtractorGSOC() defaults (no motion
//               compensation, 20 samples, ...)                      [needs opencv_contrib]
// Every subtractor learns with its automatic learning rate (apply(..., -1)).
//
// Range conversion (what each subtractor is given). OpenCV's defaults are tuned for 8-bit
// image values (0..255), so every input keeps that value scale: one unit is
// max_range_m / 255 metres (7.8 cm at the default 20 m), and a default parameter means what
// OpenCV meant it to mean for an image whose full scale is the sensor's range. Near is bright:
// v = (max_range_m - range_m) * 255 / max_range_m, 0 at and beyond max range. (Far-is-bright
// would hand the peers a handicap: MOG2's and KNN's shadow test calls a pixel whose value drops
// to between 0.5 and 1 of the background's a shadow, so an object closer than the wall but
// more than half its distance would be "shadow"; near-is-bright makes their shadows pixels
// farther than the background, which fovea also does not call moving.)
//   mog2, mog2-range: CV_32FC1, v as above (float, no quantisation).
//   knn, knn-range: CV_8UC1 as mog and cnt below. OpenCV 4.6's KNN accepts CV_32F without
//       complaint but then reads each pixel's bytes as 8-bit values (measured: half of a static
//       noisy float wall is "foreground" for ever), so it is given 8-bit.
//   gsoc: CV_32FC1, v / 255, in [0, 1] (GSOC's 8-bit input is divided by 255 internally:
//       the same scale without quantisation).
//   mog, cnt (and knn): CV_8UC1, saturate(round(v)) (they accept only 8-bit input; a unit is
//       7.8 cm at 20 m, six times the 12 mm range noise).
// The tuned variants' thresholds, given in metres in PeerConfig, are converted to these units.
//
// Invalid pixels. A pixel is usable when frame.valid != 0 and (frame.missing empty or 0) and
// its range is finite and > 0. A subtractor cannot be told to skip a pixel, so an unusable
// pixel is given the last usable range seen at that pixel (max range before the first one):
// dropouts and no-returns do not look like motion to it. An unusable pixel's saliency is always 0.
//
// Malformed frames (valid / missing / angle vectors not matching range_m's size, empty
// range_m) are answered with a zero map of range_m's size and counted; last_error() says what
// was wrong. A frame of another size than the previous one restarts the subtractor (as fovea's
// attention resets on a grid change). Peers ignore odometry (OpenCV's subtractors have no
// notion of it; GSOC's own camera-motion compensation is off by default and stays off).
//
// Thread safety: one thread at a time per instance. OpenCV may run MOG2, KNN and CNT's rows on
// its own thread pool; benchmarks call cv::setNumThreads(1) for single-thread figures.
// Allocation: OpenCV's subtractors allocate inside apply() (GSOC, KNN, CNT do per frame);
// the wrapper's own buffers are reused after the first frame.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fovea/attention/attention.hpp"

namespace fovea::peers {

struct PeerConfig {
  std::string algorithm = "mog2";  ///< one of peer_algorithms()' names
  /// Range mapped to the top of the 8-bit value scale (see the file comment), metres,
  /// (0, 1000]. Default: the simulated scanner's max range.
  double max_range_m = 20.0;
  // The "-range" variants: the range noise model (defaults: fovea's background model's) and
  // the history (default: OpenCV's).
  double history_frames = 500.0;  ///< frames of history, [1, 100000]
  double match_sigmas = 3.0;      ///< deviation (in sigmas) that is foreground, (0, 20]
  double min_sigma_m = 0.02;      ///< smallest model standard deviation, metres, (0, 10]
  double initial_sigma_m = 0.10;  ///< a new model's standard deviation, metres, (0, 10]
  /// Throws ConfigError naming "peers.<field>" and its allowed range, or "peers.algorithm"
  /// listing the valid names (also when the algorithm needs opencv_contrib and it is absent).
  void validate() const;
};

struct PeerAlgorithmInfo {
  std::string name;
  std::string description;  ///< the OpenCV call and its parameters, the input type
};
/// The algorithms built into this binary (mog, cnt and gsoc only with opencv_contrib's bgsegm).
std::vector<PeerAlgorithmInfo> peer_algorithms();

/// Counters since construction (reset() keeps them).
struct PeerStats {
  std::uint64_t frames = 0;            ///< frames given to the subtractor
  std::uint64_t malformed_frames = 0;  ///< frames rejected as malformed
  std::uint64_t restarts = 0;          ///< subtractor restarts on a size change or reset()
  std::string last_error;              ///< why the last malformed frame was rejected
};

/// An OpenCV subtractor as Attention. process() / process_into() never throw on data
/// (OpenCV exceptions from the subtractor are caught, counted as malformed, and answered with
/// a zero map). SaliencyMap::compute_ms is the wall time of the whole call (conversion
/// included), steady_clock.
class PeerAttention : public attention::Attention {
 public:
  virtual PeerStats stats() const = 0;
};

/// Validates `config` and creates the peer. Throws ConfigError (see PeerConfig::validate).
std::unique_ptr<PeerAttention> make_peer(const PeerConfig& config);

}  // namespace fovea::peers
