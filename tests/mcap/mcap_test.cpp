// MCAP write -> read for each compression, recovery of a file whose writer died, and the
// reader's errors on truncated, corrupt and foreign-compressed files.
#include <cstring>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "fovea/core/errors.hpp"
#include "fovea/mcap/reader.hpp"
#include "fovea/mcap/writer.hpp"
#include "fovea/ros/messages.hpp"

namespace fovea::mcap {
namespace {

namespace fs = std::filesystem;

fs::path temp_file(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("fovea_mcap_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

std::vector<std::uint8_t> payload(int i, std::size_t n) {
  std::vector<std::uint8_t> d(n);
  for (std::size_t k = 0; k < n; ++k) d[k] = static_cast<std::uint8_t>((i * 31 + k * 7) & 0xFF);
  return d;
}

/// Writes `n` messages alternating over two channels; returns the path.
fs::path write_file(const std::string& name, Compression c, int n, std::size_t chunk_size = 4096) {
  const fs::path path = temp_file(name);
  WriterConfig config;
  config.compression = c;
  config.chunk_size = chunk_size;
  McapWriter w(path, config);
  const auto a = w.advertise(ros::cdr_channel("/a", ros::point_cloud2_schema()));
  const auto b = w.advertise(ros::Channel{"/b", "json", "s", "jsonschema", "{}"});
  for (int i = 0; i < n; ++i) {
    const auto d = payload(i, 100 + std::size_t(i) * 13);
    w.publish(i % 2 ? b : a, 1000 + std::uint64_t(i), 500 + std::uint64_t(i), d);
  }
  w.close();
  const WriterStats s = w.stats();
  EXPECT_EQ(s.queued, std::uint64_t(n));
  EXPECT_EQ(s.written, std::uint64_t(n));
  EXPECT_EQ(s.dropped, 0u);
  return path;
}

std::vector<std::uint8_t> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void expect_error(std::vector<std::uint8_t> bytes, const std::string& text, bool read = true) {
  try {
    McapReader r(std::move(bytes), "rec.mcap");
    if (read) r.read_messages([](const MessageView&) {});
    FAIL() << "no error, expected '" << text << "'";
  } catch (const FormatError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("rec.mcap"), std::string::npos) << what;
    EXPECT_NE(what.find(text), std::string::npos) << what;
  }
}

class RoundTrip : public testing::TestWithParam<Compression> {};

TEST_P(RoundTrip, EveryMessageComesBackInOrderWithSummary) {
  const fs::path path = write_file(std::string("rt_") + (to_string(GetParam())[0] ? to_string(GetParam()) : "none") + ".mcap",
                                   GetParam(), 200);
  McapReader r(path);
  EXPECT_EQ(r.profile(), "ros2");
  EXPECT_TRUE(r.has_summary());
  ASSERT_EQ(r.channels().size(), 2u);
  EXPECT_EQ(r.channels().at(0).topic, "/a");
  EXPECT_EQ(r.schemas().at(r.channels().at(0).schema_id).name, "sensor_msgs/msg/PointCloud2");
  int i = 0;
  r.read_messages([&](const MessageView& m) {
    EXPECT_EQ(m.channel->topic, i % 2 ? "/b" : "/a");
    EXPECT_EQ(m.log_time, 1000u + std::uint64_t(i));
    EXPECT_EQ(m.publish_time, 500u + std::uint64_t(i));
    EXPECT_EQ(m.sequence, std::uint32_t(i / 2));
    const auto expected = payload(i, 100 + std::size_t(i) * 13);
    EXPECT_TRUE(std::equal(m.data.begin(), m.data.end(), expected.begin(), expected.end())) << i;
    ++i;
  });
  EXPECT_EQ(i, 200);
  const RecordingSummary s = r.summary();
  EXPECT_TRUE(s.from_statistics);
  EXPECT_EQ(s.messages, 200u);
  EXPECT_EQ(s.channel_messages.at(0), 100u);
  EXPECT_EQ(s.channel_messages.at(1), 100u);
  EXPECT_EQ(s.start_time, 1000u);
  EXPECT_EQ(s.end_time, 1199u);
  EXPECT_GT(s.chunks, 5u);
  ASSERT_EQ(s.compressions.size(), 1u);
  EXPECT_EQ(s.compressions[0], to_string(GetParam()));
}

INSTANTIATE_TEST_SUITE_P(Compressions, RoundTrip,
                         testing::Values(Compression::none, Compression::zstd, Compression::lz4));

TEST(McapReader, RecoversTheCompleteChunksOfAnUnclosedFile) {
  const auto bytes = read_bytes(write_file("cut.mcap", Compression::zstd, 200));
  // Cut in the middle: the summary, footer and some chunks are gone.
  std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + std::ptrdiff_t(bytes.size() / 2));
  expect_error(cut, "truncated", false);
  McapReader r(cut, "rec.mcap", ReaderOptions{true});
  EXPECT_TRUE(r.truncated());
  int n = 0;
  r.read_messages([&](const MessageView&) { ++n; });
  EXPECT_GT(n, 20);
  EXPECT_LT(n, 200);
  EXPECT_EQ(r.summary().messages, std::uint64_t(n));
}

TEST(McapReader, RefusesBadFiles) {
  const auto good = read_bytes(write_file("bad.mcap", Compression::zstd, 50));
  auto magic = good;
  magic[1] = 'X';
  expect_error(magic, "bad magic", false);
  expect_error({good.begin(), good.begin() + 5}, "bad magic", false);
  expect_error({good.begin(), good.end() - 3}, "truncated", false);

  // A flipped byte inside the first chunk's compressed data: zstd or the CRC notices.
  const fs::path none = write_file("bad_none.mcap", Compression::none, 50);
  auto flipped = read_bytes(none);
  // The first message's payload follows the header, schema and channel records: find it.
  const auto p0 = payload(0, 100);
  const auto at = std::search(flipped.begin(), flipped.end(), p0.begin(), p0.end());
  ASSERT_NE(at, flipped.end());
  *(at + 10) ^= 0xFF;
  expect_error(flipped, "chunk CRC mismatch");

  auto summary = read_bytes(none);
  summary[summary.size() - 8 - 29 - 20] ^= 0x01;  // inside the summary offsets
  expect_error(summary, "summary CRC mismatch", false);

  // Unknown compression: rename "zstd" in the first chunk (the summary's index keeps its own).
  auto foreign = good;
  const std::string zstd = "zstd";
  const auto z = std::search(foreign.begin(), foreign.end(), zstd.begin(), zstd.end());
  ASSERT_NE(z, foreign.end());
  std::memcpy(&*z, "brot", 4);
  expect_error(foreign, "unknown compression 'brot'");
}

TEST(McapReader, DataSectionCrcIsChecked) {
  // A flipped byte in a message index (outside any chunk) only the data section CRC covers.
  const fs::path path = write_file("dcrc.mcap", Compression::none, 4, 1 << 20);
  auto bytes = read_bytes(path);
  // The only chunk is followed by message index records (opcode 0x07, channel 0).
  McapReader ok(bytes, "rec.mcap");
  ok.read_messages([](const MessageView&) {});
  // Flip the last byte of the last message index (an offset's high byte): the DataEnd record
  // is 13 bytes and sits right before the summary.
  const auto summary_start_at = bytes.size() - 8 - 20;
  std::uint64_t summary_start;
  std::memcpy(&summary_start, bytes.data() + summary_start_at, 8);
  bytes[summary_start - 13 - 1] ^= 0x40;
  expect_error(bytes, "data section CRC mismatch");
}

/// One record: opcode, uint64 length, content.
void put_record(std::vector<std::uint8_t>& out, std::uint8_t opcode, const std::vector<std::uint8_t>& body) {
  out.push_back(opcode);
  const std::uint64_t n = body.size();
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(n >> (8 * i)));
  out.insert(out.end(), body.begin(), body.end());
}

TEST(McapReader, CountsOnlyTheSummarysStatistics) {
  // A Statistics record in the data section (claiming 5 messages) of a file without summary.
  const std::vector<std::uint8_t> magic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
  std::vector<std::uint8_t> f = magic;
  put_record(f, 0x01, std::vector<std::uint8_t>(8, 0));  // header: two empty strings
  std::vector<std::uint8_t> stats(8 + 2 + 4 * 4 + 16 + 4, 0);
  stats[0] = 5;
  put_record(f, 0x0B, stats);
  put_record(f, 0x0F, std::vector<std::uint8_t>(4, 0));  // DataEnd without CRC
  put_record(f, 0x02, std::vector<std::uint8_t>(20, 0));  // footer: no summary
  f.insert(f.end(), magic.begin(), magic.end());
  McapReader r(f, "rec.mcap");
  EXPECT_FALSE(r.has_summary());
  EXPECT_EQ(r.summary().messages, 0u);
}

TEST(McapWriter, DropsWhatTheQueueCannotHoldAndAfterClose) {
  const fs::path path = temp_file("drops.mcap");
  WriterConfig config;
  config.queue_bytes = 1 << 20;
  McapWriter w(path, config);
  const auto a = w.advertise(ros::Channel{"/a", "json", "", "", ""});
  const std::vector<std::uint8_t> big((1 << 20) + 1, 7);
  w.publish(a, 1, 1, big);
  w.publish(a, 2, 2, payload(1, 10));
  w.close();
  w.publish(a, 3, 3, payload(2, 10));
  const WriterStats s = w.stats();
  EXPECT_EQ(s.dropped, 2u);
  EXPECT_EQ(s.written, 1u);
  McapReader r(path);
  EXPECT_EQ(r.summary().messages, 1u);
  EXPECT_EQ(r.channels().at(0).schema_id, 0);
}

TEST(WriterConfig, ValidateAndParse) {
  EXPECT_EQ(parse_compression("lz4"), Compression::lz4);
  EXPECT_EQ(parse_compression("none"), Compression::none);
  EXPECT_THROW(parse_compression("gzip", "--record-compression"), ConfigError);
  WriterConfig c;
  c.chunk_size = 10;
  EXPECT_THROW(c.validate(), ConfigError);
  EXPECT_THROW(McapWriter("/nonexistent-dir/x.mcap"), FormatError);
}

}  // namespace
}  // namespace fovea::mcap
