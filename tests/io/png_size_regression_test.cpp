// A 68-byte range PNG whose header claims 30000 x 30000 16-bit pixels (1.8 GB decoded), kept in
// tests/io/regressions/: the reader must refuse it by its size before decoding, rather than let
// the decoder allocate the image (found while writing fuzz/sequence.cpp: the fuzzer cannot
// forge the IHDR chunk's CRC, so it was written by hand).

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace fovea::test
