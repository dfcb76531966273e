// Inputs found by the fuzzers (fuzz/protocol.cpp) that once crashed or hit undefined behaviour,
// kept in tests/protocol/regressions/ in the fuzzer's input format: byte 0 odd = byte 1 is a
// message type and the rest its payload. Each must now be rejected with its reason.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "fovea/protocol/codec.hpp"

namespace fovea::protocol {
namespace {

std::vector<std::uint8_t> read_regression(const std::string& name) {
  const auto path = std::filesystem::path(FOVEA_SOURCE_DIR) / "tests/protocol/regressions" / name;
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << path;
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A sensor_hello whose scanner block has a mirror frequency so small that sample slots per line
// overflow int: ScanGeometry converted the ratio to int (undefined behaviour) before checking it.
TEST(ProtocolFuzzRegressions, SensorHelloWithOverflowingSampleRatioIsRejected) {
  const auto input = read_regression("sensor_hello_ratio_overflow.bin");
  ASSERT_GE(input.size(), 2u);
  ASSERT_EQ(input[0] % 2, 1);
  ASSERT_EQ(input[1], static_cast<std::uint8_t>(MessageType::sensor_hello));
  const DecodeResult r = decode_payload(MessageType::sensor_hello, std::span(input).subspan(2));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error.code, DecodeErrorCode::bad_field) << r.error.reason;
  EXPECT_NE(r.error.reason.find("sensor_hello"), std::string::npos) << r.error.reason;
  EXPECT_NE(r.error.reason.find("more than 2147483647"), std::string::npos) << r.error.reason;
}

}  // namespace
}  // namespace fovea::protocol
