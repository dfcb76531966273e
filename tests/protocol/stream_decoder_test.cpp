// StreamDecoder: messages out of arbitrary chunks, resynchronisation after corruption, fatal
// errors where the connection must be closed, and a bounded random-bytes loop that must never
// crash, hang or yield a message from noise.

#include <gtest/gtest.h>

#include <random>

#include "fovea/core/mirror_plan.hpp"
#include "fovea/protocol/codec.hpp"

namespace fovea::protocol {
namespace {

using Kind = StreamDecoder::Event::Kind;

SampleBatch batch(std::uint64_t frame, int n) {
  SampleBatch b;
  b.frame = frame;
  for (int i = 0; i < n; ++i) {
    Sample s;
    s.time_s = 0.001 * i;
    s.line = 3;
    s.index = static_cast<std::uint16_t>(25 + i);
    s.azimuth_rad = 0.1f * static_cast<float>(i);
    s.valid = i % 2 == 0;
    s.range_m = s.valid ? 2.0f + static_cast<float>(i) : 0.0f;
    s.intensity = s.valid ? 0.5f : 0.0f;
    b.samples.push_back(s);
  }
  return b;
}

std::vector<std::uint8_t> stream_of(int messages) {
  std::vector<std::uint8_t> bytes;
  for (int i = 0; i < messages; ++i) {
    if (i % 3 == 2) {
      encode(Message{FrameEnd{static_cast<std::uint64_t>(i), static_cast<std::uint32_t>(i), 0.5}},
             bytes);
    } else {
      encode(Message{batch(static_cast<std::uint64_t>(i), 5 + i)}, bytes);
    }
  }
  return bytes;
}

/// Drains the decoder; returns the frame numbers of the messages and counts errors.
struct Drained {
  std::vector<std::uint64_t> frames;
  int errors = 0;
  bool fatal = false;
  std::vector<DecodeError> error_list;
};

void drain(StreamDecoder& d, Drained& out) {
  for (int guard = 0; guard < 100000; ++guard) {
    auto e = d.next();
    if (e.kind == Kind::need_more) return;
    if (e.kind == Kind::fatal) {
      out.fatal = true;
      out.error_list.push_back(e.error);
      return;
    }
    if (e.kind == Kind::error) {
      ++out.errors;
      out.error_list.push_back(e.error);
      continue;
    }
    std::visit(
        [&](const auto& m) {
          using T = std::decay_t<decltype(m)>;
          if constexpr (std::is_same_v<T, SampleBatch> || std::is_same_v<T, FrameEnd>) {
            out.frames.push_back(m.frame);
          }
        },
        *e.message);
  }
  FAIL() << "decoder did not settle";
}

TEST(StreamDecoder, ReassemblesMessagesFromAnyChunking) {
  const auto bytes = stream_of(12);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    StreamDecoder d;
    Drained out;
    std::size_t pos = 0;
    std::uniform_int_distribution<std::size_t> chunk(1, trial == 0 ? 1 : 97);
    while (pos < bytes.size()) {
      const std::size_t n = std::min(chunk(rng), bytes.size() - pos);
      d.feed(std::span(bytes).subspan(pos, n));
      pos += n;
      drain(d, out);
    }
    ASSERT_EQ(out.frames.size(), 12u);
    for (std::uint64_t i = 0; i < 12; ++i) EXPECT_EQ(out.frames[i], i);
    EXPECT_EQ(out.errors, 0);
    EXPECT_EQ(d.messages(), 12u);
    EXPECT_EQ(d.buffered(), 0u);
  }
}

TEST(StreamDecoder, ResynchronisesAfterACorruptedPayload) {
  auto bytes = stream_of(6);
  // Corrupt a byte inside message 1's payload.
  const std::size_t first = kHeaderBytes + 12 + 5 * kSampleBytes;
  bytes[first + kHeaderBytes + 20] ^= 0x5a;
  StreamDecoder d;
  Drained out;
  d.feed(bytes);
  drain(d, out);
  EXPECT_EQ(out.frames, (std::vector<std::uint64_t>{0, 2, 3, 4, 5}));
  ASSERT_GE(out.errors, 1);
  EXPECT_EQ(out.error_list[0].code, DecodeErrorCode::bad_payload_crc);
  EXPECT_FALSE(out.fatal);
}

TEST(StreamDecoder, ResynchronisesAfterACorruptedLengthAndGarbage) {
  auto bytes = stream_of(6);
  bytes[kHeaderBytes + 12 + 5 * kSampleBytes + 9] ^= 0x01;         // message 1's length field
  std::vector<std::uint8_t> noisy = {0x01, 0x02, 'F', 'O', 0x03};  // garbage, a false start
  noisy.insert(noisy.end(), bytes.begin(), bytes.end());
  StreamDecoder d;
  Drained out;
  d.feed(noisy);
  drain(d, out);
  EXPECT_EQ(out.frames, (std::vector<std::uint64_t>{0, 2, 3, 4, 5}));
  ASSERT_GE(out.error_list.size(), 2u);
  EXPECT_EQ(out.error_list[0].code, DecodeErrorCode::bad_magic);
  EXPECT_NE(out.error_list[0].reason.find("skipped 5 bytes"), std::string::npos)
      << out.error_list[0].reason;
  EXPECT_EQ(out.error_list[1].code, DecodeErrorCode::bad_header_crc);
  EXPECT_EQ(d.bytes_skipped() >= 5u, true);
}

TEST(StreamDecoder, TruncatedMessageThenNextOneIsRecovered) {
  // A sender that died mid-message and a new stream on the same decoder after reset().
  auto bytes = stream_of(3);
  StreamDecoder d;
  Drained out;
  d.feed(std::span(bytes).first(bytes.size() - 7));
  drain(d, out);
  EXPECT_EQ(out.frames.size(), 2u);  // the third is incomplete, waits
  EXPECT_GT(d.buffered(), 0u);
  d.reset();
  EXPECT_EQ(d.buffered(), 0u);
  d.feed(bytes);
  drain(d, out);
  EXPECT_EQ(out.frames.size(), 5u);
}

TEST(StreamDecoder, MalformedButIntactMessageIsSkipped) {
  // A well-framed message with a bad field: skipped, the next message decodes.
  std::vector<std::uint8_t> bytes;
  SampleBatch bad = batch(1, 2);
  bad.samples[1].range_m = -1.0f;  // valid with a negative range
  encode(Message{bad}, bytes);
  encode(Message{FrameEnd{2, 2, 0.1}}, bytes);
  StreamDecoder d;
  Drained out;
  d.feed(bytes);
  drain(d, out);
  EXPECT_EQ(out.frames, (std::vector<std::uint64_t>{2}));
  ASSERT_EQ(out.error_list.size(), 1u);
  EXPECT_EQ(out.error_list[0].code, DecodeErrorCode::bad_field);
  EXPECT_NE(out.error_list[0].reason.find("sample 1"), std::string::npos);
  EXPECT_NE(out.error_list[0].reason.find("message skipped"), std::string::npos);
}

std::vector<std::uint8_t> header_only(MessageType type, std::uint32_t length,
                                      std::uint8_t version) {
  // A valid header (correct header CRC) with the given length and version.
  std::vector<std::uint8_t> h = encode(Message{FrameEnd{}});
  h.resize(kHeaderBytes);
  h[4] = version;
  h[5] = static_cast<std::uint8_t>(type);
  for (int i = 0; i < 4; ++i) h[8 + i] = static_cast<std::uint8_t>(length >> (8 * i));
  const std::uint32_t crc = crc32(std::span(h).first(16));
  for (int i = 0; i < 4; ++i) h[16 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  return h;
}

TEST(StreamDecoder, OversizedLengthIsFatal) {
  auto bytes = stream_of(1);
  const auto h = header_only(MessageType::sample_batch, 50u << 20, kProtocolVersion);
  bytes.insert(bytes.end(), h.begin(), h.end());
  StreamDecoder d;
  Drained out;
  d.feed(bytes);
  drain(d, out);
  EXPECT_EQ(out.frames.size(), 1u);
  ASSERT_TRUE(out.fatal);
  EXPECT_EQ(out.error_list.back().code, DecodeErrorCode::oversized);
  EXPECT_NE(out.error_list.back().reason.find("connection must be closed"), std::string::npos);
  EXPECT_TRUE(d.failed());
  // Later bytes are ignored; the fatal state persists.
  d.feed(stream_of(2));
  EXPECT_EQ(d.next().kind, Kind::fatal);
  EXPECT_EQ(d.buffered(), bytes.size() - kHeaderBytes - 12 - 5 * kSampleBytes);
}

TEST(StreamDecoder, OtherVersionIsFatal) {
  const auto h = header_only(MessageType::frame_end, 20, kProtocolVersion + 1);
  StreamDecoder d;
  d.feed(h);
  const auto e = d.next();
  ASSERT_EQ(e.kind, Kind::fatal);
  EXPECT_EQ(e.error.code, DecodeErrorCode::unsupported_version);
  EXPECT_NE(e.error.reason.find("version " + std::to_string(kProtocolVersion + 1)),
            std::string::npos);
}

TEST(StreamDecoder, RandomBytesNeverYieldAMessageAndMemoryStaysBounded) {
  std::mt19937_64 rng(20240611);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<int> length(1, 4096);
  StreamDecoder d;
  std::size_t max_buffered = 0;
  std::uint64_t messages = 0;
  for (int round = 0; round < 2000; ++round) {
    std::vector<std::uint8_t> chunk(static_cast<std::size_t>(length(rng)));
    for (auto& b : chunk) b = static_cast<std::uint8_t>(byte(rng));
    if (round % 10 == 0 && chunk.size() > 8) {
      // plant magics to exercise the header path
      chunk[0] = 'F';
      chunk[1] = 'O';
      chunk[2] = 'V';
      chunk[3] = 'A';
    }
    d.feed(chunk);
    for (int guard = 0; guard < 10000; ++guard) {
      const auto e = d.next();
      if (e.kind == Kind::message) ++messages;
      if (e.kind == Kind::need_more) break;
      if (e.kind == Kind::fatal) {
        d.reset();
        break;
      }
    }
    max_buffered = std::max(max_buffered, d.buffered());
  }
  EXPECT_EQ(messages, 0u);
  EXPECT_LT(max_buffered, 8192u);  // noise never passes a header CRC, so nothing is held
}

TEST(StreamDecoder, MutatedValidMessagesNeverCrash) {
  // Bounded mutation fuzzing: flip bytes in valid messages of every kind and decode them whole
  // and as a stream. Whatever comes out must be a message or an error, never a crash.
  std::vector<std::vector<std::uint8_t>> seeds;
  seeds.push_back(encode(Message{batch(3, 9)}));
  FrameStart start;
  start.info.frame = 2;
  start.info.plan = uniform_plan(ScanGeometry{});
  seeds.push_back(encode(Message{start}));
  UserInput input;
  input.request_id = 1;
  input.kind = UserInputKind::set_attention;
  input.algorithm = "background";
  input.parameters = {{"a", 1.0}};
  seeds.push_back(encode(Message{input}));
  seeds.push_back(encode(Message{SensorHello{}}));
  std::mt19937 rng(99);
  int decoded = 0, rejected = 0;
  for (int i = 0; i < 3000; ++i) {
    auto bytes = seeds[static_cast<std::size_t>(i) % seeds.size()];
    const int flips = 1 + i % 4;
    for (int f = 0; f < flips; ++f) {
      bytes[rng() % bytes.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
    }
    // Re-seal the CRCs half of the time so the payload decoder itself is exercised.
    if (i % 2 == 0 && bytes.size() >= kHeaderBytes) {
      const auto payload = std::span(bytes).subspan(kHeaderBytes);
      bytes[0] = 'F', bytes[1] = 'O', bytes[2] = 'V', bytes[3] = 'A';
      bytes[4] = kProtocolVersion;
      bytes[6] = bytes[7] = 0;
      const std::uint32_t length = static_cast<std::uint32_t>(payload.size());
      const std::uint32_t crc = crc32(payload);
      for (int k = 0; k < 4; ++k) {
        bytes[8 + k] = static_cast<std::uint8_t>(length >> (8 * k));
        bytes[12 + k] = static_cast<std::uint8_t>(crc >> (8 * k));
      }
      const std::uint32_t hcrc = crc32(std::span(bytes).first(16));
      for (int k = 0; k < 4; ++k) bytes[16 + k] = static_cast<std::uint8_t>(hcrc >> (8 * k));
    }
    const DecodeResult r = decode(bytes);
    if (r.ok()) {
      ++decoded;
      // Whatever decodes re-encodes (it satisfied every check).
      std::vector<std::uint8_t> again;
      EXPECT_TRUE(encode(*r.message, again));
    } else {
      ++rejected;
      EXPECT_FALSE(r.error.reason.empty());
    }
  }
  EXPECT_GT(rejected, 1000);
  EXPECT_GT(decoded, 10);  // some flips land in values that are still valid
}

}  // namespace
}  // namespace fovea::protocol
