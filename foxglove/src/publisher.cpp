#include "fovea/foxglove/publisher.hpp"

#include <nlohmann/json.hpp>

#include "fovea/ros/messages.hpp"

namespace fovea::foxglove {

Publisher::Publisher(ros::ChannelSink& sink, FrameNames names,
                     std::function<bool(ros::ChannelId)> wanted)
    : sink_(sink), names_(std::move(names)), wanted_(std::move(wanted)) {
  const ros::Channel channels[count] = {
      ros::cdr_channel("/fovea/points/uniform", ros::point_cloud2_schema()),
      ros::cdr_channel("/fovea/points/zoomed", ros::point_cloud2_schema()),
      raw_image_channel("/fovea/range"),
      raw_image_channel("/fovea/intensity"),
      raw_image_channel("/fovea/saliency"),
      scene_update_channel("/fovea/plan"),
      scene_update_channel("/fovea/roi"),
      frame_transform_channel("/tf"),
      stats_channel("/fovea/stats")};
  for (int t = 0; t < count; ++t) ids_[t] = sink_.advertise(channels[t]);
}

void Publisher::send(Topic t, std::uint64_t log_ns, std::uint64_t stamp_ns,
                     std::string_view text) {
  sink_.publish(ids_[t], log_ns, stamp_ns,
                std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

void Publisher::publish(const ros::FrameEvent& event, std::uint64_t log_ns) {
  if (!event.frame || !event.geometry) return;
  const Frame& f = *event.frame;
  const std::uint64_t stamp = stamp_ns(f.start_time_s);
  const Topic points = f.kind == FrameKind::uniform ? points_uniform : points_zoomed;
  if (wanted(points)) {
    const auto cdr = ros::encode_point_cloud(f, *event.geometry, names_.sensor);
    sink_.publish(ids_[points], log_ns, stamp, cdr);
  }
  if (wanted(range)) send(range, log_ns, stamp, raw_image_json(range_mm_16u(f), stamp, names_.sensor));
  if (wanted(intensity)) {
    send(intensity, log_ns, stamp, raw_image_json(intensity_8u(f), stamp, names_.sensor));
  }
  if (event.saliency && wanted(saliency)) {
    send(saliency, log_ns, stamp, raw_image_json(event.saliency->saliency, stamp, names_.sensor));
  }
  if (event.plan && wanted(plan)) send(plan, log_ns, stamp, *plan_scene_json(event, names_));
  if (event.plan && wanted(roi)) send(roi, log_ns, stamp, *roi_scene_json(event, names_));
  if (f.odometry && wanted(tf)) {
    send(tf, log_ns, stamp_ns(f.odometry->time_s), *frame_transform_json(f, names_));
  }
}

void Publisher::publish_stats(std::uint64_t frame, const std::map<std::string, double>& counters,
                              std::uint64_t log_ns, std::uint64_t stamp) {
  if (!wanted(stats)) return;
  const nlohmann::json j = {{"frame", frame}, {"counters", counters}};
  send(stats, log_ns, stamp, j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

}  // namespace fovea::foxglove
