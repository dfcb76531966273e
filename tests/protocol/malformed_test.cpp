// The folder tests/protocol/malformed/ (written by its generate.py, an implementation of the
// format independent of the C++ codec): every bad_*.bin is rejected with the code and reason
// listed in expected.tsv, every valid_*.bin decodes to the values generate.py wrote, and no
// file is left untested.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "fovea/protocol/codec.hpp"

namespace fovea::protocol {
namespace {

const std::filesystem::path kFolder =
    std::filesystem::path(FOVEA_SOURCE_DIR) / "tests" / "protocol" / "malformed";

std::vector<std::uint8_t> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct Expected {
  std::string code;
  std::string reason;
};

std::map<std::string, Expected> read_expected() {
  std::map<std::string, Expected> expected;
  std::ifstream in(kFolder / "expected.tsv");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream fields(line);
    std::string file, code, reason;
    std::getline(fields, file, '\t');
    std::getline(fields, code, '\t');
    std::getline(fields, reason);
    expected[file] = {code, reason};
  }
  return expected;
}

TEST(ProtocolMalformed, EveryFileIsRejectedWithItsReason) {
  const auto expected = read_expected();
  ASSERT_GE(expected.size(), 50u);
  std::size_t bad_files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kFolder)) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() != ".bin" || name.rfind("bad_", 0) != 0) continue;
    ++bad_files;
    SCOPED_TRACE(name);
    const auto it = expected.find(name);
    ASSERT_NE(it, expected.end()) << "not listed in expected.tsv";
    const auto bytes = read_bytes(entry.path());
    const DecodeResult result = decode(bytes);
    ASSERT_FALSE(result.ok());
    EXPECT_EQ(to_string(result.error.code), it->second.code) << result.error.reason;
    EXPECT_NE(result.error.reason.find(it->second.reason), std::string::npos)
        << "reason: " << result.error.reason << "\nexpected to contain: " << it->second.reason;

    // Fed as a stream, the same bytes never give a message (except the frame followed by a
    // stray byte: in a stream that is a good message and then garbage).
    if (name == "bad_trailing_frame.bin") continue;
    StreamDecoder stream;
    stream.feed(bytes);
    for (int i = 0; i < 8; ++i) {
      const auto event = stream.next();
      ASSERT_NE(event.kind, StreamDecoder::Event::Kind::message);
      if (event.kind != StreamDecoder::Event::Kind::error) break;
    }
  }
  EXPECT_EQ(bad_files, expected.size());
}

DecodeResult decode_file(const std::string& name) { return decode(read_bytes(kFolder / name)); }

TEST(ProtocolMalformed, ValidFilesDecodeToTheGeneratorsValues) {
  {
    const DecodeResult r = decode_file("valid_sample_batch.bin");
    ASSERT_TRUE(r.ok()) << r.error.reason;
    const auto& m = std::get<SampleBatch>(*r.message);
    EXPECT_EQ(m.frame, 5u);
    ASSERT_EQ(m.samples.size(), 3u);
    const Sample& s = m.samples[2];
    EXPECT_EQ(s.frame, 5u);
    EXPECT_DOUBLE_EQ(s.time_s, 1.0 + 2e-6);
    EXPECT_EQ(s.line, 2);
    EXPECT_EQ(s.index, 27);
    EXPECT_FLOAT_EQ(s.azimuth_rad, 0.48f);
    EXPECT_FLOAT_EQ(s.elevation_rad, 0.2f);
    EXPECT_FLOAT_EQ(s.range_m, 5.0f);
    EXPECT_FLOAT_EQ(s.intensity, 0.25f);
    EXPECT_TRUE(s.valid);
    EXPECT_TRUE(s.has_truth);
    EXPECT_FALSE(s.truth_moving);
    EXPECT_EQ(s.truth_object, 7);
  }
  {
    const DecodeResult r = decode_file("valid_frame_start.bin");
    ASSERT_TRUE(r.ok()) << r.error.reason;
    const auto& m = std::get<FrameStart>(*r.message);
    EXPECT_EQ(m.info.frame, 3u);
    EXPECT_EQ(m.info.kind, FrameKind::zoomed);
    EXPECT_DOUBLE_EQ(m.info.start_time_s, 0.12);
    EXPECT_TRUE(m.info.instant);
    EXPECT_EQ(m.info.plan.sequence, 9u);
    EXPECT_EQ(m.info.plan.source_uniform_frame, 0);
    ASSERT_EQ(m.info.plan.elevation_rad.size(), 80u);
    // 31.25 - 0.5 * 62.5 / 80 degrees
    EXPECT_DOUBLE_EQ(m.info.plan.elevation_rad[0], (31.25 - 0.390625) * std::numbers::pi / 180.0);
    ASSERT_TRUE(m.info.odometry);
    EXPECT_DOUBLE_EQ(m.info.odometry->time_s, 0.14);
    const Eigen::Vector3d t = m.info.odometry->world_from_sensor.translation();
    EXPECT_DOUBLE_EQ(t.x(), 1.0);
    EXPECT_DOUBLE_EQ(t.y(), 2.0);
    EXPECT_DOUBLE_EQ(t.z(), 0.5);
    // q = (0, 0, 0.6, 0.8): a rotation about z by 2 atan2(0.6, 0.8) = 73.74 deg.
    const Eigen::Matrix3d r3 = m.info.odometry->world_from_sensor.rotation();
    EXPECT_NEAR(std::atan2(r3(1, 0), r3(0, 0)), 2.0 * std::atan2(0.6, 0.8), 1e-12);
  }
  {
    const DecodeResult r = decode_file("valid_user_input.bin");
    ASSERT_TRUE(r.ok()) << r.error.reason;
    const auto& m = std::get<UserInput>(*r.message);
    EXPECT_EQ(m.request_id, 7u);
    EXPECT_EQ(m.kind, UserInputKind::roi_band);
    EXPECT_DOUBLE_EQ(m.band.top_rad, 0.2);
    EXPECT_DOUBLE_EQ(m.band.bottom_rad, -0.1);
    EXPECT_EQ(m.frames, 12u);
  }
  {
    const DecodeResult r = decode_file("valid_range_frame.bin");
    ASSERT_TRUE(r.ok()) << r.error.reason;
    const auto& m = std::get<RangeFrame>(*r.message);
    EXPECT_EQ(m.frame.number, 4u);
    EXPECT_EQ(m.frame.height(), 2);
    EXPECT_EQ(m.frame.width(), 3);
    EXPECT_FLOAT_EQ(m.frame.range_m(1, 2), 3.5f);
    EXPECT_FLOAT_EQ(m.frame.intensity(0, 0), 0.5f);
    EXPECT_EQ(m.frame.valid(1, 1), 255);
    EXPECT_DOUBLE_EQ(m.frame.row_elevation_rad[1], 0.2);
    EXPECT_DOUBLE_EQ(m.frame.col_azimuth_rad[2], 0.0);
    EXPECT_EQ(m.ready_ns, 123456789u);
    EXPECT_EQ(m.input.attention, "background");
    EXPECT_TRUE(m.frame.complete);
    EXPECT_FALSE(m.frame.has_truth());
  }
}

}  // namespace
}  // namespace fovea::protocol
