#include "fovea/foxglove/send_queue.hpp"

#include "fovea/core/errors.hpp"

namespace fovea::foxglove {

void QueueLimits::validate() const {
  require_in_range("foxglove.queue.max_messages", static_cast<double>(max_messages), 1, 65536);
  require_in_range("foxglove.queue.max_bytes", static_cast<double>(max_bytes), 1024,
                   4294967296.0);
  require_in_range("foxglove.queue.max_texts", static_cast<double>(max_texts), 1, 65536);
}

SendQueue::PushResult SendQueue::push_data(DataMessage message) {
  PushResult r;
  const std::size_t size = message.bytes();
  if (size > limits_.max_bytes) {
    r.dropped = 1;
  } else {
    while (!data_.empty() &&
           (data_.size() + 1 > limits_.max_messages || bytes_ + size > limits_.max_bytes)) {
      bytes_ -= data_.front().bytes();
      data_.pop_front();
      ++r.dropped;
    }
    bytes_ += size;
    data_.push_back(std::move(message));
  }
  dropped_data_ += r.dropped;
  if (r.dropped > 0 && !in_episode_) {
    in_episode_ = true;
    r.warn = true;
  }
  return r;
}

bool SendQueue::push_text(std::string text) {
  if (texts_.size() >= limits_.max_texts) {
    ++dropped_texts_;
    return false;
  }
  texts_.push_back(std::move(text));
  return true;
}

std::optional<Outgoing> SendQueue::pop() {
  if (!texts_.empty()) {
    Outgoing out = std::move(texts_.front());
    texts_.pop_front();
    return out;
  }
  if (!data_.empty()) {
    bytes_ -= data_.front().bytes();
    Outgoing out = std::move(data_.front());
    data_.pop_front();
    return out;
  }
  in_episode_ = false;
  return std::nullopt;
}

}  // namespace fovea::foxglove
