#pragma once
// MCAP's record opcodes and little-endian field encoding (mcap.dev/spec), shared by the writer
// and the reader.

#include <cstdint>
#include <cstring>
#include <string_view>
#include <vector>

namespace fovea::mcap::detail {

inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// Builds one record: opcode, uint64 length, content.
class Record {
 public:
  explicit Record(std::uint8_t opcode) : out_(9, 0) { out_[0] = opcode; }
  template <typename T>
  Record& num(T v) {
    const auto at = out_.size();
    out_.resize(at + sizeof(T));
    std::memcpy(out_.data() + at, &v, sizeof(T));
    return *this;
  }
  Record& str(std::string_view s) {
    num(static_cast<std::uint32_t>(s.size()));
    out_.insert(out_.end(), s.begin(), s.end());
    return *this;
  }
  Record& raw(const std::uint8_t* p, std::size_t n) {
    out_.insert(out_.end(), p, p + n);
    return *this;
  }
  /// Finishes the length field and returns the bytes.
  std::vector<std::uint8_t> done() {
    const std::uint64_t len = out_.size() - 9;
    std::memcpy(out_.data() + 1, &len, 8);
    return std::move(out_);
  }

 private:
  std::vector<std::uint8_t> out_;
};

}  // namespace fovea::mcap::detail
