#pragma once
// Reads MCAP files (mcap.dev spec, version 0) from any writer: records, chunks (none, zstd,
// lz4), message indexes ignored, the summary's schemas, channels and statistics when present.
// Messages are read by a linear scan of the data section that checks every chunk's CRC and
// the data section's CRC. Every defect is a FormatError naming the file and what is wrong:
// a bad magic, a truncated file or record, a wrong CRC, an unknown compression, a message on
// an unknown channel. The whole file is read into memory. Not thread-safe.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace fovea::mcap {

struct ReaderOptions {
  /// Recovery: a file without its footer (a recording whose writer died) is read up to its
  /// last complete record instead of refused.
  bool allow_truncated = false;
};

struct SchemaInfo {
  std::uint16_t id = 0;
  std::string name, encoding;
  std::string data;  ///< the schema text
};

struct ChannelInfo {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  ///< 0: no schema
  std::string topic, message_encoding;
};

struct MessageView {
  const ChannelInfo* channel = nullptr;
  const SchemaInfo* schema = nullptr;  ///< null when the channel has none
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;  ///< nanoseconds
  std::span<const std::uint8_t> data;            ///< valid during the callback only
};

/// Counts and time span, from the summary's statistics when present, else from a scan.
struct RecordingSummary {
  bool from_statistics = false;
  std::uint64_t messages = 0;
  std::uint64_t start_time = 0, end_time = 0;  ///< log times, ns
  std::uint32_t chunks = 0;
  std::map<std::uint16_t, std::uint64_t> channel_messages;
  std::vector<std::string> compressions;  ///< distinct chunk compressions ("" = none)
};

class McapReader {
 public:
  /// Reads `path` and checks the magic at both ends, the footer and the summary's CRC.
  explicit McapReader(const std::filesystem::path& path, ReaderOptions options = {});
  /// The same from bytes in memory; `name` stands for the file in errors.
  McapReader(std::vector<std::uint8_t> bytes, std::string name, ReaderOptions options = {});

  const std::string& profile() const noexcept { return profile_; }
  const std::string& library() const noexcept { return library_; }
  bool has_summary() const noexcept { return has_summary_; }
  bool truncated() const noexcept { return truncated_; }  ///< allow_truncated and no footer
  /// Schemas and channels of the summary (after read_messages(): also those the scan found).
  const std::map<std::uint16_t, SchemaInfo>& schemas() const noexcept { return schemas_; }
  const std::map<std::uint16_t, ChannelInfo>& channels() const noexcept { return channels_; }

  /// Every message in file order; checks the CRCs on the way. `fn` may throw to stop.
  void read_messages(const std::function<void(const MessageView&)>& fn);
  RecordingSummary summary();

 private:
  void open();
  void scan(const std::function<void(const MessageView&)>* fn, RecordingSummary* summary);
  void records(std::span<const std::uint8_t> data, std::uint64_t base, bool in_chunk,
               const std::function<void(const MessageView&)>* fn, RecordingSummary* summary);
  [[noreturn]] void fail(const std::string& message) const;

  std::string name_;
  std::vector<std::uint8_t> bytes_;
  ReaderOptions options_;
  std::string profile_, library_;
  bool has_summary_ = false, truncated_ = false;
  bool reading_summary_ = false;  ///< Statistics and ChunkIndex records count only there
  std::uint64_t data_end_ = 0;  ///< where the linear scan stops (summary or footer start)
  std::map<std::uint16_t, SchemaInfo> schemas_;
  std::map<std::uint16_t, ChannelInfo> channels_;
  std::optional<RecordingSummary> statistics_;
};

}  // namespace fovea::mcap
