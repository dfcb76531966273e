#include "fovea/ros/frame_publisher.hpp"

#include <chrono>
#include <numbers>

#include <nlohmann/json.hpp>

#include "fovea/core/errors.hpp"

namespace fovea::ros {

void PublisherConfig::validate() const {
  if (frame_id.empty()) throw ConfigError("publisher.frame_id", "must not be empty");
  if (world_frame.empty()) throw ConfigError("publisher.world_frame", "must not be empty");
  if (world_frame == frame_id) {
    throw ConfigError("publisher.world_frame", "must differ from frame_id '" + frame_id + "'");
  }
  require_in_half_open("publisher.range_unit_m", range_unit_m, 0.0, 1.0);
  require_in_half_open("publisher.draw_range_m", draw_range_m, 0.0, 1000.0);
}

std::vector<Channel> fovea_channels(const PublisherConfig&) {
  const std::string stats_schema =
      R"({"type":"object","title":"fovea stats","description":"per-frame counters of fovea's loop","additionalProperties":true})";
  return {cdr_channel("/fovea/points/uniform", point_cloud2_schema()),
          cdr_channel("/fovea/points/zoomed", point_cloud2_schema()),
          cdr_channel("/fovea/range", raw_image_schema()),
          cdr_channel("/fovea/intensity", raw_image_schema()),
          cdr_channel("/fovea/saliency", raw_image_schema()),
          cdr_channel("/fovea/plan", scene_update_schema()),
          cdr_channel("/fovea/roi", scene_update_schema()),
          cdr_channel("/tf", frame_transform_schema()),
          Channel{"/fovea/stats", "json", "fovea.Stats", "jsonschema", stats_schema}};
}

FramePublisher::FramePublisher(ChannelSink& sink, PublisherConfig config)
    : sink_(sink), config_(std::move(config)) {
  config_.validate();
  const std::vector<Channel> channels = fovea_channels(config_);
  for (int t = 0; t < count; ++t) ids_[t] = sink_.advertise(channels[std::size_t(t)]);
}

void FramePublisher::send(Topic topic, std::uint64_t log_ns, std::uint64_t stamp_ns,
                          const std::vector<std::uint8_t>& data) {
  sink_.publish(ids_[topic], log_ns, stamp_ns, data);
  published_.fetch_add(1, std::memory_order_relaxed);
}

void FramePublisher::publish(const FrameEvent& event, std::uint64_t log_ns) {
  if (!event.frame || !event.geometry) return;
  const Frame& f = *event.frame;
  const Stamp stamp = Stamp::from_seconds(f.start_time_s);
  const std::uint64_t stamp_ns = stamp.nanoseconds();
  const std::string& id = config_.frame_id;
  const bool uniform = f.kind == FrameKind::uniform;
  send(uniform ? points_uniform : points_zoomed, log_ns, stamp_ns,
       encode_point_cloud(f, *event.geometry, id));
  send(range, log_ns, stamp_ns, encode_range_image(f, config_.range_unit_m, id));
  send(intensity, log_ns, stamp_ns, encode_intensity_image(f, id));
  if (event.saliency) send(saliency, log_ns, stamp_ns, encode_saliency_image(*event.saliency, stamp, id));
  if (event.plan) {
    const SceneStyle style{config_.draw_range_m, event.geometry->fov_h_rad()};
    send(plan, log_ns, stamp_ns, encode_plan_scene(*event.plan, stamp, id, style));
    send(roi, log_ns, stamp_ns, encode_roi_scene(*event.plan, stamp, id, style));
  }
  if (f.odometry) {
    const Stamp pose_stamp = Stamp::from_seconds(f.odometry->time_s);
    send(tf, log_ns, pose_stamp.nanoseconds(),
         encode_frame_transform(f.odometry->world_from_sensor, pose_stamp, config_.world_frame, id));
  }
  nlohmann::json s = {{"frame", f.number},
                      {"kind", to_string(f.kind)},
                      {"points", cv::countNonZero(f.valid)},
                      {"complete", f.complete},
                      {"missing_samples", f.missing_samples},
                      {"plan_fallback", f.plan_fallback},
                      {"plan_sequence", f.plan.sequence}};
  if (event.saliency) s["attention_ms"] = event.saliency->compute_ms;
  if (event.plan) {
    s["planner_ms"] = event.plan->compute_ms;
    s["salient"] = event.plan->salient;
    s["plan_target"] = event.plan_target;
  }
  publish_stats(s, log_ns, stamp_ns);
}

void FramePublisher::publish_stats(const nlohmann::json& stats, std::uint64_t log_ns,
                                   std::uint64_t stamp_ns) {
  const std::string text = stats.dump();
  send(this->stats, log_ns, stamp_ns, std::vector<std::uint8_t>(text.begin(), text.end()));
}

std::uint64_t wall_time_ns() noexcept {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

}  // namespace fovea::ros
