// Every message encodes and decodes to itself, field by field; the encoder refuses what the
// decoder would refuse for its limits; the header layout is the documented one.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "fovea/core/mirror_plan.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/protocol/codec.hpp"

namespace fovea::protocol {
namespace {

template <class T>
T round_trip(const T& message) {
  const std::vector<std::uint8_t> bytes = encode(Message{message});
  const DecodeResult result = decode(bytes);
  EXPECT_TRUE(result.ok()) << result.error.reason;
  if (!result.ok()) return T{};
  EXPECT_TRUE(std::holds_alternative<T>(*result.message));
  return std::get<T>(*result.message);
}

ScannerConfig odd_scanner() {
  ScannerConfig c;
  c.fov_h_deg = 80.0;
  c.fov_v_deg = 40.0;
  c.sample_rate_hz = 500000.0;
  c.frame_rate_hz = 10.0;
  c.mirror_frequency_hz = 500.0;
  c.blanking_share = 0.2;
  c.optical_resolution_deg = 0.1;
  c.max_line_step_deg = 5.0;
  c.flyback_s = 0.002;
  return c;
}

void expect_scanner_eq(const ScannerConfig& a, const ScannerConfig& b) {
  EXPECT_EQ(a.fov_h_deg, b.fov_h_deg);
  EXPECT_EQ(a.fov_v_deg, b.fov_v_deg);
  EXPECT_EQ(a.sample_rate_hz, b.sample_rate_hz);
  EXPECT_EQ(a.frame_rate_hz, b.frame_rate_hz);
  EXPECT_EQ(a.mirror_frequency_hz, b.mirror_frequency_hz);
  EXPECT_EQ(a.blanking_share, b.blanking_share);
  EXPECT_EQ(a.optical_resolution_deg, b.optical_resolution_deg);
  EXPECT_EQ(a.max_line_step_deg, b.max_line_step_deg);
  EXPECT_EQ(a.flyback_s, b.flyback_s);
}

MirrorPlan zoomed_plan() {
  MirrorPlan plan = uniform_plan(ScanGeometry{}, 17);
  plan.kind = FrameKind::zoomed;
  plan.source_uniform_frame = 40;
  for (double& e : plan.elevation_rad) e *= 0.25;
  return plan;
}

StampedPose test_pose() {
  StampedPose pose;
  pose.time_s = 12.5;
  pose.world_from_sensor = Pose::Identity();
  pose.world_from_sensor.rotate(
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, 0.3, 0.9).normalized()));
  pose.world_from_sensor.translation() = Eigen::Vector3d(1.5, -2.25, 0.75);
  return pose;
}

TEST(ProtocolHeader, LayoutIsTheDocumentedOne) {
  FrameEnd end{7, 36000, 0.32};
  const auto bytes = encode(Message{end});
  ASSERT_EQ(bytes.size(), kHeaderBytes + 20);  // u64 + u32 + f64
  EXPECT_EQ(bytes[0], 'F');
  EXPECT_EQ(bytes[1], 'O');
  EXPECT_EQ(bytes[2], 'V');
  EXPECT_EQ(bytes[3], 'A');
  EXPECT_EQ(bytes[4], kProtocolVersion);
  EXPECT_EQ(bytes[5], 0x04);  // frame_end
  EXPECT_EQ(bytes[6], 0);
  EXPECT_EQ(bytes[7], 0);
  EXPECT_EQ(bytes[8], 20);  // payload length, little-endian
  EXPECT_EQ(bytes[9], 0);
  const auto payload = std::span<const std::uint8_t>(bytes).subspan(kHeaderBytes);
  const std::uint32_t crc = crc32(payload);
  EXPECT_EQ(bytes[12], crc & 0xff);
  EXPECT_EQ(bytes[15], crc >> 24);
  EXPECT_EQ(bytes[20], 7);  // frame number, little-endian
  EXPECT_EQ(bytes[28], 36000 & 0xff);
  EXPECT_EQ(bytes[29], 36000 >> 8);
}

TEST(ProtocolHeader, Crc32IsTheStandardOne) {
  // The IEEE 802.3 check value of "123456789".
  const std::string text = "123456789";
  EXPECT_EQ(crc32(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size())),
            0xCBF43926u);
}

TEST(ProtocolRoundTrip, SensorHello) {
  SensorHello m{"sim robot-crossing", odd_scanner(), 12.5, true, 2000, 44};
  const SensorHello d = round_trip(m);
  EXPECT_EQ(d.sensor_name, m.sensor_name);
  expect_scanner_eq(d.scanner, m.scanner);
  EXPECT_EQ(d.speed, 12.5);
  EXPECT_TRUE(d.has_truth);
  EXPECT_EQ(d.frames, 2000u);
  EXPECT_EQ(d.next_frame, 44u);
}

TEST(ProtocolRoundTrip, ControllerHelloAndRefused) {
  EXPECT_EQ(round_trip(ControllerHello{"node-1"}).node_name, "node-1");
  EXPECT_EQ(round_trip(ControllerRefused{"already controlled by node-1"}).reason,
            "already controlled by node-1");
}

TEST(ProtocolRoundTrip, FrameStartWithPlanAndOdometry) {
  FrameStart m;
  m.info.frame = 41;
  m.info.kind = FrameKind::zoomed;
  m.info.plan = zoomed_plan();
  m.info.plan_fallback = false;
  m.info.instant = true;
  m.info.start_time_s = 1.64;
  m.info.odometry = test_pose();
  const FrameStart d = round_trip(m);
  EXPECT_EQ(d.info.frame, 41u);
  EXPECT_EQ(d.info.kind, FrameKind::zoomed);
  EXPECT_FALSE(d.info.plan_fallback);
  EXPECT_TRUE(d.info.instant);
  EXPECT_EQ(d.info.start_time_s, 1.64);
  EXPECT_EQ(d.info.plan.kind, FrameKind::zoomed);
  EXPECT_EQ(d.info.plan.sequence, 17u);
  EXPECT_EQ(d.info.plan.source_uniform_frame, 40);
  EXPECT_EQ(d.info.plan.elevation_rad, m.info.plan.elevation_rad);
  ASSERT_TRUE(d.info.odometry);
  EXPECT_EQ(d.info.odometry->time_s, 12.5);
  EXPECT_TRUE(
      d.info.odometry->world_from_sensor.isApprox(m.info.odometry->world_from_sensor, 1e-12));

  FrameStart fallback;
  fallback.info.frame = 3;
  fallback.info.kind = FrameKind::zoomed;
  fallback.info.plan_fallback = true;
  fallback.info.plan = uniform_plan(ScanGeometry{});
  const FrameStart f = round_trip(fallback);
  EXPECT_TRUE(f.info.plan_fallback);
  EXPECT_FALSE(f.info.instant);
  EXPECT_FALSE(f.info.odometry);
  EXPECT_EQ(f.info.plan.source_uniform_frame, -1);
}

TEST(ProtocolRoundTrip, SampleBatchEveryField) {
  SampleBatch m;
  m.frame = (std::uint64_t{1} << 33) + 5;  // Sample::frame carries the low 32 bits
  Sample a;
  a.time_s = 1234.000000512;
  a.line = 79;
  a.index = 474;
  a.azimuth_rad = -0.785f;
  a.elevation_rad = 0.5f;
  a.range_m = 7.125f;
  a.intensity = 0.375f;
  a.valid = true;
  a.has_truth = true;
  a.truth_moving = true;
  a.truth_object = 12;
  Sample b;  // no return, no truth
  b.time_s = 1234.000001512;
  b.line = 79;
  b.index = 475;
  b.azimuth_rad = -0.78f;
  b.elevation_rad = 0.5f;
  m.samples = {a, b};
  const SampleBatch d = round_trip(m);
  EXPECT_EQ(d.frame, m.frame);
  ASSERT_EQ(d.samples.size(), 2u);
  const Sample& x = d.samples[0];
  EXPECT_EQ(x.frame, 5u);
  EXPECT_EQ(x.time_s, a.time_s);
  EXPECT_EQ(x.line, 79);
  EXPECT_EQ(x.index, 474);
  EXPECT_EQ(x.azimuth_rad, -0.785f);
  EXPECT_EQ(x.elevation_rad, 0.5f);
  EXPECT_EQ(x.range_m, 7.125f);
  EXPECT_EQ(x.intensity, 0.375f);
  EXPECT_TRUE(x.valid);
  EXPECT_TRUE(x.has_truth);
  EXPECT_TRUE(x.truth_moving);
  EXPECT_EQ(x.truth_object, 12);
  const Sample& y = d.samples[1];
  EXPECT_FALSE(y.valid);
  EXPECT_FALSE(y.has_truth);
  EXPECT_FALSE(y.truth_moving);
  EXPECT_EQ(y.truth_object, kNoObject);
  EXPECT_EQ(y.range_m, 0.0f);
  EXPECT_EQ(encode(Message{m}).size(), kHeaderBytes + 12 + 2 * kSampleBytes);
}

TEST(ProtocolRoundTrip, FrameEndPlanAckRejected) {
  const FrameEnd e = round_trip(FrameEnd{9, 35999, 0.4});
  EXPECT_EQ(e.frame, 9u);
  EXPECT_EQ(e.sample_count, 35999u);
  EXPECT_EQ(e.end_time_s, 0.4);

  MirrorPlanMessage p{43, zoomed_plan()};
  const MirrorPlanMessage dp = round_trip(p);
  EXPECT_EQ(dp.target_frame, 43u);
  EXPECT_EQ(dp.plan.elevation_rad, p.plan.elevation_rad);
  EXPECT_EQ(dp.plan.sequence, 17u);

  const PlanAck a = round_trip(PlanAck{17, 43, 1.25, 38.5});
  EXPECT_EQ(a.sequence, 17u);
  EXPECT_EQ(a.target_frame, 43u);
  EXPECT_EQ(a.latency_ms, 1.25);
  EXPECT_EQ(a.slack_ms, 38.5);

  const PlanRejected r =
      round_trip(PlanRejected{18, 44, PlanRejectReason::not_zoomed_slot, "frame 44 is uniform"});
  EXPECT_EQ(r.code, PlanRejectReason::not_zoomed_slot);
  EXPECT_EQ(r.reason, "frame 44 is uniform");
  EXPECT_EQ(r.target_frame, 44u);
}

TEST(ProtocolRoundTrip, NodeHelloSubscribe) {
  const NodeHello h = round_trip(NodeHello{"node", true, odd_scanner()});
  EXPECT_EQ(h.node_name, "node");
  EXPECT_TRUE(h.sensor_connected);
  expect_scanner_eq(h.scanner, odd_scanner());
  const Subscribe s = round_trip(Subscribe{"robot", kStreamFrames | kStreamRoi});
  EXPECT_EQ(s.client_name, "robot");
  EXPECT_EQ(s.streams, kStreamFrames | kStreamRoi);
}

Frame test_frame(bool incomplete) {
  Frame f;
  f.number = 7;
  f.kind = FrameKind::zoomed;
  f.plan = zoomed_plan();
  f.plan_fallback = false;
  f.start_time_s = 0.28;
  f.end_time_s = 0.32;
  const int rows = 4, cols = 5;
  for (int r = 0; r < rows; ++r) f.row_elevation_rad.push_back(0.4 - 0.1 * r);
  for (int c = 0; c < cols; ++c) f.col_azimuth_rad.push_back(0.7 - 0.3 * c);
  f.range_m = cv::Mat1f(rows, cols, 0.0f);
  f.intensity = cv::Mat1f(rows, cols, 0.0f);
  f.valid = cv::Mat1b(rows, cols, std::uint8_t{0});
  f.truth = cv::Mat1b(rows, cols, kTruthBackground);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if ((r + c) % 3 == 0) continue;  // no return
      f.range_m(r, c) = 1.0f + 0.25f * static_cast<float>(r * cols + c);
      f.intensity(r, c) = 0.05f * static_cast<float>(c);
      f.valid(r, c) = 255;
    }
  }
  f.truth(1, 2) = kTruthMoving;
  f.truth(3, 4) = kTruthUnknown;
  if (incomplete) {
    f.complete = false;
    f.missing = cv::Mat1b(rows, cols, std::uint8_t{0});
    f.missing(2, 0) = 255;
    f.missing(2, 1) = 255;
    f.range_m(2, 0) = f.range_m(2, 1) = 0.0f;
    f.intensity(2, 0) = f.intensity(2, 1) = 0.0f;
    f.valid(2, 0) = f.valid(2, 1) = 0;
    f.missing_samples = 2;
  }
  f.odometry = test_pose();
  return f;
}

TEST(ProtocolRoundTrip, RangeFrameEveryField) {
  for (const bool incomplete : {false, true}) {
    RangeFrame m;
    m.frame = test_frame(incomplete);
    m.input.input_id = 3;
    m.input.attention = "background";
    m.input.heuristics = false;
    m.input.roi_active = true;
    m.input.roi = {0.2, -0.1};
    m.input.roi_frames_left = 5;
    m.input.since_frame = 6;
    m.ready_ns = 987654321012345ull;
    m.dropped_for_client = 11;
    const RangeFrame d = round_trip(m);
    const Frame& f = d.frame;
    EXPECT_EQ(f.number, 7u);
    EXPECT_EQ(f.kind, FrameKind::zoomed);
    EXPECT_EQ(f.plan.elevation_rad, m.frame.plan.elevation_rad);
    EXPECT_EQ(f.plan.sequence, 17u);
    EXPECT_EQ(f.start_time_s, 0.28);
    EXPECT_EQ(f.end_time_s, 0.32);
    EXPECT_EQ(f.row_elevation_rad, m.frame.row_elevation_rad);
    EXPECT_EQ(f.col_azimuth_rad, m.frame.col_azimuth_rad);
    EXPECT_EQ(cv::norm(f.range_m, m.frame.range_m, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(f.intensity, m.frame.intensity, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(f.valid, m.frame.valid, cv::NORM_INF), 0.0);
    ASSERT_TRUE(f.has_truth());
    EXPECT_EQ(f.truth(1, 2), kTruthMoving);
    EXPECT_EQ(f.truth(3, 4), kTruthUnknown);
    EXPECT_EQ(f.complete, !incomplete);
    EXPECT_EQ(f.missing_samples, incomplete ? 2u : 0u);
    EXPECT_EQ(f.missing.empty(), !incomplete);
    if (incomplete) {
      EXPECT_EQ(f.missing(2, 1), 255);
    }
    ASSERT_TRUE(f.odometry);
    EXPECT_TRUE(f.odometry->world_from_sensor.isApprox(m.frame.odometry->world_from_sensor, 1e-12));
    EXPECT_EQ(d.input.input_id, 3u);
    EXPECT_EQ(d.input.attention, "background");
    EXPECT_FALSE(d.input.heuristics);
    EXPECT_TRUE(d.input.roi_active);
    EXPECT_EQ(d.input.roi.top_rad, 0.2);
    EXPECT_EQ(d.input.roi.bottom_rad, -0.1);
    EXPECT_EQ(d.input.roi_frames_left, 5u);
    EXPECT_EQ(d.input.since_frame, 6u);
    EXPECT_EQ(d.ready_ns, 987654321012345ull);
    EXPECT_EQ(d.dropped_for_client, 11u);
  }
}

TEST(ProtocolRoundTrip, RangeFrameFromRoiView) {
  // A frame whose images are views into larger buffers (non-continuous) encodes row by row.
  Frame f = test_frame(false);
  cv::Mat1f big(10, 12, 9.0f);
  f.range_m.copyTo(big(cv::Rect(3, 2, 5, 4)));
  f.range_m = big(cv::Rect(3, 2, 5, 4));
  ASSERT_FALSE(f.range_m.isContinuous());
  RangeFrame m;
  m.frame = f;
  const RangeFrame d = round_trip(m);
  EXPECT_EQ(cv::norm(d.frame.range_m, f.range_m, cv::NORM_INF), 0.0);
}

TEST(ProtocolRoundTrip, SaliencyAndRoi) {
  SaliencyMessage s;
  s.map.frame = 40;
  s.map.compute_ms = 2.5;
  s.map.saliency = cv::Mat1f(3, 2, 0.0f);
  s.map.saliency(1, 1) = 0.75f;
  s.map.saliency(2, 0) = 1.0f;
  s.map.row_elevation_rad = {0.3, 0.0, -0.3};
  const SaliencyMessage ds = round_trip(s);
  EXPECT_EQ(ds.map.frame, 40u);
  EXPECT_EQ(ds.map.compute_ms, 2.5);
  EXPECT_EQ(ds.map.row_elevation_rad, s.map.row_elevation_rad);
  EXPECT_EQ(ds.map.saliency(1, 1), 0.75f);
  EXPECT_EQ(ds.map.saliency(2, 0), 1.0f);
  EXPECT_EQ(ds.map.saliency(0, 0), 0.0f);

  RegionOfInterest r{40, 43, 17, RoiSource::user, true, false, {{0.3, 0.1}, {-0.1, -0.2}}};
  const RegionOfInterest dr = round_trip(r);
  EXPECT_EQ(dr.uniform_frame, 40u);
  EXPECT_EQ(dr.target_frame, 43u);
  EXPECT_EQ(dr.plan_sequence, 17u);
  EXPECT_EQ(dr.source, RoiSource::user);
  EXPECT_TRUE(dr.salient);
  EXPECT_FALSE(dr.plan_sent);
  ASSERT_EQ(dr.regions.size(), 2u);
  EXPECT_EQ(dr.regions[1].top_rad, -0.1);
  EXPECT_EQ(dr.regions[1].bottom_rad, -0.2);
}

TEST(ProtocolRoundTrip, UserInputEveryKind) {
  UserInput a;
  a.request_id = 4;
  a.kind = UserInputKind::set_attention;
  a.algorithm = "background";
  a.parameters = {{"attention.background.match_sigmas", 2.5}, {"planner.wta.threshold", 0.4}};
  const UserInput da = round_trip(a);
  EXPECT_EQ(da.request_id, 4u);
  EXPECT_EQ(da.kind, UserInputKind::set_attention);
  EXPECT_EQ(da.algorithm, "background");
  ASSERT_EQ(da.parameters.size(), 2u);
  EXPECT_EQ(da.parameters[0].name, "attention.background.match_sigmas");
  EXPECT_EQ(da.parameters[0].value, 2.5);
  EXPECT_EQ(da.parameters[1].value, 0.4);

  UserInput h;
  h.request_id = 5;
  h.kind = UserInputKind::set_heuristics;
  h.heuristics = false;
  EXPECT_FALSE(round_trip(h).heuristics);

  UserInput b;
  b.request_id = 6;
  b.kind = UserInputKind::roi_band;
  b.band = {0.25, -0.05};
  b.frames = 30;
  const UserInput db = round_trip(b);
  EXPECT_EQ(db.band.top_rad, 0.25);
  EXPECT_EQ(db.band.bottom_rad, -0.05);
  EXPECT_EQ(db.frames, 30u);

  UserInput w;
  w.request_id = 7;
  w.kind = UserInputKind::withdraw;
  EXPECT_EQ(round_trip(w).kind, UserInputKind::withdraw);
  EXPECT_EQ(encode(Message{w}).size(), kHeaderBytes + 5);
}

TEST(ProtocolRoundTrip, ReplyAndInputInForce) {
  const UserInputReply r = round_trip(UserInputReply{9, false, "unknown parameter x"});
  EXPECT_EQ(r.request_id, 9u);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason, "unknown parameter x");
  InputInForce f;
  f.state.input_id = 9;
  f.state.attention = "background";
  f.state.since_frame = 12;
  const InputInForce d = round_trip(f);
  EXPECT_EQ(d.state.input_id, 9u);
  EXPECT_EQ(d.state.since_frame, 12u);
  EXPECT_FALSE(d.state.roi_active);
}

TEST(ProtocolEncode, RefusesWhatBreaksALimit) {
  std::vector<std::uint8_t> out = {1, 2, 3};
  std::string why;
  ControllerHello long_name{std::string(1025, 'x')};
  EXPECT_FALSE(encode(Message{long_name}, out, {}, &why));
  EXPECT_NE(why.find("node_name: string of 1025 bytes exceeds 1024"), std::string::npos) << why;
  EXPECT_EQ(out.size(), 3u);  // untouched
  SampleBatch big;
  big.samples.resize(65537);
  EXPECT_FALSE(encode(Message{big}, out, {}, &why));
  EXPECT_NE(why.find("65537 samples exceed the limit 65536"), std::string::npos) << why;
  EXPECT_THROW(encode(Message{long_name}), std::invalid_argument);
  // And appends when it fits.
  EXPECT_TRUE(encode(Message{ControllerHello{"n"}}, out));
  EXPECT_EQ(out.size(), 3u + kHeaderBytes + 3u);
}

TEST(ProtocolTypes, NamesAndTypes) {
  EXPECT_STREQ(to_string(MessageType::sample_batch), "sample_batch");
  EXPECT_TRUE(is_message_type(0x27));
  EXPECT_FALSE(is_message_type(0x28));
  EXPECT_FALSE(is_message_type(0x00));
  EXPECT_EQ(type_of(Message{PlanAck{}}), MessageType::plan_ack);
  EXPECT_EQ(type_of(Message{InputInForce{}}), MessageType::input_in_force);
  Limits limits;
  EXPECT_EQ(limits.max_payload(MessageType::sample_batch), 12u + 65536u * 31u);
  EXPECT_EQ(limits.max_payload(MessageType::range_frame), 64u << 20);
  EXPECT_EQ(limits.max_payload(MessageType::mirror_plan), 1u << 20);
  EXPECT_EQ(limits.max_payload(static_cast<MessageType>(0x7f)), 0u);
}

}  // namespace
}  // namespace fovea::protocol

namespace fovea::protocol {
namespace {

TEST(ProtocolSharedFrame, PrefixPlusTailEqualsTheWholeEncoding) {
  RangeFrame m;
  m.frame = test_frame(true);
  m.input.attention = "background";
  SharedRangeFrame shared;
  ASSERT_TRUE(encode_range_frame_tail(m, shared));
  for (const std::uint64_t dropped : {0ull, 3ull, 1ull << 40}) {
    m.dropped_for_client = dropped;
    m.ready_ns = 5000 + dropped;
    const auto whole = encode(Message{m});
    const auto prefix = range_frame_prefix(shared, dropped, 5000 + dropped);
    std::vector<std::uint8_t> joined(prefix.begin(), prefix.end());
    joined.insert(joined.end(), shared.tail.begin(), shared.tail.end());
    EXPECT_EQ(joined, whole);
    const DecodeResult d = decode(joined);
    ASSERT_TRUE(d.ok()) << d.error.reason;
    EXPECT_EQ(std::get<RangeFrame>(*d.message).dropped_for_client, dropped);
  }
}

}  // namespace
}  // namespace fovea::protocol
