#pragma once
// One client's outgoing messages, bounded (the policy that keeps a slow client from slowing
// the loop). Control texts (serverInfo, advertise, status) go before data and are kept up to
// their own bound; data messages are bounded in count and bytes, and when a new one does not
// fit the oldest data are dropped to make room (a viewer wants the newest), counted. The first
// drop after the queue last ran empty asks for a status warning, so a client that stays slow
// is told once per episode, not once per message. Pure: no sockets, no threads, no clock.

#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "fovea/foxglove/protocol.hpp"

namespace fovea::foxglove {

struct QueueLimits {
  std::size_t max_messages = 64;          ///< data messages waiting, [1, 65536]
  std::size_t max_bytes = 64u << 20;      ///< their payload bytes, [1 KiB, 4 GiB]
  std::size_t max_texts = 256;            ///< control texts waiting, [1, 65536]
  void validate() const;                  ///< throws ConfigError("foxglove.queue.<field>")
};

/// A messageData: its header (per subscription) and the payload, shared by every client.
struct DataMessage {
  std::array<std::uint8_t, kMessageDataHeaderBytes> header{};
  std::shared_ptr<const std::vector<std::uint8_t>> payload;
  std::size_t bytes() const noexcept { return header.size() + (payload ? payload->size() : 0); }
};

using Outgoing = std::variant<std::string, DataMessage>;

class SendQueue {
 public:
  explicit SendQueue(QueueLimits limits = {}) : limits_(limits) {}

  struct PushResult {
    std::size_t dropped = 0;  ///< older data messages dropped to make room (or this one: 1)
    bool warn = false;        ///< the first drop of an episode: tell the client
  };
  /// Queues a data message. A message larger than max_bytes on its own is dropped itself.
  PushResult push_data(DataMessage message);
  /// Queues a control text; false (and not queued, counted) when max_texts are waiting.
  bool push_text(std::string text);

  /// The next message to write: texts first. nullopt when empty (which ends a drop episode).
  std::optional<Outgoing> pop();

  bool empty() const noexcept { return texts_.empty() && data_.empty(); }
  std::size_t data_messages() const noexcept { return data_.size(); }
  std::size_t data_bytes() const noexcept { return bytes_; }
  std::uint64_t dropped_data() const noexcept { return dropped_data_; }
  std::uint64_t dropped_texts() const noexcept { return dropped_texts_; }

 private:
  QueueLimits limits_;
  std::deque<std::string> texts_;
  std::deque<DataMessage> data_;
  std::size_t bytes_ = 0;
  std::uint64_t dropped_data_ = 0;
  std::uint64_t dropped_texts_ = 0;
  bool in_episode_ = false;
};

}  // namespace fovea::foxglove
