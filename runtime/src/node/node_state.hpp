#pragma once
// What the node's three parts share (node.cpp composes them): the configuration, the counters
// and timings behind NodeStats, the sensor link's status, the steering settings, and the
// messages one part hands another. The fields below `mutex` are guarded by it (the duration
// recorders lock themselves); each part's own state lives in its class.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

#include "fovea/protocol/messages.hpp"
#include "fovea/runtime/node.hpp"
#include "fovea/runtime/user_input.hpp"
#include "link/connection.hpp"

namespace fovea::runtime::detail {

/// A uniform frame on its way from the sensor link to the attention worker.
struct AttentionJob {
  Frame frame;
  ScanGeometry geometry;
  std::uint64_t session = 0;
  Clock::time_point last_sample_received{};
  /// Zoom refinement (loop.refine.enabled): the zoomed frame received last before this one.
  std::optional<Frame> zoomed;
};

/// The plans of one uniform frame on their way from the attention worker to the sensor link.
struct OutgoingPlans {
  std::uint64_t session = 0;
  Clock::time_point last_sample{};
  std::uint64_t target = 0;  ///< the pipelined plan (the fallback with immediate steering)
  MirrorPlan plan;
  std::shared_ptr<protocol::RegionOfInterest> roi;
  std::optional<MirrorPlan> immediate;  ///< immediate steering: the candidate for target u + 1
  std::uint64_t immediate_target = 0;
  std::shared_ptr<protocol::RegionOfInterest> immediate_roi;
};

/// An assembled frame on its way from the sensor link to the client hub.
struct FrameItem {
  Frame frame;
  Clock::time_point ready{};
  protocol::InputState input;
};

/// The input state the clients are told of: `settings`, from input `id`, since `frame`.
protocol::InputState input_state_of(const SteeringSettings& settings, std::uint32_t id,
                                    std::uint64_t frame);

struct NodeShared {
  /// Validates `config` (ConfigError).
  explicit NodeShared(const NodeConfig& config);

  const NodeConfig config;
  std::atomic<bool> stopping{false};

  mutable std::mutex mutex;
  std::condition_variable cv;  ///< notified when `status` changes
  NodeStats counters;
  SensorLinkStatus status;
  std::uint64_t connect_failures = 0;
  std::optional<ScannerConfig> sensor_scanner;  ///< from the current sensor's hello
  int realtime_threads_asked = 0;
  // Steering: the client hub accepts input, the attention worker applies it.
  SteeringSettings startup;
  SteeringSettings accepted_settings;  ///< after every accepted input (what the next will edit)
  std::optional<std::pair<SteeringSettings, std::uint32_t>> pending;  ///< accepted, not applied
  SteeringSettings in_use;         ///< the attention worker's settings
  protocol::InputState in_force;   ///< what every frame sent reports

  DurationRecorder receiver_ms, attention_ms, planner_ms, control_cycle_ms, plan_latency_ms,
      plan_turnaround_ms, network_ms;

  template <class F>
  void locked(F&& f) {
    std::lock_guard lock(mutex);
    f();
  }

  /// Called first on each of the node's threads (NodeConfig::realtime_priority).
  void become_realtime(int priority);
  /// Calls the observer (NodeConfig::observer), which must not stop the loop when it throws.
  void observe(const NodeObservation& seen) noexcept;
};

}  // namespace fovea::runtime::detail
