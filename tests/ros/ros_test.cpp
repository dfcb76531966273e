// CDR round trips, each encoder read back field by field, and the PointCloud2 decoder on
// clouds of other writers (organised, odd field orders and types) and on bad input.
#include <cmath>
#include <cstring>
#include <limits>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fovea/core/errors.hpp"
#include "fovea/core/units.hpp"
#include <condition_variable>
#include <mutex>

#include "fovea/ros/async_publisher.hpp"
#include "fovea/ros/cdr.hpp"
#include "fovea/ros/frame_publisher.hpp"
#include "fovea/ros/messages.hpp"

namespace fovea::ros {
namespace {

TEST(Cdr, RoundTripsEveryPrimitiveWithAlignment) {
  CdrWriter w;
  w.u8(7);
  w.f64(-1.25);  // aligned to 8 after the header
  w.u16(0xBEEF);
  w.string("frame");
  w.i32(-5);
  w.f32(0.5f);
  const std::uint8_t bytes[] = {1, 2, 3};
  w.bytes(bytes);
  w.boolean(true);
  const auto& d = w.data();
  EXPECT_EQ(d[0], 0);
  EXPECT_EQ(d[1], 1);
  EXPECT_EQ(d[4], 7);
  for (int i = 5; i < 12; ++i) EXPECT_EQ(d[std::size_t(i)], 0) << "padding at " << i;
  CdrReader r(d, "test");
  EXPECT_EQ(r.u8(), 7);
  EXPECT_EQ(r.f64(), -1.25);
  EXPECT_EQ(r.u16(), 0xBEEF);
  EXPECT_EQ(r.string(), "frame");
  EXPECT_EQ(r.i32(), -5);
  EXPECT_EQ(r.f32(), 0.5f);
  const auto b = r.bytes();
  ASSERT_EQ(b.size(), 3u);
  EXPECT_EQ(b[2], 3);
  EXPECT_TRUE(r.boolean());
  EXPECT_EQ(r.remaining(), 0u);
}

TEST(Cdr, ReadsBigEndian) {
  const std::vector<std::uint8_t> d = {0, 0, 0, 0, 0x01, 0x02, 0x03, 0x04};
  CdrReader r(d, "be");
  EXPECT_TRUE(r.big_endian());
  EXPECT_EQ(r.u32(), 0x01020304u);
}

TEST(Cdr, TruncatedAndBadInputAreNamedErrors) {
  EXPECT_THROW(CdrReader(std::vector<std::uint8_t>{0, 1}, "short"), FormatError);
  EXPECT_THROW(CdrReader(std::vector<std::uint8_t>{0, 7, 0, 0}, "enc"), FormatError);
  CdrWriter w;
  w.u32(100);  // a string length beyond the data
  CdrReader r(w.data(), "msg.cdr");
  try {
    r.string();
    FAIL() << "no throw";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("msg.cdr"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos);
  }
  CdrWriter w2;
  w2.u32(1000000);
  CdrReader r2(w2.data(), "seq");
  EXPECT_THROW(r2.sequence_length(4), FormatError);
}

TEST(Stamp, FromSecondsSplitsNanoseconds) {
  const Stamp s = Stamp::from_seconds(12.25);
  EXPECT_EQ(s.sec, 12);
  EXPECT_EQ(s.nanosec, 250000000u);
  EXPECT_EQ(s.nanoseconds(), 12250000000ull);
  EXPECT_EQ(Stamp::from_seconds(-1).nanoseconds(), 0u);
  EXPECT_EQ(Stamp::from_seconds(std::nan("")).sec, 0);
}

/// A small frame: 3 lines x 4 columns of the default geometry, with two invalid cells.
Frame test_frame(const ScanGeometry& g, std::uint64_t number) {
  Frame f;
  f.number = number;
  f.kind = kind_of_frame(number);
  f.start_time_s = g.frame_start_s(number);
  f.end_time_s = f.start_time_s + g.frame_period_s();
  const int h = 3, w = 4;
  for (int r = 0; r < h; ++r) f.row_elevation_rad.push_back(deg_to_rad(10.0 - 5.0 * r));
  for (int c = 0; c < w; ++c) f.col_azimuth_rad.push_back(deg_to_rad(30.0 - 20.0 * c));
  f.range_m = cv::Mat1f(h, w);
  f.intensity = cv::Mat1f(h, w);
  f.valid = cv::Mat1b(h, w, 255);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      f.range_m(r, c) = 1.0f + r + 0.25f * c;
      f.intensity(r, c) = 0.1f * (r + c);
    }
  f.valid(0, 1) = 0;
  f.valid(2, 3) = 0;
  f.range_m(0, 1) = 0;
  f.range_m(2, 3) = 0;
  return f;
}

TEST(PointCloudEncoder, EncodesEveryValidCellAndDecodesBack) {
  const ScanGeometry g;
  const Frame f = test_frame(g, 4);
  const auto msg = encode_point_cloud(f, g, "fovea");
  const PointCloud cloud = decode_point_cloud(msg, "test");
  EXPECT_EQ(cloud.frame_id, "fovea");
  EXPECT_EQ(cloud.stamp.nanoseconds(), Stamp::from_seconds(f.start_time_s).nanoseconds());
  EXPECT_EQ(cloud.height, 1u);
  ASSERT_EQ(cloud.points.size(), 10u);
  const auto expected = frame_points(f);
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(cloud.points[i], expected[i]) << i;
  }
  ASSERT_EQ(cloud.intensity.size(), 10u);
  EXPECT_FLOAT_EQ(cloud.intensity[0], 0.0f);
  EXPECT_FLOAT_EQ(cloud.intensity[1], 0.2f);  // (0, 2): cell (0, 1) is invalid
}

TEST(PointCloudEncoder, TimeLineAndSlotFollowTheMirror) {
  const ScanGeometry g;
  const Frame f = test_frame(g, 2);
  const auto msg = encode_point_cloud(f, g, "fovea");
  // Locate the data: the last uint8[] before is_dense; point_step 24, 10 points.
  const std::size_t data_at = msg.size() - 1 - 240;
  for (std::size_t i = 0; i < 10; ++i) {
    const std::uint8_t* p = msg.data() + data_at + 24 * i;
    float t;
    std::uint16_t line, slot;
    std::memcpy(&t, p + 16, 4);
    std::memcpy(&line, p + 20, 2);
    std::memcpy(&slot, p + 22, 2);
    const bool ltr = g.sweeps_left_to_right(f.number, line);
    // The slot's mirror azimuth is the one nearest the cell's (within half a slot's spacing).
    ASSERT_LT(line, 3);
    const double expected_t = g.sample_time_s(f.number, line, slot) - g.frame_start_s(f.number);
    EXPECT_NEAR(t, expected_t, 1e-6);
    EXPECT_LT(slot, g.samples_per_line());
    // Azimuth of this point's slot close to some column's azimuth.
    const double az = g.sample_azimuth_rad(slot, ltr);
    double best = 1e9;
    for (double c : f.col_azimuth_rad) best = std::min(best, std::abs(c - az));
    EXPECT_LT(best, deg_to_rad(0.5));
  }
}

/// A PointCloud2 from another writer: fields in the given order with the given types.
struct FieldSpec {
  std::string name;
  std::uint32_t offset;
  std::uint8_t type;
};
std::vector<std::uint8_t> foreign_cloud(const std::vector<FieldSpec>& fields, std::uint32_t w,
                                        std::uint32_t h, std::uint32_t point_step,
                                        std::uint32_t row_step,
                                        const std::vector<std::uint8_t>& data,
                                        bool big_endian = false) {
  CdrWriter c;
  c.i32(5);
  c.u32(6);
  c.string("velodyne");
  c.u32(h);
  c.u32(w);
  c.sequence_length(static_cast<std::uint32_t>(fields.size()));
  for (const auto& f : fields) {
    c.string(f.name);
    c.u32(f.offset);
    c.u8(f.type);
    c.u32(1);
  }
  c.boolean(big_endian);
  c.u32(point_step);
  c.u32(row_step);
  c.bytes(data);
  c.boolean(false);
  return c.take();
}

template <typename T>
void put(std::vector<std::uint8_t>& d, std::size_t at, T v) {
  std::memcpy(d.data() + at, &v, sizeof v);
}

TEST(PointCloudDecoder, OrganisedOddOrderDoublesAndRowPadding) {
  // 2 x 2 organised cloud, 32-byte points: ring u16 @0, z f64 @8, intensity u8 @2, y f32 @16,
  // x f32 @20, padding; rows padded to 80 bytes; one NaN point.
  const std::vector<FieldSpec> fields = {
      {"ring", 0, 4}, {"z", 8, 8}, {"intensity", 2, 2}, {"y", 16, 7}, {"x", 20, 7}};
  std::vector<std::uint8_t> data(160, 0);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c) {
      const std::size_t at = std::size_t(r) * 80 + std::size_t(c) * 32;
      put<double>(data, at + 8, 0.5 * r);
      put<std::uint8_t>(data, at + 2, static_cast<std::uint8_t>(10 * (r * 2 + c)));
      put<float>(data, at + 16, static_cast<float>(c));
      put<float>(data, at + 20, 3.0f + r);
      put<std::uint16_t>(data, at, static_cast<std::uint16_t>(r * 2 + c));
    }
  put<float>(data, 80 + 32 + 20, std::numeric_limits<float>::quiet_NaN());
  const PointCloud cloud = decode_point_cloud(foreign_cloud(fields, 2, 2, 32, 80, data), "bag");
  EXPECT_EQ(cloud.frame_id, "velodyne");
  EXPECT_EQ(cloud.stamp.sec, 5);
  EXPECT_EQ(cloud.width, 2u);
  EXPECT_EQ(cloud.height, 2u);
  EXPECT_EQ(cloud.non_finite, 1u);
  ASSERT_EQ(cloud.points.size(), 3u);
  EXPECT_EQ(cloud.points[2], Eigen::Vector3f(4.0f, 0.0f, 0.5f));
  ASSERT_EQ(cloud.intensity.size(), 3u);
  EXPECT_EQ(cloud.intensity[2], 20.0f);
  EXPECT_EQ(cloud.ring, (std::vector<std::uint16_t>{0, 1, 2}));  // the NaN point (3) is left out
}

TEST(PointCloudDecoder, UnorganisedWithoutIntensity) {
  const std::vector<FieldSpec> fields = {{"x", 0, 7}, {"y", 4, 7}, {"z", 8, 7}};
  std::vector<std::uint8_t> data(3 * 12, 0);
  for (int i = 0; i < 3; ++i) put<float>(data, std::size_t(i) * 12, 1.0f + i);
  const PointCloud cloud = decode_point_cloud(foreign_cloud(fields, 3, 1, 12, 36, data), "u");
  ASSERT_EQ(cloud.points.size(), 3u);
  EXPECT_TRUE(cloud.intensity.empty());
  EXPECT_EQ(cloud.points[1].x(), 2.0f);
}

void expect_error(const std::vector<std::uint8_t>& msg, const std::string& text) {
  try {
    decode_point_cloud(msg, "bad.mcap /points");
    FAIL() << "no error for " << text;
  } catch (const FormatError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.mcap /points"), std::string::npos) << what;
    EXPECT_NE(what.find(text), std::string::npos) << what;
  }
}

TEST(PointCloudDecoder, BadInputsAreNamedErrors) {
  const std::vector<FieldSpec> xyz = {{"x", 0, 7}, {"y", 4, 7}, {"z", 8, 7}};
  const std::vector<std::uint8_t> data(24, 0);
  expect_error(foreign_cloud({{"x", 0, 7}, {"y", 4, 7}}, 2, 1, 12, 24, data), "no field 'z'");
  expect_error(foreign_cloud(xyz, 2, 1, 12, 24, data, true), "big-endian");
  expect_error(foreign_cloud({{"x", 0, 7}, {"y", 4, 7}, {"z", 10, 7}}, 2, 1, 12, 24, data),
               "outside");
  expect_error(foreign_cloud({{"x", 0, 7}, {"y", 4, 7}, {"z", 8, 9}}, 2, 1, 12, 24, data),
               "unknown datatype");
  expect_error(foreign_cloud(xyz, 2, 1, 12, 20, data), "row_step");
  expect_error(foreign_cloud(xyz, 3, 1, 12, 36, data), "data holds 24 bytes");
  std::vector<std::uint8_t> ring_data(32, 0);
  put<float>(ring_data, 12, 1.0f);
  put<float>(ring_data, 28, 2.5f);  // point 1's ring
  expect_error(foreign_cloud({{"x", 0, 7}, {"y", 4, 7}, {"z", 8, 7}, {"ring", 12, 7}}, 2, 1, 16,
                             32, ring_data),
               "point 1 has ring 2.5");
  auto msg = foreign_cloud(xyz, 2, 1, 12, 24, data);
  msg.resize(msg.size() - 10);
  expect_error(msg, "truncated");
}

TEST(Encoders, RangeIntensityAndSaliencyImages) {
  const ScanGeometry g;
  const Frame f = test_frame(g, 0);
  const auto range = encode_range_image(f, 0.001, "fovea");
  CdrReader r(range, "range");
  EXPECT_EQ(r.i32(), 0);
  r.u32();
  EXPECT_EQ(r.string(), "fovea");
  EXPECT_EQ(r.u32(), 4u);
  EXPECT_EQ(r.u32(), 3u);
  EXPECT_EQ(r.string(), "16UC1");
  EXPECT_EQ(r.u32(), 8u);
  const auto px = r.bytes();
  ASSERT_EQ(px.size(), 24u);
  std::uint16_t v;
  std::memcpy(&v, px.data() + 2 * 2, 2);  // (0, 2): 1.5 m
  EXPECT_EQ(v, 1500);
  std::memcpy(&v, px.data() + 2, 2);  // (0, 1): invalid
  EXPECT_EQ(v, 0);

  const auto inten = encode_intensity_image(f, "fovea");
  CdrReader ri(inten, "intensity");
  ri.i32(); ri.u32(); ri.string(); ri.u32(); ri.u32();
  EXPECT_EQ(ri.string(), "mono8");
  EXPECT_EQ(ri.u32(), 4u);
  EXPECT_EQ(ri.bytes()[5], 51);  // (1, 1): 0.2 * 255

  SaliencyMap map;
  map.saliency = cv::Mat1f(2, 3, 0.25f);
  map.saliency(1, 2) = 0.75f;
  const auto sal = encode_saliency_image(map, Stamp{1, 2}, "fovea");
  CdrReader rs(sal, "saliency");
  EXPECT_EQ(rs.i32(), 1);
  EXPECT_EQ(rs.u32(), 2u);
  rs.string(); rs.u32(); rs.u32();
  EXPECT_EQ(rs.string(), "32FC1");
  EXPECT_EQ(rs.u32(), 12u);
  const auto sp = rs.bytes();
  float last;
  std::memcpy(&last, sp.data() + 20, 4);
  EXPECT_EQ(last, 0.75f);
}

TEST(Encoders, FrameTransform) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translate(Eigen::Vector3d(1, 2, 3));
  pose.rotate(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  const auto msg = encode_frame_transform(pose, Stamp{3, 4}, "world", "fovea");
  CdrReader r(msg, "tf");
  EXPECT_EQ(r.i32(), 3);
  EXPECT_EQ(r.u32(), 4u);
  EXPECT_EQ(r.string(), "world");
  EXPECT_EQ(r.string(), "fovea");
  EXPECT_EQ(r.f64(), 1.0);
  EXPECT_EQ(r.f64(), 2.0);
  EXPECT_EQ(r.f64(), 3.0);
  EXPECT_NEAR(r.f64(), 0.0, 1e-12);
  EXPECT_NEAR(r.f64(), 0.0, 1e-12);
  EXPECT_NEAR(r.f64(), std::sin(0.25), 1e-12);
  EXPECT_NEAR(r.f64(), std::cos(0.25), 1e-12);
  EXPECT_EQ(r.remaining(), 0u);
}

/// Reads a SceneUpdate of one line entity back; returns the line strips' point counts and
/// the first point's elevation of each.
struct SceneLines {
  std::string id;
  std::vector<std::uint32_t> points;
  std::vector<double> first_elevation;
};
SceneLines read_scene(const std::vector<std::uint8_t>& msg) {
  CdrReader r(msg, "scene");
  SceneLines s;
  EXPECT_EQ(r.sequence_length(), 0u);
  EXPECT_EQ(r.sequence_length(), 1u);
  r.i32(); r.u32();
  EXPECT_EQ(r.string(), "fovea");
  s.id = r.string();
  r.i32(); r.u32(); r.boolean();
  for (int k = 0; k < 5; ++k) EXPECT_EQ(r.sequence_length(), 0u);
  const std::uint32_t n = r.sequence_length();
  for (std::uint32_t i = 0; i < n; ++i) {
    r.u8();
    for (int k = 0; k < 7; ++k) r.f64();
    r.f64();
    r.boolean();
    const std::uint32_t np = r.sequence_length();
    s.points.push_back(np);
    for (std::uint32_t p = 0; p < np; ++p) {
      const double x = r.f64(), y = r.f64(), z = r.f64();
      if (p == 0) s.first_elevation.push_back(std::atan2(z, std::hypot(x, y)));
    }
    for (int k = 0; k < 4; ++k) r.f64();
    EXPECT_EQ(r.sequence_length(), 0u);
    EXPECT_EQ(r.sequence_length(), 0u);
  }
  for (int k = 0; k < 3; ++k) EXPECT_EQ(r.sequence_length(), 0u);
  EXPECT_EQ(r.remaining(), 0u);
  return s;
}

TEST(Encoders, PlanAndRoiScenes) {
  planner::PlanResult plan;
  plan.plan.elevation_rad = {0.2, 0.1, 0.0};
  plan.salient = true;
  plan.regions = {{0.25, -0.05}};
  const SceneStyle style;
  const SceneLines lines = read_scene(encode_plan_scene(plan, Stamp{}, "fovea", style));
  EXPECT_EQ(lines.id, "plan");
  ASSERT_EQ(lines.first_elevation.size(), 3u);
  EXPECT_NEAR(lines.first_elevation[1], 0.1, 1e-9);
  const SceneLines roi = read_scene(encode_roi_scene(plan, Stamp{}, "fovea", style));
  EXPECT_EQ(roi.id, "roi");
  ASSERT_EQ(roi.points.size(), 1u);
  EXPECT_NEAR(roi.first_elevation[0], 0.25, 1e-9);
  plan.salient = false;
  EXPECT_TRUE(read_scene(encode_roi_scene(plan, Stamp{}, "fovea", style)).points.empty());
}

TEST(Schemas, Ros2msgTextsAreConcatenatedDefinitions) {
  const std::string pc(point_cloud2_schema().text);
  EXPECT_EQ(pc.find("std_msgs/Header header\n"), 0u);
  EXPECT_NE(pc.find("\n" + std::string(80, '=') + "\nMSG: sensor_msgs/PointField\n"),
            std::string::npos);
  const std::string scene(scene_update_schema().text);
  EXPECT_NE(scene.find("MSG: foxglove_msgs/LinePrimitive\n"), std::string::npos);
}

/// A sink that keeps what it is given.
struct MemorySink : ChannelSink {
  std::vector<Channel> channels;
  std::vector<std::pair<ChannelId, std::vector<std::uint8_t>>> messages;
  ChannelId advertise(const Channel& c) override {
    channels.push_back(c);
    return static_cast<ChannelId>(channels.size() + 100);
  }
  void publish(ChannelId id, std::uint64_t, std::uint64_t, std::span<const std::uint8_t> d) override {
    messages.emplace_back(id, std::vector<std::uint8_t>(d.begin(), d.end()));
  }
};

TEST(FramePublisher, PublishesEachTopicOfAnEvent) {
  MemorySink sink;
  FramePublisher pub(sink, {});
  ASSERT_EQ(sink.channels.size(), 9u);
  const ScanGeometry g;
  Frame f = test_frame(g, 0);
  f.odometry = StampedPose{0.02, Pose::Identity()};
  SaliencyMap map;
  map.saliency = cv::Mat1f(3, 4, 0.5f);
  planner::PlanResult plan;
  plan.plan.elevation_rad = {0.1, 0.0, -0.1};
  pub.publish(FrameEvent{&f, &g, &map, &plan, 3}, 1000);
  std::vector<std::string> topics;
  for (const auto& [id, data] : sink.messages) topics.push_back(sink.channels[id - 101].topic);
  EXPECT_EQ(topics, (std::vector<std::string>{"/fovea/points/uniform", "/fovea/range",
                                              "/fovea/intensity", "/fovea/saliency", "/fovea/plan",
                                              "/fovea/roi", "/tf", "/fovea/stats"}));
  const auto& stats = sink.messages.back().second;
  const auto j = nlohmann::json::parse(std::string(stats.begin(), stats.end()));
  EXPECT_EQ(j.at("points"), 10);
  EXPECT_EQ(j.at("plan_target"), 3);
  sink.messages.clear();
  Frame z = test_frame(g, 1);
  pub.publish(FrameEvent{&z, &g, nullptr, nullptr, 0}, 2000);
  EXPECT_EQ(sink.channels[sink.messages.front().first - 101].topic, "/fovea/points/zoomed");
  EXPECT_EQ(sink.messages.size(), 4u);  // points, range, intensity, stats
}

TEST(PublisherConfig, ValidateNamesTheField) {
  PublisherConfig c;
  c.frame_id = "";
  EXPECT_THROW(c.validate(), ConfigError);
  c.frame_id = "world";
  EXPECT_THROW(c.validate(), ConfigError);
  c.frame_id = "fovea";
  c.range_unit_m = 0;
  EXPECT_THROW(c.validate(), ConfigError);
}

}  // namespace
}  // namespace fovea::ros

namespace fovea::ros {
namespace {

/// A sink whose first publish waits until released (a slow disk).
struct GatedSink : ChannelSink {
  std::mutex m;
  std::condition_variable cv;
  bool entered = false, released = false;
  std::size_t messages = 0;
  ChannelId advertise(const Channel&) override { return 0; }
  void publish(ChannelId, std::uint64_t, std::uint64_t, std::span<const std::uint8_t>) override {
    std::unique_lock lock(m);
    entered = true;
    cv.notify_all();
    cv.wait(lock, [&] { return released; });
    ++messages;
  }
};

TEST(AsyncFramePublisher, CopiesQueuesAndDropsWhenFull) {
  GatedSink sink;
  AsyncFramePublisher pub(sink, {}, 1);
  const ScanGeometry g;
  Frame f = test_frame(g, 1);
  pub.publish(FrameEvent{&f, &g, nullptr, nullptr, 0}, 1);  // the worker takes it and waits
  {
    std::unique_lock lock(sink.m);
    ASSERT_TRUE(sink.cv.wait_for(lock, std::chrono::seconds(30), [&] { return sink.entered; }));
  }
  f.range_m.setTo(0);  // the queued copy must not see this
  pub.publish(FrameEvent{&f, &g, nullptr, nullptr, 0}, 2);  // queued
  pub.publish(FrameEvent{&f, &g, nullptr, nullptr, 0}, 3);  // dropped: the queue holds one
  {
    std::lock_guard lock(sink.m);
    sink.released = true;
  }
  sink.cv.notify_all();
  pub.stop();
  const auto s = pub.stats();
  EXPECT_EQ(s.events, 2u);
  EXPECT_EQ(s.dropped, 1u);
  EXPECT_EQ(s.messages, 8u);  // points, range, intensity, stats per frame
  EXPECT_EQ(sink.messages, 8u);
}

}  // namespace
}  // namespace fovea::ros
