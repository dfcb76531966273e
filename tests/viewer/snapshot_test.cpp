#include "fovea/viewer/snapshot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include <opencv2/imgproc.hpp>

namespace fovea::viewer {
namespace {

TEST(EncodeRange, LevelsAreOnePlus254TimesRangeOverScaleAndZeroWhenInvalid) {
  cv::Mat1f range(1, 5);
  range << 0.0f, 2.5f, 5.0f, 10.0f, 3.0f;
  cv::Mat1b valid(1, 5);
  valid << 255, 255, 255, 255, 0;
  const Plane8 p = encode_range(range, valid, 5.0);
  ASSERT_EQ(p.width, 5);
  ASSERT_EQ(p.height, 1);
  // 0 m valid -> 1; 2.5 m of 5 -> 1 + 127 = 128; 5 m -> 255; beyond the scale -> 255; invalid 0.
  EXPECT_EQ(std::vector<int>(p.data.begin(), p.data.end()),
            (std::vector<int>{1, 128, 255, 255, 0}));
}

TEST(EncodeRange, WithoutMaskPositiveRangesAreValid) {
  cv::Mat1f range(2, 1);
  range << 0.0f, 1.0f;
  const Plane8 p = encode_range(range, {}, 2.0);
  EXPECT_EQ(p.data[0], 0);
  EXPECT_EQ(p.data[1], 128);  // 1 + round(127)
}

TEST(EncodeRange, RejectsBadScaleAndMismatchedMask) {
  cv::Mat1f range(2, 2, 1.0f);
  EXPECT_THROW(encode_range(range, {}, 0.0), std::invalid_argument);
  EXPECT_THROW(encode_range(range, cv::Mat1b(3, 2, 255), 5.0), std::invalid_argument);
}

TEST(EncodeUnit, RoundsClampsAndZeroesInvalidAndNaN) {
  cv::Mat1f v(1, 6);
  v << 0.0f, 0.5f, 1.0f, 1.7f, -0.2f, std::numeric_limits<float>::quiet_NaN();
  const Plane8 p = encode_unit(v);
  EXPECT_EQ(std::vector<int>(p.data.begin(), p.data.end()),
            (std::vector<int>{0, 128, 255, 255, 0, 0}));
  cv::Mat1b valid(1, 6, 255);
  valid(0, 2) = 0;
  EXPECT_EQ(encode_unit(v, valid).data[2], 0);
}

TEST(Luts, AreOpenCvsColourMapsAsRgb) {
  ASSERT_EQ(range_lut().size(), 768u);
  ASSERT_EQ(saliency_lut().size(), 768u);
  cv::Mat1b level(1, 1, static_cast<std::uint8_t>(200));
  cv::Mat3b bgr;
  cv::applyColorMap(level, bgr, cv::COLORMAP_INFERNO);
  EXPECT_EQ(saliency_lut()[600], bgr(0, 0)[2]);
  EXPECT_EQ(saliency_lut()[601], bgr(0, 0)[1]);
  EXPECT_EQ(saliency_lut()[602], bgr(0, 0)[0]);
  // INFERNO starts black.
  EXPECT_LT(saliency_lut()[0] + saliency_lut()[1] + saliency_lut()[2], 20);
}

Snapshot sample_snapshot() {
  Snapshot s;
  s.sequence = 42;
  s.source = "robot-crossing";
  s.fov_h_rad = 1.5707963267948966;
  s.fov_v_rad = 1.0908307824964558;
  s.az_center_rad = 0.125;
  s.el_center_rad = -0.0829031395;  // an off-centre field, -4.75 deg
  s.line_period_s = 0.0005;
  s.frame_period_s = 0.04;
  s.latest_frame = 13;
  FrameView u;
  u.number = 12;
  u.kind = FrameKind::uniform;
  u.range_scale_m = 7.25;
  u.range = Plane8{3, 2, {0, 1, 2, 3, 4, 255}};
  u.intensity = Plane8{3, 2, {9, 8, 7, 6, 5, 4}};
  u.truth = Plane8{3, 2, {0, 0, 255, 170, 0, 0}};
  u.row_elevation_rad = {0.25f, -0.25f};
  s.uniform = u;
  FrameView z = u;
  z.number = 13;
  z.kind = FrameKind::zoomed;
  z.complete = false;
  z.plan_fallback = true;
  z.truth = Plane8{};
  z.row_elevation_rad = {0.01f, -0.02f};
  s.zoomed = z;
  s.saliency = Plane8{3, 2, {0, 50, 100, 150, 200, 250}};
  s.salient = true;
  s.regions = {{0.125, -0.0625}};
  s.row_score = {0.5f, 0.25f};
  s.density_per_deg = {3.0f, 0.0f};
  s.plan_elevation_rad = {0.1f, 0.05f, 0.0f};
  s.plan_target = 15;
  s.increase_achieved = 6.5;
  s.increase_maximum = 7.75;
  s.stages = {{"receiver", 0.125, 40.0}, {"attention", 0.5, 50.0}};
  s.counters = {{"frames", 14}, {"deadline misses", 1}};
  s.history.frame = {12.0f, 13.0f};
  s.history.achieved = {1.0f, 6.5f};
  s.history.maximum = {2.0f, 7.75f};
  s.history.receiver_ms = {0.1f, 0.2f};
  s.history.attention_ms = {0.3f, 0.4f};
  s.history.planner_ms = {0.01f, 0.02f};
  s.history.scan_ms = {16.0f, 17.0f};
  s.control.heuristics = false;
  s.control.threshold = 0.45;
  s.control.paused = true;
  s.control.since_frame = 8;
  s.control.attention_choices = {"background"};
  s.control.planner_choices = {"wta"};
  return s;
}

TEST(SnapshotCodec, RoundTripsEveryField) {
  const Snapshot s = sample_snapshot();
  const std::vector<std::uint8_t> m = encode_snapshot(s);
  ASSERT_GE(m.size(), 12u);
  EXPECT_EQ(std::memcmp(m.data(), "FOVS", 4), 0);
  EXPECT_EQ(m[4] | (m[5] << 8), kSnapshotFormatVersion);
  EXPECT_EQ(m.size() % 4, 0u);  // sections padded: float32 data aligned for the page
  std::string error;
  const auto back = decode_snapshot(m, &error);
  ASSERT_TRUE(back) << error;
  EXPECT_EQ(*back, s);
}

TEST(SnapshotCodec, NaNHistoryEntriesSurvive) {
  Snapshot s = sample_snapshot();
  s.history.achieved[0] = std::numeric_limits<float>::quiet_NaN();
  const auto back = decode_snapshot(encode_snapshot(s));
  ASSERT_TRUE(back);
  EXPECT_TRUE(std::isnan(back->history.achieved[0]));
  EXPECT_EQ(back->history.achieved[1], 6.5f);
}

TEST(SnapshotCodec, EmptySnapshotRoundTripsWithoutFrames) {
  const Snapshot s;
  const auto back = decode_snapshot(encode_snapshot(s));
  ASSERT_TRUE(back);
  EXPECT_FALSE(back->uniform);
  EXPECT_FALSE(back->zoomed);
  EXPECT_FALSE(back->increase_achieved);
  EXPECT_EQ(*back, s);
}

TEST(SnapshotCodec, PlaneWithWrongDataSizeIsSentEmpty) {
  Snapshot s = sample_snapshot();
  s.saliency = Plane8{3, 2, {1, 2, 3}};
  const auto back = decode_snapshot(encode_snapshot(s));
  ASSERT_TRUE(back);
  EXPECT_TRUE(back->saliency.empty());
}

TEST(SnapshotCodec, SizeIsDominatedByThePlanes) {
  // A default-sized frame (450 x 80): three planes per frame + saliency, one byte per pixel.
  Snapshot s = sample_snapshot();
  const Plane8 big{450, 80, std::vector<std::uint8_t>(450 * 80, 7)};
  s.uniform->range = s.uniform->intensity = s.uniform->truth = big;
  s.zoomed->range = s.zoomed->intensity = s.zoomed->truth = big;
  s.saliency = big;
  const std::size_t planes = 7 * 450 * 80;
  const std::size_t bytes = encode_snapshot(s).size();
  EXPECT_GT(bytes, planes);
  EXPECT_LT(bytes, planes + 6000);  // header, META, LUTs (2 x 768), short vectors
}

TEST(SnapshotCodec, RejectsMalformedMessages) {
  const std::vector<std::uint8_t> good = encode_snapshot(sample_snapshot());
  std::string error;
  EXPECT_FALSE(decode_snapshot(std::span(good.data(), 8), &error));
  EXPECT_NE(error.find("FOVS"), std::string::npos);

  auto bad_magic = good;
  bad_magic[0] = 'X';
  EXPECT_FALSE(decode_snapshot(bad_magic, &error));

  auto bad_version = good;
  bad_version[4] = 99;
  EXPECT_FALSE(decode_snapshot(bad_version, &error));
  EXPECT_NE(error.find("version 99"), std::string::npos);

  auto truncated = good;
  truncated.resize(good.size() - 4);
  EXPECT_FALSE(decode_snapshot(truncated, &error));
  EXPECT_NE(error.find("total length"), std::string::npos);

  // A section claiming more bytes than the message holds (length field patched consistently).
  auto lying = good;
  const std::uint32_t huge = 0x7fffffff;
  std::memcpy(lying.data() + 12 + 16, &huge, 4);  // first section's byte count
  EXPECT_FALSE(decode_snapshot(lying, &error));
  EXPECT_NE(error.find("META"), std::string::npos);
}

}  // namespace
}  // namespace fovea::viewer
