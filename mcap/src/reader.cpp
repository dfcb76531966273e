#include "fovea/mcap/reader.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <set>

#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include "fovea/core/errors.hpp"
#include "records.hpp"

namespace fovea::mcap {
namespace {

constexpr std::uint64_t kMaxChunk = 1ull << 30;  // larger chunks are refused (memory)

std::uint32_t crc_of(std::span<const std::uint8_t> d) {
  std::uint32_t c = 0;
  std::size_t at = 0;
  while (at < d.size()) {
    const std::size_t n = std::min<std::size_t>(d.size() - at, 1u << 30);
    c = static_cast<std::uint32_t>(crc32(c, d.data() + at, static_cast<uInt>(n)));
    at += n;
  }
  return c;
}

std::string hex(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "%08x", v);
  return b;
}

/// Bounds-checked little-endian reads from one record's content.
class Cursor {
 public:
  Cursor(std::span<const std::uint8_t> d, const std::string& what) : d_(d), what_(what) {}
  template <typename T>
  T num() {
    T v;
    std::memcpy(&v, take(sizeof(T)).data(), sizeof(T));
    return v;
  }
  std::span<const std::uint8_t> take(std::uint64_t n) {
    if (n > d_.size() - at_) throw std::out_of_range(what_);
    auto s = d_.subspan(at_, static_cast<std::size_t>(n));
    at_ += static_cast<std::size_t>(n);
    return s;
  }
  std::string str() {
    const auto s = take(num<std::uint32_t>());
    return {reinterpret_cast<const char*>(s.data()), s.size()};
  }
  std::span<const std::uint8_t> rest() { return take(d_.size() - at_); }

 private:
  std::span<const std::uint8_t> d_;
  const std::string& what_;
  std::size_t at_ = 0;
};

const char* opcode_name(std::uint8_t op) {
  switch (op) {
    case detail::kHeader: return "Header";
    case detail::kFooter: return "Footer";
    case detail::kSchema: return "Schema";
    case detail::kChannel: return "Channel";
    case detail::kMessage: return "Message";
    case detail::kChunk: return "Chunk";
    case detail::kStatistics: return "Statistics";
    case detail::kChunkIndex: return "ChunkIndex";
    default: return "record";
  }
}

}  // namespace

McapReader::McapReader(const std::filesystem::path& path, ReaderOptions options)
    : name_(path.string()), options_(options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FormatError(name_, "cannot open");
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::size_t>(in.tellg());
  in.seekg(0);
  bytes_.resize(size);
  if (!in.read(reinterpret_cast<char*>(bytes_.data()), static_cast<std::streamsize>(size))) {
    throw FormatError(name_, "cannot read");
  }
  open();
}

McapReader::McapReader(std::vector<std::uint8_t> bytes, std::string name, ReaderOptions options)
    : name_(std::move(name)), bytes_(std::move(bytes)), options_(options) {
  open();
}

void McapReader::fail(const std::string& message) const { throw FormatError(name_, message); }

void McapReader::open() {
  constexpr std::size_t kFooterSize = 1 + 8 + 20;
  if (bytes_.size() < 8 || !std::equal(std::begin(detail::kMagic), std::end(detail::kMagic), bytes_.begin())) {
    fail("not an MCAP file (bad magic)");
  }
  // Header: the first record.
  try {
    Cursor c(std::span<const std::uint8_t>(bytes_).subspan(8), name_);
    if (c.num<std::uint8_t>() != detail::kHeader) fail("the first record is not a Header");
    const auto len = c.num<std::uint64_t>();
    Cursor h(c.take(len), name_);
    profile_ = h.str();
    library_ = h.str();
  } catch (const std::out_of_range&) {
    fail("truncated in the Header record");
  }
  const bool ends_with_magic =
      bytes_.size() >= 8 + 17 + kFooterSize + 8 &&
      std::equal(std::begin(detail::kMagic), std::end(detail::kMagic), bytes_.end() - 8);
  if (!ends_with_magic || bytes_[bytes_.size() - 8 - kFooterSize] != detail::kFooter) {
    if (!options_.allow_truncated) {
      fail(ends_with_magic ? "bad footer" : "truncated: no footer and closing magic (a recording "
                                            "that was not closed; `fovea info --recover` reads "
                                            "its complete chunks)");
    }
    truncated_ = true;
    data_end_ = bytes_.size();
    return;
  }
  const std::size_t footer_at = bytes_.size() - 8 - kFooterSize;
  Cursor f(std::span<const std::uint8_t>(bytes_).subspan(footer_at + 9, 20), name_);
  const auto summary_start = f.num<std::uint64_t>();
  const auto summary_offset_start = f.num<std::uint64_t>();
  const auto summary_crc = f.num<std::uint32_t>();
  data_end_ = footer_at;
  if (summary_start == 0) return;
  if (summary_start < 8 || summary_start > footer_at ||
      (summary_offset_start != 0 && (summary_offset_start < summary_start || summary_offset_start > footer_at))) {
    fail("footer: summary offsets outside the file");
  }
  if (summary_crc != 0) {
    const std::uint32_t actual =
        crc_of(std::span<const std::uint8_t>(bytes_).subspan(summary_start, footer_at + 9 + 16 - summary_start));
    if (actual != summary_crc) {
      fail("summary CRC mismatch (footer " + hex(summary_crc) + ", computed " + hex(actual) + ")");
    }
  }
  data_end_ = summary_start;
  has_summary_ = true;
  RecordingSummary stats;
  reading_summary_ = true;
  records(std::span<const std::uint8_t>(bytes_).subspan(summary_start, footer_at - summary_start), summary_start, false,
          nullptr, &stats);
  reading_summary_ = false;
  if (stats.from_statistics) statistics_ = stats;
}

void McapReader::records(std::span<const std::uint8_t> data, std::uint64_t base, bool in_chunk,
                         const std::function<void(const MessageView&)>* fn,
                         RecordingSummary* summary) {
  const char* where = in_chunk ? " in a chunk" : "";
  std::size_t at = 0;
  while (at < data.size()) {
    if (data.size() - at < 9) {
      if (truncated_ && !in_chunk) return;
      fail("truncated record at offset " + std::to_string(base + at) + where);
    }
    const std::uint8_t op = data[at];
    std::uint64_t len;
    std::memcpy(&len, data.data() + at + 1, 8);
    if (len > data.size() - at - 9) {
      if (truncated_ && !in_chunk) return;  // recovery: the last record was cut
      fail(std::string("truncated ") + opcode_name(op) + " record at offset " +
           std::to_string(base + at) + where + " (" + std::to_string(len) + " bytes declared, " +
           std::to_string(data.size() - at - 9) + " left)");
    }
    const auto content = data.subspan(at + 9, static_cast<std::size_t>(len));
    const std::string what = name_;
    try {
      Cursor c(content, what);
      switch (op) {
        case detail::kSchema: {
          SchemaInfo s;
          s.id = c.num<std::uint16_t>();
          s.name = c.str();
          s.encoding = c.str();
          s.data = c.str();
          if (s.id == 0) fail("Schema record with id 0");
          schemas_[s.id] = std::move(s);
          break;
        }
        case detail::kChannel: {
          ChannelInfo ch;
          ch.id = c.num<std::uint16_t>();
          ch.schema_id = c.num<std::uint16_t>();
          ch.topic = c.str();
          ch.message_encoding = c.str();
          c.take(c.num<std::uint32_t>());  // metadata
          channels_[ch.id] = std::move(ch);
          break;
        }
        case detail::kMessage: {
          if (!fn && !summary) break;
          MessageView m;
          const auto channel = c.num<std::uint16_t>();
          m.sequence = c.num<std::uint32_t>();
          m.log_time = c.num<std::uint64_t>();
          m.publish_time = c.num<std::uint64_t>();
          m.data = c.rest();
          const auto it = channels_.find(channel);
          if (it == channels_.end()) {
            fail("message on channel " + std::to_string(channel) + ", which no Channel record defines");
          }
          m.channel = &it->second;
          if (m.channel->schema_id != 0) {
            const auto s = schemas_.find(m.channel->schema_id);
            if (s == schemas_.end()) {
              fail("channel '" + m.channel->topic + "' names schema " +
                   std::to_string(m.channel->schema_id) + ", which no Schema record defines");
            }
            m.schema = &s->second;
          }
          if (summary) {
            if (summary->messages == 0 || m.log_time < summary->start_time) summary->start_time = m.log_time;
            if (summary->messages == 0 || m.log_time > summary->end_time) summary->end_time = m.log_time;
            ++summary->messages;
            ++summary->channel_messages[channel];
          }
          if (fn) (*fn)(m);
          break;
        }
        case detail::kChunk: {
          if (in_chunk) fail("a chunk inside a chunk");
          c.num<std::uint64_t>();
          c.num<std::uint64_t>();
          const auto size = c.num<std::uint64_t>();
          const auto expected_crc = c.num<std::uint32_t>();
          const std::string compression = c.str();
          const auto body = c.take(c.num<std::uint64_t>());
          const std::string chunk_at = " of the chunk at offset " + std::to_string(base + at);
          if (size > kMaxChunk) fail("chunk at offset " + std::to_string(base + at) + " is too large");
          std::vector<std::uint8_t> plain;
          if (compression.empty()) {
            if (body.size() != size) fail("uncompressed size" + chunk_at + " differs from its records");
          } else if (compression == "zstd") {
            const auto content_size = ZSTD_getFrameContentSize(body.data(), body.size());
            if (content_size != ZSTD_CONTENTSIZE_UNKNOWN && content_size != size) {
              fail("zstd: frame size differs from the uncompressed size" + chunk_at);
            }
            plain.resize(static_cast<std::size_t>(size));
            const auto n = ZSTD_decompress(plain.data(), plain.size(), body.data(), body.size());
            if (ZSTD_isError(n)) fail(std::string("zstd: ") + ZSTD_getErrorName(n) + chunk_at);
            if (n != size) fail("zstd: decompressed size differs" + chunk_at);
          } else if (compression == "lz4") {
            if (size > body.size() * 256 + 64) fail("lz4: uncompressed size impossible" + chunk_at);
            plain.resize(static_cast<std::size_t>(size));
            LZ4F_dctx* ctx = nullptr;
            if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) fail("lz4: no context");
            std::size_t out_at = 0, in_at = 0, ret = 1;
            while (in_at < body.size() && ret != 0) {
              std::size_t out_n = plain.size() - out_at, in_n = body.size() - in_at;
              ret = LZ4F_decompress(ctx, plain.data() + out_at, &out_n, body.data() + in_at, &in_n, nullptr);
              if (LZ4F_isError(ret)) {
                LZ4F_freeDecompressionContext(ctx);
                fail(std::string("lz4: ") + LZ4F_getErrorName(ret) + chunk_at);
              }
              out_at += out_n;
              in_at += in_n;
              if (in_n == 0 && out_n == 0) break;
            }
            LZ4F_freeDecompressionContext(ctx);
            if (ret != 0 || out_at != size) fail("lz4: truncated or wrong-sized frame" + chunk_at);
          } else {
            fail("unknown compression '" + compression + "'" + chunk_at);
          }
          const std::span<const std::uint8_t> records_data = compression.empty() ? body : std::span<const std::uint8_t>(plain);
          if (expected_crc != 0) {
            const std::uint32_t actual = crc_of(records_data);
            if (actual != expected_crc) {
              fail("chunk CRC mismatch" + chunk_at + " (recorded " + hex(expected_crc) +
                   ", computed " + hex(actual) + ")");
            }
          }
          if (summary && !summary->from_statistics) {
            ++summary->chunks;
            if (std::find(summary->compressions.begin(), summary->compressions.end(), compression) ==
                summary->compressions.end()) {
              summary->compressions.push_back(compression);
            }
          }
          records(records_data, 0, true, fn, summary);
          break;
        }
        case detail::kStatistics: {
          if (!summary || !reading_summary_) break;  // counts only from the summary section
          RecordingSummary s;
          s.from_statistics = true;
          s.messages = c.num<std::uint64_t>();
          c.num<std::uint16_t>();
          c.num<std::uint32_t>();
          c.num<std::uint32_t>();
          c.num<std::uint32_t>();
          s.chunks = c.num<std::uint32_t>();
          s.start_time = c.num<std::uint64_t>();
          s.end_time = c.num<std::uint64_t>();
          Cursor counts(c.take(c.num<std::uint32_t>()), what);
          try {
            for (;;) {
              const auto id = counts.num<std::uint16_t>();
              s.channel_messages[id] = counts.num<std::uint64_t>();
            }
          } catch (const std::out_of_range&) {
          }
          s.compressions = std::move(summary->compressions);
          *summary = std::move(s);
          break;
        }
        case detail::kChunkIndex: {
          if (!summary || !reading_summary_) break;
          c.take(8 * 4);
          c.take(c.num<std::uint32_t>());
          c.num<std::uint64_t>();
          const std::string compression = c.str();
          if (std::find(summary->compressions.begin(), summary->compressions.end(), compression) ==
              summary->compressions.end()) {
            summary->compressions.push_back(compression);
          }
          break;
        }
        case detail::kDataEnd: {
          if (in_chunk) fail("a DataEnd record inside a chunk");
          const auto expected = c.num<std::uint32_t>();
          if (expected != 0 && fn) {
            const std::uint32_t actual = crc_of(std::span<const std::uint8_t>(bytes_).subspan(0, base + at));
            if (actual != expected) {
              fail("data section CRC mismatch (DataEnd " + hex(expected) + ", computed " +
                   hex(actual) + ")");
            }
          }
          return;  // the data section ends here
        }
        case detail::kHeader:
          if (base + at != 8) fail("a second Header record at offset " + std::to_string(base + at));
          break;
        case detail::kFooter:
          return;
        default:
          break;  // message indexes, attachments, metadata, unknown opcodes: skipped
      }
    } catch (const std::out_of_range&) {
      fail(std::string(opcode_name(op)) + " record at offset " + std::to_string(base + at) + where +
           " is shorter than its fields");
    }
    at += 9 + static_cast<std::size_t>(len);
  }
}

void McapReader::scan(const std::function<void(const MessageView&)>* fn, RecordingSummary* summary) {
  records(std::span<const std::uint8_t>(bytes_).subspan(8, data_end_ - 8), 8, false, fn, summary);
}

void McapReader::read_messages(const std::function<void(const MessageView&)>& fn) { scan(&fn, nullptr); }

RecordingSummary McapReader::summary() {
  if (statistics_) {
    RecordingSummary s = *statistics_;
    return s;
  }
  RecordingSummary s;
  scan(nullptr, &s);
  return s;
}

}  // namespace fovea::mcap
