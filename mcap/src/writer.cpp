#include "fovea/mcap/writer.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <iostream>

#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include "fovea/core/errors.hpp"
#include "records.hpp"

namespace fovea::mcap {

using detail::Record;

const char* to_string(Compression c) noexcept {
  switch (c) {
    case Compression::zstd: return "zstd";
    case Compression::lz4: return "lz4";
    default: return "";
  }
}

Compression parse_compression(std::string_view name, const std::string& field) {
  if (name == "zstd") return Compression::zstd;
  if (name == "lz4") return Compression::lz4;
  if (name == "none") return Compression::none;
  throw ConfigError(field, "'" + std::string(name) + "' is not one of zstd, lz4, none");
}

void WriterConfig::validate() const {
  require_in_range("record.chunk_size", static_cast<double>(chunk_size), 1024.0, 1073741824.0);
  require_in_half_open("record.chunk_interval_s", chunk_interval_s, 0.0, 3600.0);
  require_in_range("record.queue_bytes", static_cast<double>(queue_bytes), 1048576.0,
                   17179869184.0);
  require_in_range("record.zstd_level", zstd_level, 1, 19);
}

namespace {

std::uint32_t crc(std::uint32_t running, const std::uint8_t* p, std::size_t n) {
  // zlib's crc32 takes a uInt length: feed large buffers in pieces.
  while (n > 0) {
    const std::size_t piece = std::min<std::size_t>(n, 1u << 30);
    running = static_cast<std::uint32_t>(crc32(running, p, static_cast<uInt>(piece)));
    p += piece;
    n -= piece;
  }
  return running;
}

std::vector<std::uint8_t> compress(Compression c, const std::vector<std::uint8_t>& in, int level) {
  std::vector<std::uint8_t> out;
  if (c == Compression::zstd) {
    out.resize(ZSTD_compressBound(in.size()));
    const std::size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), level);
    if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n));
    out.resize(n);
  } else if (c == Compression::lz4) {
    LZ4F_preferences_t prefs{};
    prefs.frameInfo.contentSize = in.size();
    out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
    const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), &prefs);
    if (LZ4F_isError(n)) throw std::runtime_error(std::string("lz4: ") + LZ4F_getErrorName(n));
    out.resize(n);
  } else {
    out = in;
  }
  return out;
}

}  // namespace

McapWriter::McapWriter(const std::filesystem::path& path, WriterConfig config)
    : path_(path), config_(config) {
  config_.validate();
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw FormatError(path.string(), std::string("cannot create: ") + std::strerror(errno));
  write(std::vector<std::uint8_t>(std::begin(detail::kMagic), std::end(detail::kMagic)));
  write(Record(detail::kHeader).str("ros2").str("fovea").done());
  std::fflush(file_);
  thread_ = std::thread([this] { run(); });
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (const std::exception& e) {
    std::cerr << "mcap: " << e.what() << "\n";
  }
}

ros::ChannelId McapWriter::advertise(const ros::Channel& channel) {
  std::lock_guard lock(mutex_);
  if (next_channel_ == 0xFFFF) throw std::length_error("mcap: more than 65535 channels");
  const ros::ChannelId id = next_channel_++;
  queue_.push_back(ChannelItem{id, channel});
  wake_.notify_one();
  return id;
}

void McapWriter::publish(ros::ChannelId channel, std::uint64_t log_time_ns,
                         std::uint64_t publish_time_ns, std::span<const std::uint8_t> data) {
  std::lock_guard lock(mutex_);
  if (closed_ || stopping_ || channel >= next_channel_ ||
      queued_bytes_ + data.size() > config_.queue_bytes) {
    ++stats_.dropped;
    return;
  }
  queue_.push_back(MessageItem{channel, log_time_ns, publish_time_ns, {data.begin(), data.end()}});
  queued_bytes_ += data.size();
  ++stats_.queued;
  wake_.notify_one();
}

WriterStats McapWriter::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

void McapWriter::write(const std::vector<std::uint8_t>& bytes) {
  if (!error_.empty()) return;
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    std::lock_guard lock(mutex_);
    error_ = std::string("write failed: ") + std::strerror(errno);
    return;
  }
  data_crc_ = crc(data_crc_, bytes.data(), bytes.size());
  offset_ += bytes.size();
  std::lock_guard lock(mutex_);
  stats_.bytes = offset_;
}

void McapWriter::run() {
  const auto interval = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(config_.chunk_interval_s));
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait_for(lock, interval, [this] { return stopping_ || !queue_.empty(); });
    while (!queue_.empty()) {
      Item item = std::move(queue_.front());
      queue_.pop_front();
      if (auto* m = std::get_if<MessageItem>(&item)) queued_bytes_ -= m->data.size();
      lock.unlock();
      try {
        std::visit([this](const auto& i) { add(i); }, item);
      } catch (const std::exception& e) {
        std::lock_guard l(mutex_);
        if (error_.empty()) error_ = e.what();
      }
      lock.lock();
    }
    const bool stop = stopping_;
    lock.unlock();
    try {
      if (!chunk_.empty() && std::chrono::steady_clock::now() - chunk_opened_ >= interval) {
        flush_chunk();
      }
      if (stop) finish();
    } catch (const std::exception& e) {  // a compressor's error: the file ends incomplete
      std::lock_guard l(mutex_);
      if (error_.empty()) error_ = e.what();
    }
    if (stop) return;
    lock.lock();
  }
}

void McapWriter::add(const ChannelItem& item) {
  const ros::Channel& c = item.channel;
  std::uint16_t schema_id = 0;
  for (const SchemaRecord& s : schemas_) {
    if (s.name == c.schema_name && s.encoding == c.schema_encoding && s.text == c.schema) {
      schema_id = s.id;
    }
  }
  if (chunk_.empty()) chunk_opened_ = std::chrono::steady_clock::now();
  if (schema_id == 0 && !c.schema_name.empty()) {
    schema_id = static_cast<std::uint16_t>(schemas_.size() + 1);
    schemas_.push_back({schema_id, c.schema_name, c.schema_encoding, c.schema});
    Record r(detail::kSchema);
    r.num(schema_id).str(c.schema_name).str(c.schema_encoding).str(c.schema);
    const auto bytes = r.done();
    chunk_.insert(chunk_.end(), bytes.begin(), bytes.end());
  }
  Record r(detail::kChannel);
  r.num(static_cast<std::uint16_t>(item.id)).num(schema_id).str(c.topic).str(c.message_encoding);
  r.num(std::uint32_t{0});  // metadata: empty map
  const auto bytes = r.done();
  chunk_.insert(chunk_.end(), bytes.begin(), bytes.end());
  channel_records_.resize(item.id + 1);
  channel_records_[item.id] = bytes;
  sequence_.resize(item.id + 1, 0);
  channel_counts_.resize(item.id + 1, 0);
  chunk_index_.resize(item.id + 1);
}

void McapWriter::add(const MessageItem& m) {
  if (chunk_.empty()) chunk_opened_ = std::chrono::steady_clock::now();
  const bool first = chunk_messages_++ == 0;
  if (first || m.log_time < chunk_start_) chunk_start_ = m.log_time;
  if (first || m.log_time > chunk_end_) chunk_end_ = m.log_time;
  chunk_index_[m.channel].emplace_back(m.log_time, chunk_.size());
  Record r(detail::kMessage);
  r.num(static_cast<std::uint16_t>(m.channel)).num(sequence_[m.channel]++).num(m.log_time);
  r.num(m.publish_time).raw(m.data.data(), m.data.size());
  const auto bytes = r.done();
  chunk_.insert(chunk_.end(), bytes.begin(), bytes.end());
  if (message_count_ == 0 || m.log_time < message_start_) message_start_ = m.log_time;
  if (message_count_ == 0 || m.log_time > message_end_) message_end_ = m.log_time;
  ++message_count_;
  ++channel_counts_[m.channel];
  if (chunk_.size() >= config_.chunk_size) flush_chunk();
}

void McapWriter::flush_chunk() {
  if (chunk_.empty()) return;
  const std::uint32_t chunk_crc = crc(0, chunk_.data(), chunk_.size());
  const std::vector<std::uint8_t> body = compress(config_.compression, chunk_, config_.zstd_level);
  Record r(detail::kChunk);
  r.num(chunk_start_).num(chunk_end_).num(static_cast<std::uint64_t>(chunk_.size()));
  r.num(chunk_crc).str(to_string(config_.compression));
  r.num(static_cast<std::uint64_t>(body.size())).raw(body.data(), body.size());
  const auto record = r.done();
  ChunkIndex index{chunk_start_, chunk_end_, offset_, record.size(), 0, body.size(), chunk_.size(), {}};
  std::vector<std::uint8_t> indexes;
  std::uint64_t messages = 0;
  for (std::size_t c = 0; c < chunk_index_.size(); ++c) {
    auto& entries = chunk_index_[c];
    if (entries.empty()) continue;
    index.index_offsets.emplace_back(static_cast<std::uint16_t>(c),
                                     offset_ + record.size() + indexes.size());
    Record mi(detail::kMessageIndex);
    mi.num(static_cast<std::uint16_t>(c)).num(static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [t, off] : entries) mi.num(t).num(off);
    const auto bytes = mi.done();
    indexes.insert(indexes.end(), bytes.begin(), bytes.end());
    messages += entries.size();
    entries.clear();
  }
  index.index_length = indexes.size();
  write(record);
  write(indexes);
  std::fflush(file_);  // each chunk reaches the file whole
  chunk_indexes_.push_back(std::move(index));
  {
    std::lock_guard lock(mutex_);
    stats_.written += messages;
    ++stats_.chunks;
    stats_.uncompressed += chunk_.size();
  }
  chunk_.clear();
  chunk_start_ = chunk_end_ = 0;
  chunk_messages_ = 0;
}

void McapWriter::finish() {
  flush_chunk();
  write(Record(detail::kDataEnd).num(data_crc_).done());
  const std::uint64_t summary_start = offset_;
  std::uint32_t summary_crc = 0;
  auto summary_write = [&](const std::vector<std::uint8_t>& bytes) {
    summary_crc = crc(summary_crc, bytes.data(), bytes.size());
    write(bytes);
  };
  struct Group {
    std::uint8_t opcode;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](std::uint8_t opcode, const std::vector<std::vector<std::uint8_t>>& records) {
    if (records.empty()) return;
    const std::uint64_t start = offset_;
    for (const auto& rec : records) summary_write(rec);
    groups.push_back({opcode, start, offset_ - start});
  };
  std::vector<std::vector<std::uint8_t>> records;
  for (const SchemaRecord& s : schemas_) {
    records.push_back(Record(detail::kSchema).num(s.id).str(s.name).str(s.encoding).str(s.text).done());
  }
  group(detail::kSchema, records);
  records.clear();
  for (const auto& c : channel_records_) {
    if (!c.empty()) records.push_back(c);
  }
  group(detail::kChannel, records);
  records.clear();
  Record st(detail::kStatistics);
  st.num(message_count_).num(static_cast<std::uint16_t>(schemas_.size()));
  st.num(static_cast<std::uint32_t>(channel_records_.size())).num(std::uint32_t{0}).num(std::uint32_t{0});
  st.num(static_cast<std::uint32_t>(chunk_indexes_.size())).num(message_start_).num(message_end_);
  st.num(static_cast<std::uint32_t>(channel_counts_.size() * 10));
  for (std::size_t c = 0; c < channel_counts_.size(); ++c) {
    st.num(static_cast<std::uint16_t>(c)).num(channel_counts_[c]);
  }
  records.push_back(st.done());
  group(detail::kStatistics, records);
  records.clear();
  for (const ChunkIndex& ci : chunk_indexes_) {
    Record r(detail::kChunkIndex);
    r.num(ci.start_time).num(ci.end_time).num(ci.offset).num(ci.length);
    r.num(static_cast<std::uint32_t>(ci.index_offsets.size() * 10));
    for (const auto& [ch, off] : ci.index_offsets) r.num(ch).num(off);
    r.num(ci.index_length).str(to_string(config_.compression)).num(ci.compressed).num(ci.uncompressed);
    records.push_back(r.done());
  }
  group(detail::kChunkIndex, records);
  const std::uint64_t summary_offset_start = offset_;
  for (const Group& g : groups) {
    summary_write(Record(detail::kSummaryOffset).num(g.opcode).num(g.start).num(g.length).done());
  }
  // The footer's CRC covers the summary up to and including its summary_offset_start field.
  std::vector<std::uint8_t> footer = Record(detail::kFooter)
                                         .num(summary_start)
                                         .num(summary_offset_start)
                                         .num(std::uint32_t{0})
                                         .done();
  summary_crc = crc(summary_crc, footer.data(), footer.size() - 4);
  std::memcpy(footer.data() + footer.size() - 4, &summary_crc, 4);
  write(footer);
  write(std::vector<std::uint8_t>(std::begin(detail::kMagic), std::end(detail::kMagic)));
  if (std::fflush(file_) != 0) {
    std::lock_guard lock(mutex_);
    if (error_.empty()) error_ = std::string("write failed: ") + std::strerror(errno);
  }
}

void McapWriter::close() {
  {
    std::lock_guard lock(mutex_);
    if (closed_) return;
    closed_ = true;
    stopping_ = true;
  }
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
  const int rc = std::fclose(file_);
  file_ = nullptr;
  std::lock_guard lock(mutex_);
  if (error_.empty() && rc != 0) error_ = std::string("close failed: ") + std::strerror(errno);
  if (!error_.empty()) throw FormatError(path_.string(), error_);
}

}  // namespace fovea::mcap
