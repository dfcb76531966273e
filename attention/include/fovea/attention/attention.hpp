#pragma once
// Attention (paper Section 4, Figure 1): a uniform frame in, a saliency map out. Algorithms are
// chosen by name so new ones plug in without touching the loop. Each reports its own compute
// time per frame (SaliencyMap::compute_ms) against the paper's 50 ms budget.
//
// Thread safety: an Attention instance is not thread-safe; call it from one thread at a time.
// Distinct instances share nothing. Nothing here throws on the real-time path: bad frames are
// answered with a zero saliency map and counted by the implementation.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "fovea/attention/background_model.hpp"
#include "fovea/attention/completion.hpp"
#include "fovea/attention/task_attention.hpp"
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
  /// As process(), writing into `out` and reusing its buffers (no allocation once `out` has
  /// the frame's size). `out` must not share its saliency Mat with a map the caller still
  /// reads: it is overwritten in place. The default implementation assigns process(frame).
  virtual void process_into(const Frame& frame, SaliencyMap& out) { out = process(frame); }
  /// Forgets everything learnt.
  virtual void reset() = 0;
};

struct AttentionConfig {
  std::string algorithm = "background";  ///< one of attention_algorithms()' names
  BackgroundModelConfig background;      ///< for "background" and "background-mc"
  DepthEdgeConfig depth_edges;           ///< for "depth-edges"
  NormalsConfig normals;                 ///< for "normals"
  /// Surface completion after the algorithm (completion.hpp), any algorithm; off by default.
  CompletionConfig completion;
  /// Throws ConfigError("attention.algorithm", ...) for an unknown name, and the selected
  /// algorithm's own ConfigError ("attention.background.<field>", "attention.depth_edges.
  /// <field>", "attention.normals.<field>"), and ConfigError("attention.completion.<field>")
  /// when completion is on, for a bad parameter.
  void validate() const;
};

/// Names accepted by make_attention, with a one-line description each.
struct AttentionAlgorithmInfo {
  std::string name;
  std::string description;
};
std::vector<AttentionAlgorithmInfo> attention_algorithms();

/// Validates `config` and creates the named algorithm, followed by surface completion when
/// config.completion.enabled (name() is still the algorithm's; compute_ms includes it). Throws
/// ConfigError("attention.algorithm", ...) listing the valid names when unknown, or the
/// algorithm's ConfigError.
std::unique_ptr<Attention> make_attention(const AttentionConfig& config);

/// The task-driven algorithms (task_attention.hpp), as make_attention creates them; each
/// validates its configuration first (throws its ConfigError).
std::unique_ptr<Attention> make_depth_edge_attention(const DepthEdgeConfig& config);
std::unique_ptr<Attention> make_normals_attention(const NormalsConfig& config);

}  // namespace fovea::attention
