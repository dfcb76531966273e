// A 68-byte range PNG whose header claims 30000 x 30000 16-bit pixels (1.8 GB decoded), kept in
// tests/io/regressions/: the reader must refuse it by its size before decoding, rather than let
// the decoder allocate the image (found while writing fuzz/sequence.cpp: the fuzzer cannot
// forge the IHDR chunk's CRC, so it was written by hand).

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>

#include <opencv2/core.hpp>

#include "sequence_fixtures.hpp"

namespace fovea::test {
namespace {

TEST(RangeSequenceRegressions, PngClaimingAHugeSizeIsRefusedBeforeDecoding) {
  TempDir dir;
  {
    io::RangeSequenceWriter writer(dir.path(), small_spherical_meta(), false);
    io::SequenceFrame frame;
    frame.range_m = cv::Mat1f(6, 8, 2.5f);
    writer.write(frame);
    writer.finish();
  }
  const fs::path range = dir / "range" / "000000.png";
  fs::copy_file(
      fs::path(FOVEA_SOURCE_DIR) / "tests/io/regressions/range_png_claims_30000x30000.png", range,
      fs::copy_options::overwrite_existing);
  const io::RangeSequenceReader reader(dir.path());
  expect_format_error([&] { reader.read(0); }, range,
                      "wrong image size 30000 x 30000, sequence.json says 8 x 6");
}

// Found by fuzz_sequence in a 60 s CI run: a sequence.json holding a number beyond double
// ("311e1201") made nlohmann::json throw out_of_range.406, which escaped the reader as a JSON
// exception instead of a FormatError naming the file. Input kept in tests/io/regressions/
// (the fuzzer's format: sequence.json is everything before the first "\n##\n").
TEST(RangeSequenceRegressions, NumberBeyondDoubleInSequenceJsonIsBrokenJson) {
  TempDir dir;
  std::ifstream in(
      fs::path(FOVEA_SOURCE_DIR) / "tests/io/regressions/sequence_json_number_overflow.bin",
      std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_NE(text.find("311e1201"), std::string::npos);
  text = text.substr(0, text.find("\n##\n"));
  {
    std::ofstream out(dir / "sequence.json", std::ios::binary);
    out << text;
  }
  expect_format_error([&] { io::RangeSequenceReader reader(dir.path()); }, dir / "sequence.json",
                      "broken JSON");
  expect_format_error([&] { io::RangeSequenceReader reader(dir.path()); }, dir / "sequence.json",
                      "number overflow");
}

}  // namespace
}  // namespace fovea::test
