#pragma once
// The three engines in one process on ephemeral loopback ports, for the runtime tests.

#include <chrono>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "fovea/loop/evaluation.hpp"
#include "fovea/runtime/client.hpp"
#include "fovea/runtime/node.hpp"
#include "fovea/runtime/sensor_server.hpp"

namespace fovea::runtime::test {

using namespace std::chrono_literals;

/// The paper's static scene 0, as the sensor streams it.
inline std::unique_ptr<sensor::SampleSource> scene_source() {
  return loop::make_source(loop::resolve_source("0"));
}

inline SensorServerConfig sensor_config(double speed, std::uint64_t frames) {
  SensorServerConfig c;
  c.speed = speed;
  c.frames = frames;
  return c;
}

inline NodeConfig node_config(std::uint16_t sensor_port) {
  NodeConfig c;
  c.sensor = {"127.0.0.1", sensor_port};
  c.client_queue_frames = 64;
  c.plan_margin_ms = 0.5;
  c.reconnect_initial_s = 0.02;
  c.reconnect_max_s = 0.2;
  return c;
}

inline ClientConfig client_config(std::uint16_t node_port) {
  ClientConfig c;
  c.node = {"127.0.0.1", node_port};
  return c;
}

/// Polls `predicate` every 5 ms until true or `timeout`; returns its last value.
template <class F>
bool eventually(F&& predicate, std::chrono::milliseconds timeout = 5000ms) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (predicate()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return predicate();
}

/// Frames a client received, in order (copied on the client's thread).
struct FrameLog {
  std::mutex mutex;
  std::vector<protocol::RangeFrame> frames;
  std::function<void(const protocol::RangeFrame&)> callback() {
    return [this](const protocol::RangeFrame& f) {
      std::lock_guard lock(mutex);
      frames.push_back(f);
    };
  }
  std::vector<protocol::RangeFrame> snapshot() {
    std::lock_guard lock(mutex);
    return frames;
  }
};

}  // namespace fovea::runtime::test
