#pragma once
// An MCAP recording (mcap.dev spec, version 0) in the ros2 profile: header profile "ros2",
// ros2msg/jsonschema schemas, cdr/json channels. The data section holds chunks only (schemas
// and channels go into the chunk where they are first needed, so each chunk a reader recovers
// is self-describing up to its channels), each followed by its message indexes; then the
// DataEnd record with the data section's CRC, the summary (schemas, channels, statistics,
// chunk indexes, summary offsets) and the footer.
//
// publish() only queues (thread-safe, never blocks on the disk): a writer thread fills chunks,
// compresses them and writes each one whole, so a process that dies leaves every chunk it has
// written complete and readable. Messages beyond the queue's byte bound are dropped and
// counted; advertisements are never dropped. close() (or the destructor) drains the queue and
// ends the file.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <variant>
#include <vector>

#include "fovea/ros/channel.hpp"

namespace fovea::mcap {

enum class Compression { none, zstd, lz4 };
const char* to_string(Compression c) noexcept;  ///< "", "zstd", "lz4" (MCAP's names)
/// "zstd", "lz4" or "none"; anything else throws ConfigError(field, ...).
Compression parse_compression(std::string_view name, const std::string& field = "compression");

struct WriterConfig {
  Compression compression = Compression::zstd;
  std::size_t chunk_size = 1 << 20;       ///< uncompressed bytes a chunk collects, [1 KiB, 1 GiB]
  double chunk_interval_s = 1.0;          ///< a chunk open this long is written, (0, 3600]
  std::size_t queue_bytes = 256u << 20;   ///< messages queued at most (bytes), [1 MiB, 16 GiB]
  int zstd_level = 1;                     ///< [1, 19]
  void validate() const;                  ///< throws ConfigError("record.<field>", ...)
};

struct WriterStats {
  std::uint64_t queued = 0;         ///< messages accepted by publish()
  std::uint64_t dropped = 0;        ///< messages refused, the queue being full
  std::uint64_t written = 0;        ///< messages in chunks written to the file
  std::uint64_t chunks = 0;
  std::uint64_t bytes = 0;          ///< file bytes written so far
  std::uint64_t uncompressed = 0;   ///< chunk record bytes before compression
};

class McapWriter final : public ros::ChannelSink {
 public:
  /// Creates (truncates) `path` and writes the magic and header. Throws ConfigError for a bad
  /// config, FormatError naming the file when it cannot be created.
  McapWriter(const std::filesystem::path& path, WriterConfig config = {});
  ~McapWriter() override;  ///< close(), errors logged to stderr
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  ros::ChannelId advertise(const ros::Channel& channel) override;
  void publish(ros::ChannelId channel, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
               std::span<const std::uint8_t> data) override;

  /// Drains the queue, writes the last chunk, the summary and the footer. Idempotent. Throws
  /// FormatError naming the file if any write failed (the file is then incomplete).
  void close();
  WriterStats stats() const;
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  struct ChannelItem {
    ros::ChannelId id;
    ros::Channel channel;
  };
  struct MessageItem {
    ros::ChannelId channel;
    std::uint64_t log_time, publish_time;
    std::vector<std::uint8_t> data;
  };
  using Item = std::variant<ChannelItem, MessageItem>;
  struct ChunkIndex {
    std::uint64_t start_time, end_time, offset, length, index_length, compressed, uncompressed;
    std::vector<std::pair<std::uint16_t, std::uint64_t>> index_offsets;
  };
  struct SchemaRecord {
    std::uint16_t id;
    std::string name, encoding, text;
  };

  void run();
  void add(const ChannelItem& item);
  void add(const MessageItem& item);
  void flush_chunk();
  void finish();
  void write(const std::vector<std::uint8_t>& bytes);

  std::filesystem::path path_;
  WriterConfig config_;
  std::FILE* file_ = nullptr;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Item> queue_;
  std::size_t queued_bytes_ = 0;
  bool stopping_ = false;
  bool closed_ = false;
  ros::ChannelId next_channel_ = 0;
  WriterStats stats_;
  std::string error_;  ///< first write error

  // Writer thread's state.
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;
  std::vector<SchemaRecord> schemas_;
  std::vector<std::pair<ros::ChannelId, std::uint16_t>> channel_schema_;  ///< id -> schema id
  std::vector<std::vector<std::uint8_t>> channel_records_;  ///< by channel id (summary copies)
  std::vector<std::uint8_t> chunk_;
  std::vector<std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;  ///< per channel
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0, chunk_messages_ = 0;
  std::chrono::steady_clock::time_point chunk_opened_;
  std::vector<std::uint32_t> sequence_;
  std::vector<std::uint64_t> channel_counts_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::uint64_t message_count_ = 0, message_start_ = 0, message_end_ = 0;

  std::thread thread_;  // last: starts after everything above is initialised
};

}  // namespace fovea::mcap
