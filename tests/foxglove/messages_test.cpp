#include "fovea/foxglove/messages.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include <nlohmann/json.hpp>

#include "fovea/core/frame.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/core/units.hpp"
#include "fovea/foxglove/publisher.hpp"

namespace fovea::foxglove {
namespace {

using nlohmann::json;

std::optional<protocol::UserInput> parse(const std::string& text, std::string* error) {
  return parse_user_input(text, error);
}

TEST(FoxgloveUserInput, ParsesEachKind) {
  std::string error;
  auto roi = parse(R"({"roi":{"top_deg":5,"bottom_deg":-2.5,"frames":3},"request_id":9})", &error);
  ASSERT_TRUE(roi) << error;
  EXPECT_EQ(roi->kind, protocol::UserInputKind::roi_band);
  EXPECT_NEAR(roi->band.top_rad, deg_to_rad(5.0), 1e-12);
  EXPECT_NEAR(roi->band.bottom_rad, deg_to_rad(-2.5), 1e-12);
  EXPECT_EQ(roi->frames, 3u);
  EXPECT_EQ(roi->request_id, 9u);
  auto set = parse(R"({"attention":"background","parameters":{"planner.wta.threshold":0.4}})", &error);
  ASSERT_TRUE(set) << error;
  EXPECT_EQ(set->kind, protocol::UserInputKind::set_attention);
  EXPECT_EQ(set->algorithm, "background");
  ASSERT_EQ(set->parameters.size(), 1u);
  EXPECT_EQ(set->parameters[0].name, "planner.wta.threshold");
  auto params = parse(R"({"parameters":{"planner.wta.winner_by_mass":true}})", &error);
  ASSERT_TRUE(params) << error;
  EXPECT_TRUE(params->algorithm.empty());
  EXPECT_EQ(params->parameters[0].value, 1.0);
  auto h = parse(R"({"heuristics":false})", &error);
  ASSERT_TRUE(h) << error;
  EXPECT_EQ(h->kind, protocol::UserInputKind::set_heuristics);
  EXPECT_FALSE(h->heuristics);
  auto w = parse(R"({"withdraw":true})", &error);
  ASSERT_TRUE(w) << error;
  EXPECT_EQ(w->kind, protocol::UserInputKind::withdraw);
}

TEST(FoxgloveUserInput, NamesTheBadField) {
  const std::pair<const char*, const char*> cases[] = {
      {"[]", "not a JSON object"},
      {R"({"roi":{"top_deg":"5","bottom_deg":0}})", "roi.top_deg must be a number"},
      {R"({"roi":{"top_deg":5}})", "roi.bottom_deg is missing"},
      {R"({"roi":{"top_deg":5,"bottom_deg":0,"frames":-1}})", "roi.frames"},
      {R"({"roi":{"top_deg":5,"bottom_deg":0,"speed":1}})", "unknown field roi.speed"},
      {R"({"roi":5})", "roi must be an object"},
      {R"({"heuristics":"off"})", "heuristics must be true or false"},
      {R"({"withdraw":false})", "withdraw must be true"},
      {R"({"parameters":{"x":"y"}})", "parameters.x must be a number"},
      {R"({"zoom":1})", "unknown field 'zoom'"},
      {R"({"heuristics":true,"withdraw":true})", "exactly one of"},
      {R"({"request_id":1})", "exactly one of"},
      {R"({"request_id":0,"withdraw":true})", "request_id"},
  };
  for (const auto& [text, expected] : cases) {
    std::string error;
    EXPECT_FALSE(parse(text, &error)) << text;
    EXPECT_NE(error.find(expected), std::string::npos) << text << " -> " << error;
  }
}

TEST(FoxgloveMessages, RawImageCarriesThePixels) {
  cv::Mat1w image(2, 3);
  for (int i = 0; i < 6; ++i) image(i / 3, i % 3) = static_cast<std::uint16_t>(1000 + i);
  const json j = json::parse(raw_image_json(image, 1500000000ull, "fovea"));
  EXPECT_EQ(j["encoding"], "16UC1");
  EXPECT_EQ(j["width"], 3);
  EXPECT_EQ(j["height"], 2);
  EXPECT_EQ(j["step"], 6);
  EXPECT_EQ(j["timestamp"]["sec"], 1);
  EXPECT_EQ(j["timestamp"]["nsec"], 500000000);
  EXPECT_EQ(j["data"].get<std::string>().size(), 16u);  // base64 of 12 bytes
  EXPECT_THROW(raw_image_json(cv::Mat3b(1, 1), 0, "x"), std::invalid_argument);
}

TEST(FoxgloveMessages, RangeInMillimetres) {
  Frame f;
  f.range_m = cv::Mat1f(1, 4);
  f.range_m << 1.2345f, 0.0f, 70.0f, -1.0f;
  const cv::Mat mm = range_mm_16u(f);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 0), 1235);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 1), 0);
  EXPECT_EQ(mm.at<std::uint16_t>(0, 2), 0);  // beyond 65.535 m
  EXPECT_EQ(mm.at<std::uint16_t>(0, 3), 0);
}

TEST(FoxgloveMessages, FrameTransformFromOdometry) {
  Frame f;
  EXPECT_FALSE(frame_transform_json(f, {}));
  StampedPose pose;
  pose.time_s = 2.25;
  pose.world_from_sensor = Pose::Identity();
  pose.world_from_sensor.translate(Eigen::Vector3d(1, 2, 3));
  pose.world_from_sensor.rotate(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  f.odometry = pose;
  const json j = json::parse(*frame_transform_json(f, {}));
  EXPECT_EQ(j["parent_frame_id"], "world");
  EXPECT_EQ(j["child_frame_id"], "fovea");
  EXPECT_EQ(j["translation"]["z"], 3.0);
  EXPECT_NEAR(j["rotation"]["z"].get<double>(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(j["rotation"]["w"].get<double>(), std::sqrt(0.5), 1e-12);
  EXPECT_EQ(j["timestamp"]["nsec"], 250000000);
}

TEST(FoxgloveMessages, PlanSceneDrawsEachPlannedLineAtItsElevation) {
  ScanGeometry g;
  Frame f;
  f.number = 4;
  f.start_time_s = 0.2;
  planner::PlanResult plan;
  plan.plan.elevation_rad = {deg_to_rad(3.0), deg_to_rad(1.0), deg_to_rad(-2.0)};
  plan.regions = {{deg_to_rad(3.0), deg_to_rad(-2.0)}};
  plan.salient = true;
  const ros::FrameEvent e{&f, &g, nullptr, &plan, 7};
  const json scene = json::parse(*plan_scene_json(e, {}));
  const json& lines = scene["entities"][0]["lines"];
  ASSERT_EQ(lines.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    for (const json& p : lines[i]["points"]) {
      const double el = std::atan2(p["z"].get<double>(),
                                   std::hypot(p["x"].get<double>(), p["y"].get<double>()));
      EXPECT_NEAR(el, plan.plan.elevation_rad[i], 1e-9);
    }
  }
  EXPECT_EQ(scene["entities"][0]["metadata"][0]["value"], "7");
  const json roi = json::parse(*roi_scene_json(e, {}));
  EXPECT_EQ(roi["entities"][0]["id"], "roi");
  EXPECT_EQ(roi["entities"][0]["lines"].size(), 1u);
  const ros::FrameEvent zoomed{&f, &g, nullptr, nullptr, 0};
  EXPECT_FALSE(plan_scene_json(zoomed, {}));
}

/// A sink that keeps what it is given.
class Recorder : public ros::ChannelSink {
 public:
  ros::ChannelId advertise(const ros::Channel& c) override {
    channels.push_back(c);
    return static_cast<ros::ChannelId>(channels.size());
  }
  void publish(ros::ChannelId id, std::uint64_t, std::uint64_t,
               std::span<const std::uint8_t> data) override {
    messages.emplace_back(id, std::string(data.begin(), data.end()));
  }
  std::vector<ros::Channel> channels;
  std::vector<std::pair<ros::ChannelId, std::string>> messages;
};

TEST(FoxglovePublisher, AdvertisesTheTopicsAndSkipsUnwantedOnes) {
  Recorder sink;
  Publisher all(sink);
  ASSERT_EQ(sink.channels.size(), 9u);
  EXPECT_EQ(sink.channels[0].topic, "/fovea/points/uniform");
  EXPECT_EQ(sink.channels[0].message_encoding, "cdr");
  EXPECT_EQ(sink.channels[0].schema_name, "sensor_msgs/msg/PointCloud2");
  EXPECT_EQ(sink.channels[5].schema_name, "foxglove.SceneUpdate");
  EXPECT_EQ(json::parse(sink.channels[5].schema)["title"], "foxglove.SceneUpdate");
  EXPECT_EQ(sink.channels[7].topic, "/tf");

  ScanGeometry g;
  Frame f;
  f.kind = FrameKind::zoomed;
  f.range_m = cv::Mat1f(2, 2, 1.0f);
  f.intensity = cv::Mat1f(2, 2, 0.5f);
  f.valid = cv::Mat1b(2, 2, 255);
  f.row_elevation_rad = {0.01, -0.01};
  f.col_azimuth_rad = {0.01, -0.01};
  sink.messages.clear();
  all.publish({&f, &g, nullptr, nullptr, 0}, 1);
  ASSERT_EQ(sink.messages.size(), 3u);  // zoomed points, range, intensity
  EXPECT_EQ(sink.messages[0].first, 2u);

  Recorder sink2;
  Publisher only_range(sink2, {}, [](ros::ChannelId id) { return id == 3; });
  only_range.publish({&f, &g, nullptr, nullptr, 0}, 1);
  ASSERT_EQ(sink2.messages.size(), 1u);
  EXPECT_EQ(json::parse(sink2.messages[0].second)["encoding"], "16UC1");
}

}  // namespace
}  // namespace fovea::foxglove
