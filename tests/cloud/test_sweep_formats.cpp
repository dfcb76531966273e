// The sweep parsers: every format and variant round-trips known points, and every malformed
// input is a FormatError naming the file and what is wrong.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "fovea/cloud/sweep.hpp"
#include "fovea/core/errors.hpp"
#include "sweep_writers.hpp"

namespace fovea::test {
namespace {

using cloud::SweepFile;

const std::vector<TestPoint> kPoints = {
    {1.5f, -2.25f, 0.125f, 0.75f}, {10.0f, 3.0f, -1.0f, 0.0f}, {-4.0f, 0.5f, 2.0f, 0.99f}};

void expect_points(const SweepFile& f, const std::vector<TestPoint>& pts) {
  ASSERT_EQ(f.sweep.points.size(), pts.size());
  ASSERT_TRUE(f.sweep.has_intensity());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    EXPECT_FLOAT_EQ(f.sweep.points[i].x(), pts[i].x) << i;
    EXPECT_FLOAT_EQ(f.sweep.points[i].y(), pts[i].y) << i;
    EXPECT_FLOAT_EQ(f.sweep.points[i].z(), pts[i].z) << i;
    EXPECT_FLOAT_EQ(f.sweep.intensity[i], pts[i].intensity) << i;
  }
}

// Parses text through the file reader (so the error names the path).
SweepFile read_text_file(const TempDir& dir, const std::string& file, const std::string& text) {
  write_text(dir / file, text);
  return cloud::read_sweep(dir / file);
}

void expect_error(const std::string& file, const std::string& text, const std::string& phrase) {
  TempDir dir;
  write_text(dir / file, text);
  expect_format_error([&] { cloud::read_sweep(dir / file); }, dir / file, phrase);
}

TEST(SweepFormats, EveryVariantRoundTripsKnownPoints) {
  TempDir dir;
  const SweepFile a = read_text_file(dir, "a.pcd", pcd_ascii(kPoints));
  expect_points(a, kPoints);
  EXPECT_EQ(a.layout.encoding, "ascii");
  const SweepFile b = read_text_file(dir, "b.pcd", pcd_binary(kPoints));
  expect_points(b, kPoints);
  EXPECT_EQ(b.layout.encoding, "binary");
  EXPECT_EQ(b.padding_bytes, 0u);
  const SweepFile c = read_text_file(dir, "c.pcd", pcd_compressed(kPoints));
  expect_points(c, kPoints);
  EXPECT_EQ(c.layout.encoding, "binary_compressed");
  const SweepFile d = read_text_file(dir, "d.ply", ply_ascii(kPoints));
  expect_points(d, kPoints);
  EXPECT_EQ(d.layout.format, cloud::SweepFormat::ply);
  const SweepFile e = read_text_file(dir, "e.PLY", ply_binary(kPoints));
  expect_points(e, kPoints);
  EXPECT_EQ(e.layout.encoding, "binary_little_endian");
  const SweepFile k = read_text_file(dir, "f.bin", kitti_bin(kPoints));
  expect_points(k, kPoints);
  EXPECT_EQ(k.layout.format, cloud::SweepFormat::kitti_bin);
}

TEST(SweepFormats, CompressedRoundTripOfALargerSweep) {
  // Enough repetition that LZF really compresses (back references exercised).
  std::vector<TestPoint> pts;
  for (int i = 0; i < 5000; ++i) pts.push_back({float(i % 50), 1.0f, float(i / 50) * 0.1f, 0.25f});
  TempDir dir;
  const std::string text = pcd_compressed(pts);
  EXPECT_LT(text.size(), pts.size() * 16);
  expect_points(read_text_file(dir, "big.pcd", text), pts);
}

TEST(SweepFormats, PcdZeroPaddingIsAcceptedAndCounted) {
  TempDir dir;
  const SweepFile f = read_text_file(dir, "p.pcd", pcd_binary(kPoints, 3906));
  expect_points(f, kPoints);
  EXPECT_EQ(f.padding_bytes, 3906u);
}

TEST(SweepFormats, OtherTypesAndIgnoredFieldsAreRead) {
  // x as double, y as int16, z as uint8, intensity as uint8, label (ignored) as uint16 x 2.
  std::string data;
  auto put = [&](const auto v) {
    data.append(reinterpret_cast<const char*>(&v), sizeof v);
  };
  put(2.5);
  put(std::int16_t{-3});
  put(std::uint8_t{7});
  put(std::uint8_t{200});
  put(std::uint16_t{1});
  put(std::uint16_t{2});
  const std::string text =
      pcd_header(1, "binary", "x y z intensity label", "8 2 1 1 2", "F I U U U", "1 1 1 1 2") + data;
  TempDir dir;
  const SweepFile f = read_text_file(dir, "t.pcd", text);
  ASSERT_EQ(f.sweep.points.size(), 1u);
  EXPECT_FLOAT_EQ(f.sweep.points[0].x(), 2.5f);
  EXPECT_FLOAT_EQ(f.sweep.points[0].y(), -3.0f);
  EXPECT_FLOAT_EQ(f.sweep.points[0].z(), 7.0f);
  EXPECT_FLOAT_EQ(f.sweep.intensity[0], 200.0f);
  EXPECT_EQ(f.layout.fields.back(), "label:U2x2");
  EXPECT_FALSE(f.sweep.has_ring());
}

TEST(SweepFormats, WithoutIntensityTheSweepHasNone) {
  const std::string text = pcd_header(1, "ascii", "x y z", "4 4 4", "F F F", "1 1 1") + "1 2 3\n";
  TempDir dir;
  const SweepFile f = read_text_file(dir, "n.pcd", text);
  EXPECT_FALSE(f.sweep.has_intensity());
  EXPECT_FLOAT_EQ(f.sweep.points[0].z(), 3.0f);
}

TEST(SweepFormats, PcdErrorsNameTheFileAndTheProblem) {
  const std::string bin = pcd_binary(kPoints);
  expect_error("t.pcd", bin.substr(0, bin.size() - 5), "truncated");
  expect_error("t.pcd", bin + "junk", "not zero padding");
  std::string mismatch = pcd_binary(kPoints);
  mismatch.replace(mismatch.find("POINTS 3"), 8, "POINTS 4");
  expect_error("t.pcd", mismatch, "is not WIDTH x HEIGHT");
  std::vector<TestPoint> nan_pts = kPoints;
  nan_pts[1].y = std::numeric_limits<float>::quiet_NaN();
  expect_error("t.pcd", pcd_binary(nan_pts), "point 1 has a non-finite coordinate");
  expect_error("t.pcd", pcd_ascii(nan_pts), "point 1 has a non-finite coordinate");
  expect_error("t.pcd",
               pcd_header(1, "binary", "x y z colour", "4 4 4 4", "F F F F", "1 1 1 1") +
                   records({kPoints[0]}),
               "unknown field 'colour'");
  expect_error("t.pcd", pcd_header(1, "binary", "x y intensity", "4 4 4", "F F F", "1 1 1") +
                            std::string(12, '\0'),
               "fields x, y and z are required");
  expect_error("t.pcd", pcd_header(3, "binary_lz4") + records(kPoints), "unsupported DATA");
  std::string v6 = pcd_binary(kPoints);
  v6.replace(v6.find("VERSION 0.7"), 11, "VERSION 0.6");
  expect_error("t.pcd", v6, "unsupported PCD version");
  expect_error("t.pcd", pcd_header(3, "binary", "x y z intensity", "4 4 4 4", "F F F F", "1 1 1"),
               "lists 3 values for 4 fields");
  expect_error("t.pcd", pcd_header(3, "binary", "x y z intensity", "4 4 4 3", "F F F F") , "SIZE 3");
  expect_error("t.pcd", "hello\n", "not a PCD file");
  expect_error("t.pcd", "VERSION 0.7\nFIELDS x y z\n", "no DATA line");
  expect_error("t.pcd", pcd_header(0, "binary"), "holds no points");
  // ascii: a wrong number of values, a malformed value, too few lines.
  expect_error("t.pcd", pcd_header(1, "ascii") + "10 20 30\n", "has 3 values, the header says 4");
  expect_error("t.pcd", pcd_header(1, "ascii") + "1 2 x3 4\n", "'x3' is not a valid value of field 'z'");
  expect_error("t.pcd", pcd_header(3, "ascii") + "1 2 3 4\n1 2 3 4\n1 2 3 4\n1 2 3 4\n",
               "more data lines than POINTS");
  expect_error("t.pcd", pcd_header(3, "ascii") + "1 2 3 4\n1 2 3 4\n", "truncated");
}

TEST(SweepFormats, CompressedErrors) {
  const std::string good = pcd_compressed(kPoints);
  const std::size_t body = good.find("DATA binary_compressed\n") + 23;
  // Truncated compressed data.
  expect_error("c.pcd", good.substr(0, good.size() - 3), "truncated");
  // Uncompressed size that does not match the header.
  std::string wrong = good;
  const std::uint32_t bad = 17;
  std::memcpy(wrong.data() + body + 4, &bad, 4);
  expect_error("c.pcd", wrong, "uncompressed size 17");
  // Corrupt LZF stream: a back reference before the start of the output.
  std::string corrupt = good;
  corrupt[body + 8] = static_cast<char>(0xE0);
  corrupt[body + 9] = static_cast<char>(0xFF);
  expect_error("c.pcd", corrupt, "LZF data is corrupt");
  expect_error("c.pcd", good + "x", "not zero padding");
}

TEST(SweepFormats, PlyErrors) {
  expect_error("t.ply", ply_header(3, "binary_big_endian") + records(kPoints),
               "unsupported PLY format 'binary_big_endian'");
  const std::string bin = ply_binary(kPoints);
  expect_error("t.ply", bin.substr(0, bin.size() - 1), "truncated");
  expect_error("t.ply", bin + "x", "not zero padding");
  expect_error("t.ply",
               "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
               "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
               "end_header\n1 2 3\n3 0 0 0\n",
               "unsupported element 'face'");
  expect_error("t.ply",
               "ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar float x\nend_header\n",
               "unsupported list property");
  expect_error("t.ply",
               ply_header(1, "ascii", "property float x\nproperty float y\nproperty float z\n"
                                      "property float weird\n") + "1 2 3 4\n",
               "unknown field 'weird'");
  std::vector<TestPoint> nan_pts = kPoints;
  nan_pts[2].z = std::numeric_limits<float>::infinity();
  expect_error("t.ply", ply_binary(nan_pts), "point 2 has a non-finite coordinate");
  expect_error("t.ply", ply_ascii(kPoints).substr(0, 30), "no end_header");
  expect_error("t.ply", "solid cube\n", "not a PLY file");
  expect_error("t.ply", ply_header(2, "ascii") + "1 2 3 4\n", "truncated");
}

TEST(SweepFormats, KittiErrors) {
  const std::string bin = kitti_bin(kPoints);
  expect_error("t.bin", bin.substr(0, bin.size() - 4), "not a multiple of 16");
  expect_error("t.bin", "", "holds no points");
  std::vector<TestPoint> nan_pts = kPoints;
  nan_pts[0].x = std::numeric_limits<float>::quiet_NaN();
  expect_error("t.bin", kitti_bin(nan_pts), "point 0 has a non-finite coordinate");
}

TEST(SweepFormats, UnknownExtensionAndMissingFile) {
  TempDir dir;
  write_text(dir / "a.xyz", "1 2 3\n");
  expect_format_error([&] { cloud::read_sweep(dir / "a.xyz"); }, dir / "a.xyz",
                      "unknown sweep extension");
  expect_format_error([&] { cloud::read_sweep(dir / "none.pcd"); }, dir / "none.pcd",
                      "cannot be opened");
}

TEST(SweepFolder, ListsSortedSweepsAndIgnoresOtherFiles) {
  TempDir dir;
  write_text(dir / "0002.pcd", pcd_binary(kPoints));
  write_text(dir / "0001.pcd", pcd_binary(kPoints));
  write_text(dir / "SHA256SUMS", "x\n");
  write_text(dir / ".hidden", "x\n");
  const cloud::SweepFolder f = cloud::list_sweeps(dir.path());
  ASSERT_EQ(f.files.size(), 2u);
  EXPECT_EQ(f.files[0].filename(), "0001.pcd");
  EXPECT_EQ(f.format, cloud::SweepFormat::pcd);
  ASSERT_EQ(f.ignored.size(), 1u);
  EXPECT_EQ(f.ignored[0].filename(), "SHA256SUMS");
}

TEST(SweepFolder, EmptyMixedAndMissingFoldersAreErrors) {
  TempDir dir;
  expect_format_error([&] { cloud::list_sweeps(dir.path()); }, dir.path(), "holds no sweep files");
  write_text(dir / "a.pcd", pcd_binary(kPoints));
  write_text(dir / "b.ply", ply_binary(kPoints));
  expect_format_error([&] { cloud::list_sweeps(dir.path()); }, dir.path(), "mixes pcd and ply");
  expect_format_error([&] { cloud::list_sweeps(dir / "nope"); }, dir / "nope", "is not a folder");
}

TEST(SweepLayouts, UnorganisedSweepsMayDifferInSizeOnly) {
  TempDir dir;
  const auto a = read_text_file(dir, "a.pcd", pcd_binary(kPoints)).layout;
  const auto b = read_text_file(dir, "b.pcd", pcd_binary({kPoints[0]})).layout;
  const auto c = read_text_file(dir, "c.pcd", pcd_ascii(kPoints)).layout;
  const auto d = read_text_file(
      dir, "d.pcd", pcd_header(1, "binary", "x y z", "4 4 4", "F F F", "1 1 1") + std::string(12, '\1')).layout;
  EXPECT_TRUE(cloud::same_layout(a, b));
  EXPECT_TRUE(cloud::same_layout(a, c));  // encoding may differ, fields may not
  EXPECT_FALSE(cloud::same_layout(a, d));
}

}  // namespace
}  // namespace fovea::test
