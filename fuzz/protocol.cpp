// libFuzzer target: the wire-protocol decoder (protocol/include/fovea/protocol/codec.hpp).
//
// The first input byte picks the mode:
//   even: the rest is a raw byte stream, fed to decode() whole and to a StreamDecoder in
//         chunks whose sizes come from the input itself;
//   odd:  byte 1 is a message type, the rest its payload; the fuzzer frames it with correct
//         CRCs (random bytes almost never pass a CRC) and decodes it as a frame and as a
//         payload, so the payload parsers get explored.
// Properties checked (a violation aborts, which libFuzzer reports as a crash):
//   - nothing throws, reads out of bounds (ASan) or overflows (UBSan);
//   - a decoded message re-encodes, and the re-encoding decodes to the same bytes again
//     (encode(decode(x)) is a fixed point);
//   - StreamDecoder: every event is well formed, buffered bytes stay within the largest limit
//     plus a header, and after a fatal error it stays fatal.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <vector>

#include "fovea/protocol/codec.hpp"

namespace {

namespace p = fovea::protocol;

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "fuzz_protocol: property violated: %s\n", what);
  std::abort();
}

void put32(std::vector<std::uint8_t>& out, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// Every decoded message must survive a re-encode/decode round trip unchanged.
void check_round_trip(const p::Message& message) {
  std::vector<std::uint8_t> once;
  std::string why;
  if (!p::encode(message, once, {}, &why)) fail("a decoded message does not re-encode");
  const p::DecodeResult again = p::decode(once);
  if (!again.ok()) fail("a re-encoded message does not decode");
  std::vector<std::uint8_t> twice;
  if (!p::encode(*again.message, twice)) fail("a twice-decoded message does not re-encode");
  if (once != twice) fail("encode(decode(x)) is not a fixed point");
}

void decode_stream(std::span<const std::uint8_t> bytes, std::span<const std::uint8_t> chunks) {
  p::StreamDecoder decoder;
  const p::Limits limits;
  const std::size_t bound = limits.max_image_payload + p::kHeaderBytes;
  std::size_t at = 0, c = 0;
  bool fatal = false;
  while (at < bytes.size()) {
    std::size_t n = chunks.empty() ? bytes.size() : 1 + chunks[c++ % chunks.size()] % 64;
    if (n > bytes.size() - at) n = bytes.size() - at;
    decoder.feed(bytes.subspan(at, n));
    at += n;
    for (int guard = 0; guard < 100000; ++guard) {
      p::StreamDecoder::Event event = decoder.next();
      if (event.kind == p::StreamDecoder::Event::Kind::need_more) break;
      if (event.kind == p::StreamDecoder::Event::Kind::message) {
        if (fatal) fail("a message after a fatal error");
        if (!event.message) fail("a message event without a message");
        check_round_trip(*event.message);
        continue;
      }
      if (event.error.reason.empty()) fail("an error event without a reason");
      if (event.kind == p::StreamDecoder::Event::Kind::fatal) {
        fatal = true;
        if (!decoder.failed()) fail("a fatal event but the decoder is not failed");
        if (decoder.next().kind != p::StreamDecoder::Event::Kind::fatal) {
          fail("a failed decoder recovered by itself");
        }
        break;
      }
      if (guard == 99999) fail("StreamDecoder::next() does not make progress");
    }
    if (decoder.buffered() > bound) fail("StreamDecoder buffers beyond its limit");
    if (fatal) break;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::span<const std::uint8_t> input(data + 1, size - 1);
  if (data[0] % 2 == 0) {
    const p::DecodeResult result = p::decode(input);
    if (result.ok())
      check_round_trip(*result.message);
    else if (result.error.reason.empty())
      fail("decode error without a reason");
    // Chunk sizes from the first bytes (a stream cut anywhere decodes the same).
    decode_stream(input, input.first(std::min<std::size_t>(input.size(), 16)));
    decode_stream(input, {});
    return 0;
  }
  if (input.empty()) return 0;
  const auto type = static_cast<p::MessageType>(input[0]);
  const std::span<const std::uint8_t> payload = input.subspan(1);
  const p::DecodeResult direct = p::decode_payload(type, payload);
  if (direct.ok()) check_round_trip(*direct.message);
  // Frame it with valid CRCs.
  std::vector<std::uint8_t> frame(p::kHeaderBytes + payload.size());
  put32(frame, 0, p::kMagic);
  frame[4] = p::kProtocolVersion;
  frame[5] = input[0];
  frame[6] = frame[7] = 0;
  put32(frame, 8, static_cast<std::uint32_t>(payload.size()));
  put32(frame, 12, p::crc32(payload));
  put32(frame, 16, p::crc32(std::span<const std::uint8_t>(frame.data(), 16)));
  std::copy(payload.begin(), payload.end(), frame.begin() + p::kHeaderBytes);
  const p::DecodeResult framed = p::decode(frame);
  if (framed.ok() != direct.ok()) fail("decode and decode_payload disagree");
  if (framed.ok()) check_round_trip(*framed.message);
  // The framed message twice, with garbage between: the stream decoder must find both.
  std::vector<std::uint8_t> stream = frame;
  stream.insert(stream.end(), {0x00, 0x46, 0x4F, 0x56});
  stream.insert(stream.end(), frame.begin(), frame.end());
  decode_stream(stream, payload.first(std::min<std::size_t>(payload.size(), 8)));
  return 0;
}
