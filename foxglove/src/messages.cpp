// JSON encoders of the foxglove.* messages fovea publishes, and the user input parser.

#include "fovea/foxglove/messages.hpp"

#include <boost/beast/core/detail/base64.hpp>

#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "fovea/core/geometry.hpp"
#include "fovea/core/scan_geometry.hpp"
#include "fovea/core/units.hpp"
#include "schemas.hpp"

namespace fovea::foxglove {
namespace {

using nlohmann::json;

constexpr const char kStatsSchema[] = R"({"title":"fovea.Stats","type":"object",)"
                                      R"("properties":{"frame":{"type":"integer","minimum":0},)"
                                      R"("counters":{"type":"object","additionalProperties":)"
                                      R"({"type":"number"}}},"required":["frame","counters"]})";

ros::Channel json_channel(std::string topic, const char* name, const char* schema) {
  return ros::Channel{std::move(topic), "json", name, "jsonschema", schema};
}

json time_json(std::uint64_t ns) {
  return {{"sec", ns / 1000000000ull}, {"nsec", ns % 1000000000ull}};
}

json point(const Eigen::Vector3d& p) { return {{"x", p.x()}, {"y", p.y()}, {"z", p.z()}}; }

json color(double r, double g, double b, double a) {
  return {{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}

json identity_pose() {
  return {{"position", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}}},
          {"orientation", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}, {"w", 1.0}}}};
}

/// Points along one elevation across the horizontal field, at `range_m`.
json arc(double elevation_rad, double fov_h_rad, double range_m, bool reverse = false) {
  constexpr int kSegments = 32;
  json points = json::array();
  for (int i = 0; i <= kSegments; ++i) {
    const double s = static_cast<double>(reverse ? kSegments - i : i) / kSegments;
    const double az = (0.5 - s) * fov_h_rad;
    points.push_back(point(range_m * ray_direction(az, elevation_rad)));
  }
  return points;
}

json line(int type, json points, json colour, double thickness) {
  return {{"type", type},         {"pose", identity_pose()}, {"thickness", thickness},
          {"scale_invariant", true}, {"points", std::move(points)}, {"color", std::move(colour)},
          {"colors", json::array()}, {"indices", json::array()}};
}

json entity(const std::string& id, std::uint64_t stamp, const std::string& frame_id, json lines,
            json metadata) {
  json e = {{"timestamp", time_json(stamp)},
            {"frame_id", frame_id},
            {"id", id},
            {"lifetime", {{"sec", 0}, {"nsec", 0}}},
            {"frame_locked", true},
            {"metadata", std::move(metadata)},
            {"lines", std::move(lines)}};
  for (const char* kind :
       {"arrows", "cubes", "spheres", "cylinders", "triangles", "texts", "models"}) {
    e[kind] = json::array();
  }
  return e;
}

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

}  // namespace

ros::Channel scene_update_channel(std::string topic) {
  return json_channel(std::move(topic), "foxglove.SceneUpdate", detail::kSchemaSceneUpdate);
}
ros::Channel frame_transform_channel(std::string topic) {
  return json_channel(std::move(topic), "foxglove.FrameTransform", detail::kSchemaFrameTransform);
}
ros::Channel raw_image_channel(std::string topic) {
  return json_channel(std::move(topic), "foxglove.RawImage", detail::kSchemaRawImage);
}
ros::Channel stats_channel(std::string topic) {
  return json_channel(std::move(topic), "fovea.Stats", kStatsSchema);
}

std::uint64_t stamp_ns(double time_s) noexcept {
  if (!std::isfinite(time_s) || time_s <= 0) return 0;
  if (time_s >= 1.8e10) return 18000000000000000000ull;
  return static_cast<std::uint64_t>(std::llround(time_s * 1e9));
}

namespace {

json plan_metadata(const ros::FrameEvent& event) {
  return json::array({{{"key", "target_frame"}, {"value", std::to_string(event.plan_target)}},
                      {{"key", "uniform_frame"}, {"value", std::to_string(event.frame->number)}}});
}

std::string scene(const ros::FrameEvent& event, const FrameNames& names, const char* id,
                  json lines) {
  const std::uint64_t stamp = stamp_ns(event.frame->start_time_s);
  return dump({{"deletions", json::array()},
               {"entities", json::array({entity(id, stamp, names.sensor, std::move(lines),
                                                plan_metadata(event))})}});
}

}  // namespace

std::optional<std::string> plan_scene_json(const ros::FrameEvent& event, const FrameNames& names,
                                           double draw_range_m) {
  if (!event.plan || !event.frame || !event.geometry) return std::nullopt;
  const double fov_h = event.geometry->fov_h_rad();
  json lines = json::array();
  for (const double el : event.plan->plan.elevation_rad) {
    lines.push_back(line(0, arc(el, fov_h, draw_range_m), color(1.0, 0.85, 0.1, 0.9), 1.0));
  }
  return scene(event, names, "plan", std::move(lines));
}

std::optional<std::string> roi_scene_json(const ros::FrameEvent& event, const FrameNames& names,
                                          double draw_range_m) {
  if (!event.plan || !event.frame || !event.geometry) return std::nullopt;
  const double fov_h = event.geometry->fov_h_rad();
  json lines = json::array();
  for (const ElevationInterval& r : event.plan->regions) {
    json outline = arc(r.top_rad, fov_h, draw_range_m);
    for (auto& p : arc(r.bottom_rad, fov_h, draw_range_m, true)) outline.push_back(std::move(p));
    lines.push_back(line(1, std::move(outline), color(1.0, 0.2, 0.2, 1.0), 3.0));
  }
  return scene(event, names, "roi", std::move(lines));
}

std::optional<std::string> frame_transform_json(const Frame& frame, const FrameNames& names) {
  if (!frame.odometry) return std::nullopt;
  const Pose& pose = frame.odometry->world_from_sensor;
  const Eigen::Quaterniond q(pose.rotation());
  const Eigen::Vector3d t = pose.translation();
  const json transform = {{"timestamp", time_json(stamp_ns(frame.odometry->time_s))},
                          {"parent_frame_id", names.world},
                          {"child_frame_id", names.sensor},
                          {"translation", point(t)},
                          {"rotation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}}};
  return dump(transform);
}

std::string raw_image_json(const cv::Mat& image, std::uint64_t stamp,
                           const std::string& frame_id) {
  const char* encoding = nullptr;
  switch (image.type()) {
    case CV_32FC1: encoding = "32FC1"; break;
    case CV_16UC1: encoding = "16UC1"; break;
    case CV_8UC1: encoding = "mono8"; break;
    default: throw std::invalid_argument("raw_image_json: not a 1-channel 8U, 16U or 32F image");
  }
  const cv::Mat packed = image.isContinuous() ? image : image.clone();
  const std::size_t bytes = packed.total() * packed.elemSize();  // little-endian hosts
  namespace b64 = boost::beast::detail::base64;
  std::string data(b64::encoded_size(bytes), '\0');
  data.resize(b64::encode(data.data(), packed.data, bytes));
  const json j = {{"timestamp", time_json(stamp)},
                  {"frame_id", frame_id},
                  {"width", image.cols},
                  {"height", image.rows},
                  {"encoding", encoding},
                  {"step", image.cols * static_cast<int>(image.elemSize())},
                  {"data", std::move(data)}};
  return dump(j);
}

cv::Mat range_mm_16u(const Frame& frame) {
  cv::Mat mm(frame.range_m.size(), CV_16UC1, cv::Scalar(0));
  for (int r = 0; r < frame.range_m.rows; ++r) {
    const float* in = frame.range_m.ptr<float>(r);
    auto* out = mm.ptr<std::uint16_t>(r);
    for (int c = 0; c < frame.range_m.cols; ++c) {
      const double v = std::round(static_cast<double>(in[c]) * 1000.0);
      out[c] = std::isfinite(v) && v > 0 && v <= 65535 ? static_cast<std::uint16_t>(v) : 0;
    }
  }
  return mm;
}

cv::Mat intensity_8u(const Frame& frame) {
  cv::Mat out;
  frame.intensity.convertTo(out, CV_8UC1, 255.0);  // saturating
  return out;
}

std::optional<protocol::UserInput> parse_user_input(std::string_view text, std::string* error) {
  std::string scratch;
  std::string& why = error ? *error : scratch;
  auto fail = [&](std::string reason) -> std::optional<protocol::UserInput> {
    why = std::move(reason);
    return std::nullopt;
  };
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return fail("user input: not a JSON object");
  protocol::UserInput in;
  int kinds = 0;
  for (const auto& [key, value] : j.items()) {
    if (key == "request_id") {
      if (!value.is_number_unsigned() || value.get<std::uint64_t>() == 0 ||
          value.get<std::uint64_t>() > 0xffffffffull) {
        return fail("user input: request_id must be an integer in [1, 4294967295]");
      }
      in.request_id = value.get<std::uint32_t>();
    } else if (key == "roi") {
      ++kinds;
      in.kind = protocol::UserInputKind::roi_band;
      if (!value.is_object()) return fail("user input: roi must be an object");
      for (const auto& [k, v] : value.items()) {
        if (k == "top_deg" || k == "bottom_deg") {
          if (!v.is_number()) return fail("user input: roi." + k + " must be a number");
          (k == "top_deg" ? in.band.top_rad : in.band.bottom_rad) = deg_to_rad(v.get<double>());
        } else if (k == "frames") {
          if (!v.is_number_unsigned() || v.get<std::uint64_t>() > 0xffffffffull) {
            return fail("user input: roi.frames must be a non-negative integer");
          }
          in.frames = v.get<std::uint32_t>();
        } else {
          return fail("user input: unknown field roi." + k + " (top_deg, bottom_deg, frames)");
        }
      }
      if (!value.contains("top_deg")) return fail("user input: roi.top_deg is missing");
      if (!value.contains("bottom_deg")) return fail("user input: roi.bottom_deg is missing");
    } else if (key == "attention") {
      if (!value.is_string()) return fail("user input: attention must be a string");
      in.algorithm = value.get<std::string>();
    } else if (key == "parameters") {
      if (!value.is_object()) return fail("user input: parameters must be an object");
      for (const auto& [name, v] : value.items()) {
        if (!v.is_number() && !v.is_boolean()) {
          return fail("user input: parameters." + name + " must be a number");
        }
        in.parameters.push_back({name, v.is_boolean() ? (v.get<bool>() ? 1.0 : 0.0)
                                                      : v.get<double>()});
      }
    } else if (key == "heuristics") {
      ++kinds;
      if (!value.is_boolean()) return fail("user input: heuristics must be true or false");
      in.kind = protocol::UserInputKind::set_heuristics;
      in.heuristics = value.get<bool>();
    } else if (key == "withdraw") {
      ++kinds;
      if (value != true) return fail("user input: withdraw must be true");
      in.kind = protocol::UserInputKind::withdraw;
    } else {
      return fail("user input: unknown field '" + key +
                  "' (roi, attention, parameters, heuristics, withdraw, request_id)");
    }
  }
  if (j.contains("attention") || j.contains("parameters")) {
    ++kinds;
    in.kind = protocol::UserInputKind::set_attention;
  }
  if (kinds != 1) {
    return fail("user input: give exactly one of roi, attention/parameters, heuristics, "
                "withdraw");
  }
  return in;
}

}  // namespace fovea::foxglove
