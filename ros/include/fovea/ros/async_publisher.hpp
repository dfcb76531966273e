#pragma once
// FramePublisher off the caller's thread: publish() copies the event into a bounded queue
// (dropping and counting when it is full) and one worker thread encodes and hands the messages
// to the sink. For callers on the real-time path (the node's observer, the loop's step).

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>

#include "fovea/ros/frame_publisher.hpp"

namespace fovea::ros {

class AsyncFramePublisher {
 public:
  /// Advertises on `sink` (which must outlive this) and starts the worker. queue_frames in
  /// [1, 1024] (ConfigError otherwise).
  AsyncFramePublisher(ChannelSink& sink, PublisherConfig config, std::size_t queue_frames = 16);
  ~AsyncFramePublisher();  ///< stop()
  AsyncFramePublisher(const AsyncFramePublisher&) = delete;
  AsyncFramePublisher& operator=(const AsyncFramePublisher&) = delete;

  /// Thread-safe, never waits for the worker: copies the event, or drops it when the queue is
  /// full. log_time_ns: wall clock when the step produced it.
  void publish(const FrameEvent& event, std::uint64_t log_time_ns);
  /// Publishes a JSON object on /fovea/stats at once (on the caller's thread; it is small).
  void publish_stats(const nlohmann::json& stats, std::uint64_t log_time_ns);
  /// Publishes what is queued, then joins the worker. Idempotent.
  void stop();

  struct Stats {
    std::uint64_t events = 0;   ///< accepted
    std::uint64_t dropped = 0;  ///< refused, the queue being full
    std::uint64_t messages = 0; ///< handed to the sink
  };
  Stats stats() const;

 private:
  struct Owned {
    Frame frame;
    ScanGeometry geometry;
    std::optional<SaliencyMap> saliency;
    std::optional<planner::PlanResult> plan;
    std::uint64_t plan_target = 0;
    std::uint64_t log_time_ns = 0;
  };
  void run();

  FramePublisher publisher_;
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Owned> queue_;
  bool stopping_ = false;
  Stats stats_;
  std::thread thread_;
};

}  // namespace fovea::ros
