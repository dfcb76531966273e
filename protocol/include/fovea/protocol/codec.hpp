#pragma once
// Encoding and decoding of fovea's wire messages (docs/protocol.md).
//
// Frame layout, all integers little-endian:
//   offset size field
//    0     4    magic           0x41564F46 ("FOVA" in byte order)
//    4     1    version         kProtocolVersion
//    5     1    type            MessageType
//    6     2    flags           0 (reserved)
//    8     4    payload_length  bytes after the header, <= the type's limit
//   12     4    payload_crc     CRC32 (IEEE 802.3, zlib's crc32) of the payload
//   16     4    header_crc      CRC32 of bytes 0..15
//   20     ...  payload
//
// The decoder is pure and total: it never throws on input bytes, never reads out of bounds and
// never allocates more than the limits allow; it returns a message or a DecodeError saying what
// was wrong. StreamDecoder applies the recovery policy of docs/protocol.md:
//   - bytes that are not a header (bad magic): skipped up to the next magic (resynchronised),
//     reported as one bad_magic error when the run ends at the next magic;
//   - a header that fails its CRC, or has an unknown type or nonzero flags: reported, then
//     skipped from the byte after its magic to the next magic (silently: same error);
//   - a payload whose CRC does not match: the header is not trusted either; resynchronised from
//     the byte after its magic;
//   - a payload that is intact but malformed (a field out of range, a count that disagrees with
//     the length): that message is skipped, reported, and decoding goes on after it;
//   - another protocol version, or a length above the type's limit in a verified header: fatal,
//     the connection must be closed (nothing after it can be trusted or buffered).
// Thread safety: free functions are reentrant; a StreamDecoder belongs to one thread.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "fovea/protocol/messages.hpp"

namespace fovea::protocol {

constexpr std::uint32_t kMagic = 0x41564F46u;  ///< bytes 'F' 'O' 'V' 'A'
constexpr std::size_t kHeaderBytes = 20;
/// Bytes of one sample on the wire (see docs/protocol.md, sample_batch).
constexpr std::size_t kSampleBytes = 31;

/// Size limits the decoder enforces. The defaults are what fovea's programs use; both peers
/// must agree (a sender never exceeds them: encode() refuses to).
struct Limits {
  std::uint32_t max_string_bytes = 1024;  ///< any string field
  std::uint32_t max_plan_lines = 65535;   ///< lines of a plan, rows of a frame
  std::uint32_t max_columns = 20000;      ///< columns of a frame (receiver.width's limit)
  std::uint32_t max_cells = 4u << 20;     ///< rows x columns of a frame or saliency map
  std::uint32_t max_samples_per_batch = 65536;
  std::uint32_t max_parameters = 64;             ///< of a user input
  std::uint32_t max_regions = 256;               ///< of a region-of-interest message
  std::uint32_t max_control_payload = 1u << 20;  ///< hello, plan, ack, input... messages
  std::uint32_t max_image_payload = 64u << 20;   ///< range_frame, saliency
  /// The largest payload_length accepted for `type` (0 for an unknown type).
  std::uint32_t max_payload(MessageType type) const noexcept;
};

enum class DecodeErrorCode : std::uint8_t {
  bad_magic = 1,        ///< bytes that do not start a header (skipped)
  bad_header_crc,       ///< header corrupted
  unsupported_version,  ///< fatal
  unknown_type,
  bad_flags,
  oversized,        ///< payload_length above the type's limit: fatal
  bad_payload_crc,  ///< payload corrupted
  truncated,        ///< payload shorter than its fields
  trailing_bytes,   ///< payload longer than its fields
  bad_field,        ///< a field out of its range
  limit_exceeded,   ///< a count above its limit
};
const char* to_string(DecodeErrorCode code) noexcept;

struct DecodeError {
  DecodeErrorCode code = DecodeErrorCode::bad_field;
  std::string reason;  ///< e.g. "sample_batch: sample 3: valid sample with range -1"
};

/// A decoded message or why there is none.
struct DecodeResult {
  std::optional<Message> message;
  DecodeError error;  ///< meaningful when !message
  bool ok() const noexcept { return message.has_value(); }
};

/// A parsed (not yet payload-checked) header.
struct Header {
  std::uint8_t version = kProtocolVersion;
  MessageType type = MessageType::sensor_hello;
  std::uint16_t flags = 0;
  std::uint32_t payload_length = 0;
  std::uint32_t payload_crc = 0;
};

/// CRC32 (zlib) of `bytes`.
std::uint32_t crc32(std::span<const std::uint8_t> bytes) noexcept;

/// Appends the framed message (header + payload) to `out`. Returns false and leaves `out`
/// as it was when the message breaks a limit (a string too long, too many samples, ...);
/// `why`, when given, then says which. Does not validate values (decode does).
bool encode(const Message& message, std::vector<std::uint8_t>& out, const Limits& limits = {},
            std::string* why = nullptr);
/// The framed message; throws std::invalid_argument when it breaks a limit (setup paths and
/// tests; the real-time paths use the overload above).
std::vector<std::uint8_t> encode(const Message& message, const Limits& limits = {});

/// A range frame toward many clients. Its payload starts with the two per-client fields
/// (dropped_for_client, ready_ns; 16 bytes); everything after them is the same for every
/// client, so it is encoded once (`tail`, with its CRC) and each client gets only its own
/// header + prefix (range_frame_prefix), sent before the shared tail (scatter-gather write).
struct SharedRangeFrame {
  std::vector<std::uint8_t> tail;  ///< payload bytes after the 16-byte prefix
  std::uint32_t tail_crc = 0;      ///< CRC32 of `tail`
};
constexpr std::size_t kRangeFramePrefixBytes = kHeaderBytes + 16;
/// Encodes the shared part of `message` (its dropped_for_client and ready_ns are ignored).
/// Returns false (with `why`) when it breaks a limit.
bool encode_range_frame_tail(const RangeFrame& message, SharedRangeFrame& out,
                             const Limits& limits = {}, std::string* why = nullptr);
/// Header + prefix such that prefix followed by shared.tail is exactly what encode() gives for
/// the message with these two fields.
std::array<std::uint8_t, kRangeFramePrefixBytes> range_frame_prefix(
    const SharedRangeFrame& shared, std::uint64_t dropped_for_client, std::uint64_t ready_ns);

/// Parses and checks the 20-byte header at the start of `bytes` (magic, header CRC, version,
/// type, flags, length limit). `bytes` must hold at least kHeaderBytes.
struct HeaderResult {
  std::optional<Header> header;
  DecodeError error;
};
HeaderResult parse_header(std::span<const std::uint8_t> bytes, const Limits& limits = {});

/// Decodes a payload of the given type (no header); checks every field.
DecodeResult decode_payload(MessageType type, std::span<const std::uint8_t> payload,
                            const Limits& limits = {});

/// Decodes exactly one framed message: header, payload CRC, payload; `bytes` must hold the
/// whole frame and nothing after it (trailing_bytes otherwise; truncated when shorter).
DecodeResult decode(std::span<const std::uint8_t> bytes, const Limits& limits = {});

/// Feeds arbitrary chunks of a byte stream, takes out messages (see the file comment for the
/// recovery policy). Memory is bounded by the largest payload limit plus one header.
class StreamDecoder {
 public:
  explicit StreamDecoder(const Limits& limits = {});

  /// Appends bytes (copied). Bytes fed after a fatal error are ignored.
  void feed(std::span<const std::uint8_t> bytes);

  struct Event {
    enum class Kind { need_more, message, error, fatal };
    Kind kind = Kind::need_more;
    std::optional<Message> message;  ///< kind == message
    DecodeError error;               ///< kind == error or fatal
  };
  /// The next event. Call until need_more (feed more then) or fatal (close the connection;
  /// every later call returns the same fatal error).
  Event next();

  /// Forgets buffered bytes and a fatal state (a new connection).
  void reset();

  std::uint64_t messages() const noexcept { return messages_; }
  std::uint64_t errors() const noexcept { return errors_; }  ///< error and fatal events
  std::uint64_t bytes_skipped() const noexcept { return skipped_; }
  std::size_t buffered() const noexcept { return buffer_.size() - begin_; }
  bool failed() const noexcept { return fatal_.has_value(); }

 private:
  /// Drops bytes before the next magic at or after begin_ + from; returns bytes dropped.
  std::size_t skip_to_magic(std::size_t from);

  Limits limits_;
  std::vector<std::uint8_t> buffer_;
  std::size_t begin_ = 0;  ///< first unconsumed byte of buffer_
  std::optional<DecodeError> fatal_;
  bool resyncing_ = false;           ///< skipping the rest of an error already reported
  std::size_t pending_garbage_ = 0;  ///< garbage skipped, reported when the run ends
  std::uint64_t messages_ = 0, errors_ = 0, skipped_ = 0;
};

}  // namespace fovea::protocol
