#pragma once
// Attention (paper Section 4, Figure 1): a uniform frame in, a saliency map out. Algorithms are
// chosen by name so new ones plug in without touching the loop. Each reports its own compute
// time per frame (SaliencyMap::compute_ms) against the paper's 50 ms budget.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "fovea/attention/background_model.hpp"
#include "fovea/core/frame.hpp"
#include "fovea/core/saliency.hpp"

namespace fovea::attention {

class Attention {
 public:
  virtual ~Attention() = default;
  virtual std::string_view name() const = 0;
  /// Processes the next uniform frame (frames arrive in time order; the frame carries its
  /// odometry, from which the algorithm takes the sensor's motion since the previous frame).
  /// Invalid pixels (frame.valid == 0) or missing cells neither update state nor count as
  /// salient. A frame whose size differs from the previous one resets the state.
  virtual SaliencyMap process(const Frame& frame) = 0;
  /// Forgets everything learnt.
  virtual void reset() = 0;
};

struct AttentionConfig {
  std::string algorithm = "background";  ///< one of attention_names()
  BackgroundModelConfig background;      ///< for "background"
  void validate() const;                 ///< throws ConfigError naming the field
};

/// Names accepted by make_attention, with a one-line description each.
struct AttentionAlgorithmInfo {
  std::string name;
  std::string description;
};
std::vector<AttentionAlgorithmInfo> attention_algorithms();

/// Throws ConfigError("attention.algorithm", ...) listing the valid names when unknown.
std::unique_ptr<Attention> make_attention(const AttentionConfig& config);

}  // namespace fovea::attention
