#pragma once
// The "background" attention algorithm's diagnostic face: what make_attention("background")
// returns, seen through an interface that also exposes its counters and a snapshot of the
// learnt model (as MOG2's getBackgroundImage does). The implementation is private
// (attention/src/background_attention.cpp); the algorithm is described in background_model.hpp
// and in the paper's Section 4.
//
// Per-pixel state and the odometry. The model's pixel (row i, column j) looks along
// ray(col_azimuth_rad[j], row_elevation_rad[i]) in sensor axes. frame.odometry is
// world_from_sensor at the frame's mid time; the sensor's motion between two processed frames
// is current_from_previous = current^-1 * previous. A frame without odometry, or whose pose is
// not a valid rigid transform (is_valid_pose false: NaN, scaled rotation), skips step 2, and so
// does the frame after it (its previous pose is unknown); invalid poses are counted.
//
// Reset. A frame whose grid differs from the previous processed frame (size, or any row
// elevation / column azimuth by more than 1e-9 rad) resets the model first: its pixels no
// longer look where the model learnt them. reset() does the same on request; counters are kept.
//
// Malformed frames (valid, missing or angle vectors whose sizes do not match range_m; a
// non-finite angle; an empty range_m) are rejected without touching the state: the answer is a zero
// saliency map of range_m's size, and the frame is counted.
//
// Thread safety: not thread-safe (one thread at a time). Allocation: the model and its scratch
// are allocated on the first frame (and on a grid change); afterwards process_into() allocates
// nothing (step 5 labels with ComponentLabeller, whose buffers grow only when a frame has more
// components than any before; tests/attention/test_allocation.cpp counts). process()
// allocates the map it returns. The algorithm owns no threads.

#include <cstdint>
#include <memory>
#include <string_view>

#include <opencv2/core.hpp>

#include "fovea/attention/attention.hpp"
#include "fovea/attention/background_model.hpp"

namespace fovea::attention {

/// Pixel counts of the last processed frame, by what the algorithm decided (steps in
/// background_model.hpp). Every count is of valid pixels.
struct BackgroundFrameCounts {
  int valid = 0;                ///< valid pixels (valid != 0, not missing, finite range > 0)
  int learnt = 0;               ///< valid pixels without a model yet: learnt, never candidates
  int candidates = 0;           ///< step 1: deviating from the model
  int camera_motion = 0;        ///< step 2: candidates explained by the odometry (relearnt at once)
  int neighbourhood = 0;        ///< step 2: of camera_motion, those explained only by a model
                                ///< pixel in the window around them (step 2's neighbourhood test)
  int edge_matches = 0;         ///< step 2 (motion compensation, still sensor): candidates
                                ///< matching a neighbour's model across a moved depth edge (held)
  int foreground = 0;           ///< step 3: candidates closer than the model (both sides when
                                ///< heuristics are off)
  int farther = 0;              ///< step 3: candidates farther than the model (relearnt fast)
  int receding = 0;             ///< step 3, warped frames: farther candidates on a surface that
                                ///< stands in front of what is beside it (an object moving
                                ///< away): accepted, not in `farther`
  int approaching = 0;          ///< step 6 (motion compensation): matches closer than their
                                ///< model on 3 frames in a row (or, on a sensor in place, after
                                ///< being accepted), second-frame ones next to a candidate and,
                                ///< on a sensor in place, holes between candidates: closer
                                ///< candidates, in `foreground`
  int approach_resumed = 0;     ///< of them, candidates only step 2's tolerance explained on a
                                ///< pixel accepted on the previous frame
  int accepted = 0;             ///< step 5: foreground pixels in accepted components (salient)
  int noise = 0;                ///< step 5: foreground pixels in too small components
  int misclassified = 0;        ///< step 5: foreground pixels in too large or too thin (fill)
                                ///< components, and slivers
  int slivers = 0;              ///< step 5: of misclassified, pixels on runs narrower than
                                ///< min_component_cols (or too short on a warped frame)
  int slivers_attached = 0;     ///< step 5: of accepted, sliver pixels that hang on an accepted
                                ///< component
  int accepted_components = 0;  ///< step 5: number of accepted components (0 without filter)
  bool odometry_used = false;   ///< step 2 ran on this frame
  int search_cols = 0;          ///< step 2: the largest window half-width used on this frame
  int search_rows = 0;          ///< step 2: the largest window half-height used on this frame
  bool scene_motion = false;    ///< step 4 fired on this frame
  bool scene_motion_compact = false;  ///< step 4 (motion compensation): over the share, but
                                      ///< the candidates fill one span of azimuth: not fired
  // Motion compensation (motion_compensation on, with odometry):
  bool compensated = false;            ///< the model is in this frame's viewpoint (warped, or
                                       ///< the sensor was still)
  bool warped = false;                 ///< the model was warped (the sensor moved)
  bool compensation_rejected = false;  ///< the image contradicted the odometry: not warped
  int warp_uncovered = 0;              ///< grid pixels the warp left without a model
  int warp_cracks = 0;                 ///< grid pixels the warp filled from a neighbour
  int matches_warped = 0;              ///< valid pixels matching the warped model (the check)
  int matches_unwarped = 0;            ///< valid pixels matching the unwarped model
};

/// Counters since construction (reset() keeps them).
struct BackgroundModelStats {
  std::uint64_t frames = 0;                        ///< frames processed (malformed ones excluded)
  std::uint64_t model_resets = 0;                  ///< grid changes that reset the model
  std::uint64_t scene_motion_events = 0;           ///< frames on which step 4 fired
  std::uint64_t invalid_odometry_frames = 0;       ///< frames whose odometry pose was not valid
  std::uint64_t malformed_frames = 0;              ///< frames rejected as malformed
  std::uint64_t compensated_frames = 0;            ///< frames whose model was warped (motion comp.)
  std::uint64_t compensation_rejected_frames = 0;  ///< frames whose odometry the image rejected
  std::uint64_t compensation_unavailable_frames = 0;  ///< grids the warp cannot map (angles
                                                      ///< not strictly monotonic): not warped
  BackgroundFrameCounts last;                         ///< the last processed frame
  /// The row kernels' build in use ("avx512", "avx2" or "baseline"; see
  /// BackgroundModelConfig::kernels).
  std::string_view kernels = "baseline";
};

class BackgroundAttention : public Attention {
 public:
  virtual BackgroundModelStats stats() const = 0;
  /// Copy of the model's mean range, metres, on the last frame's grid; 0 where the pixel has
  /// never been valid. Empty before the first frame. Allocates (diagnostics, tests, viz).
  virtual cv::Mat1f background_range_m() const = 0;
  /// Copy of the model's standard deviation (not floored), metres; 0 where no model.
  virtual cv::Mat1f background_sigma_m() const = 0;
};

/// Validates `config` (throws its ConfigError) and creates the algorithm make_attention
/// creates for "background" (or "background-mc" when config.motion_compensation is on; name()
/// says which), with its diagnostic interface.
std::unique_ptr<BackgroundAttention> make_background_attention(const BackgroundModelConfig& config);

}  // namespace fovea::attention
