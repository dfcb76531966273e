// `fovea node` (fovea/runtime/node.hpp): the composition of its three parts, each on its own
// thread: the sensor link (node/sensor_link.hpp, the receiver thread), the attention worker
// (node/attention_worker.hpp, the attention thread) and the client hub (node/client_hub.hpp,
// the client thread), sharing the counters and steering state of node/node_state.hpp.

#include "fovea/runtime/node.hpp"

#include <chrono>
#include <exception>

#include "fovea/core/errors.hpp"
#include "fovea/runtime/scheduling.hpp"
#include "node/attention_worker.hpp"
#include "node/client_hub.hpp"
#include "node/node_state.hpp"
#include "node/sensor_link.hpp"

namespace fovea::runtime {

void NodeConfig::validate() const {
  if (sensor.port == 0) throw ConfigError("node.sensor", "a sensor port is required");
  if (sensor.host.empty()) throw ConfigError("node.sensor", "a sensor host is required");
  require_in_range("node.plan_margin_ms", plan_margin_ms, 0.0, 1000.0);
  require_in_range("node.client_queue_frames", static_cast<double>(client_queue_frames), 1.0,
                   1024.0);
  require_in_range("node.attention_queue_frames", static_cast<double>(attention_queue_frames), 1.0,
                   64.0);
  require_in_half_open("node.reconnect_initial_s", reconnect_initial_s, 0.0, 60.0);
  require_in_range("node.reconnect_max_s", reconnect_max_s, reconnect_initial_s, 600.0);
  require_in_range("node.realtime_priority", static_cast<double>(realtime_priority), 0.0,
                   static_cast<double>(kMaxRealtimePriority));
  loop.validate();
}

namespace detail {

protocol::InputState input_state_of(const SteeringSettings& s, std::uint32_t id,
                                    std::uint64_t since) {
  protocol::InputState state;
  state.input_id = id;
  state.attention = s.attention.algorithm;
  state.heuristics = s.attention.background.heuristics;
  state.roi_active = s.roi_active;
  state.roi = s.roi;
  state.roi_frames_left = s.roi_frames;
  state.since_frame = since;
  return state;
}

NodeShared::NodeShared(const NodeConfig& cfg) : config((cfg.validate(), cfg)) {
  startup.attention = config.loop.attention;
  startup.planner = config.loop.planner;
  accepted_settings = startup;
  in_use = startup;
  in_force = input_state_of(startup, 0, 0);
}

void NodeShared::become_realtime(int priority) {
  if (priority == 0) return;
  const std::string why = make_current_thread_realtime(priority);
  locked([&] {
    if (++realtime_threads_asked == 1) counters.realtime = true;
    if (!why.empty()) {
      counters.realtime = false;
      if (counters.realtime_error.empty()) counters.realtime_error = why;
    }
  });
}

void NodeShared::observe(const NodeObservation& seen) noexcept {
  try {
    config.observer(seen);
  } catch (...) {
    // an observer's failure must not stop the loop (see NodeConfig::observer)
  }
}

}  // namespace detail

// Declared in the order they are built: each part knows the ones before it; the attention
// worker reaches the sensor link through `link`, which exists before start().
struct FoveationNode::Impl {
  explicit Impl(const NodeConfig& config)
      : shared(config),
        clients(shared),
        attention(shared, clients,
                  [this](detail::OutgoingPlans&& plans) { link.post_plans(std::move(plans)); }),
        link(shared, attention, clients) {}

  detail::NodeShared shared;
  detail::ClientHub clients;
  detail::AttentionWorker attention;
  detail::SensorLink link;
  bool started = false;
};

FoveationNode::FoveationNode(const NodeConfig& config) : impl_(std::make_unique<Impl>(config)) {}

FoveationNode::~FoveationNode() { stop(); }

std::uint16_t FoveationNode::port() const noexcept { return impl_->clients.port(); }

void FoveationNode::start() {
  if (impl_->started) return;
  impl_->started = true;
  // The deadline path (receiver, attention) at the priority asked, the clients one below.
  const int p = impl_->shared.config.realtime_priority;
  impl_->attention.start(p);
  impl_->clients.start(p > 0 ? std::max(1, p - 1) : 0);
  impl_->link.start(p);
}

void FoveationNode::stop() {
  if (!impl_ || impl_->shared.stopping.exchange(true)) return;
  impl_->attention.stop();
  if (impl_->started) {
    auto sensor_done = impl_->link.shut_down();
    auto clients_done = impl_->clients.shut_down();
    sensor_done.wait_for(std::chrono::seconds(2));
    clients_done.wait_for(std::chrono::seconds(2));
  }
  impl_->link.stop();
  impl_->clients.stop();
  impl_->shared.cv.notify_all();
}

bool FoveationNode::wait_connected(std::chrono::milliseconds timeout) {
  detail::NodeShared& s = impl_->shared;
  std::unique_lock lock(s.mutex);
  s.cv.wait_for(lock, timeout, [&s] {
    return s.status.connected || s.status.refused ||
           (s.status.connects == 0 && s.connect_failures > 0) || s.stopping;
  });
  return s.status.connected;
}

SensorLinkStatus FoveationNode::sensor_status() const {
  std::lock_guard lock(impl_->shared.mutex);
  return impl_->shared.status;
}

NodeStats FoveationNode::stats() const {
  const detail::NodeShared& sh = impl_->shared;
  NodeStats s;
  {
    std::lock_guard lock(sh.mutex);
    s = sh.counters;
    s.sensor = sh.status;
  }
  s.receiver_ms = sh.receiver_ms.summary();
  s.attention_ms = sh.attention_ms.summary();
  s.planner_ms = sh.planner_ms.summary();
  s.control_cycle_ms = sh.control_cycle_ms.summary();
  s.plan_latency_ms = sh.plan_latency_ms.summary();
  s.plan_turnaround_ms = sh.plan_turnaround_ms.summary();
  s.network_ms = sh.network_ms.summary();
  return s;
}

}  // namespace fovea::runtime
