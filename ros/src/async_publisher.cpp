#include "fovea/ros/async_publisher.hpp"

#include <nlohmann/json.hpp>

#include "fovea/core/errors.hpp"

namespace fovea::ros {

AsyncFramePublisher::AsyncFramePublisher(ChannelSink& sink, PublisherConfig config,
                                         std::size_t queue_frames)
    : publisher_(sink, std::move(config)), capacity_(queue_frames) {
  require_in_range("publisher.queue_frames", static_cast<double>(queue_frames), 1, 1024);
  thread_ = std::thread([this] { run(); });
}

AsyncFramePublisher::~AsyncFramePublisher() { stop(); }

void AsyncFramePublisher::publish(const FrameEvent& event, std::uint64_t log_time_ns) {
  if (!event.frame || !event.geometry) return;
  {
    std::lock_guard lock(mutex_);
    if (stopping_ || queue_.size() >= capacity_) {
      ++stats_.dropped;
      return;
    }
  }
  // Copy outside the lock; a concurrent caller may fill the queue meanwhile (checked again).
  Owned owned{deep_copy(*event.frame), *event.geometry, std::nullopt, std::nullopt,
              event.plan_target, log_time_ns};
  if (event.saliency) {
    owned.saliency = *event.saliency;
    owned.saliency->saliency = event.saliency->saliency.clone();
  }
  if (event.plan) owned.plan = *event.plan;
  std::lock_guard lock(mutex_);
  if (stopping_ || queue_.size() >= capacity_) {
    ++stats_.dropped;
    return;
  }
  queue_.push_back(std::move(owned));
  ++stats_.events;
  wake_.notify_one();
}

void AsyncFramePublisher::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopping, all published
    Owned e = std::move(queue_.front());
    queue_.pop_front();
    lock.unlock();
    const std::uint64_t before = publisher_.published();
    publisher_.publish(FrameEvent{&e.frame, &e.geometry, e.saliency ? &*e.saliency : nullptr,
                                  e.plan ? &*e.plan : nullptr, e.plan_target},
                       e.log_time_ns);
    const std::uint64_t sent = publisher_.published() - before;
    lock.lock();
    stats_.messages += sent;
  }
}

void AsyncFramePublisher::publish_stats(const nlohmann::json& stats, std::uint64_t log_time_ns) {
  publisher_.publish_stats(stats, log_time_ns, log_time_ns);
  std::lock_guard lock(mutex_);
  ++stats_.messages;
}

void AsyncFramePublisher::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
}

AsyncFramePublisher::Stats AsyncFramePublisher::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace fovea::ros
