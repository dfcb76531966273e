#pragma once
// The fovea topics as Foxglove shows them: each FrameEvent turned into messages on a
// ChannelSink (normally the Server). The topics are the MCAP recording's (ros/frame_publisher.
// hpp): PointCloud2 in cdr from the ros module; the foxglove.* types as json with their JSON
// Schemas, which Foxglove reads without a CDR schema and clients can validate.
//
//   /fovea/points/uniform, /fovea/points/zoomed  sensor_msgs/msg/PointCloud2 (cdr, ros2msg)
//   /fovea/range (16UC1, mm), /fovea/intensity (mono8)  foxglove.RawImage, every frame
//   /fovea/saliency (32FC1)                       foxglove.RawImage, uniform frames
//   /fovea/plan, /fovea/roi                       foxglove.SceneUpdate, uniform frames
//   /tf                                           foxglove.FrameTransform world -> sensor
//   /fovea/stats                                  fovea.Stats: the host's counters
//
// Thread-safe after construction when the sink is (the node calls it from two threads).

#include <cstdint>
#include <functional>
#include <map>
#include <string>

#include "fovea/foxglove/messages.hpp"
#include "fovea/ros/channel.hpp"

namespace fovea::foxglove {

class Publisher {
 public:
  /// Advertises every topic on `sink` (which must outlive this). `wanted`, when set, tells
  /// whether a channel has a consumer; channels without one are not encoded.
  Publisher(ros::ChannelSink& sink, FrameNames names = {},
            std::function<bool(ros::ChannelId)> wanted = {});
  /// Encodes and publishes what `event` holds. log_time_ns: wall clock, ns since the epoch.
  void publish(const ros::FrameEvent& event, std::uint64_t log_time_ns);
  /// /fovea/stats: {"frame": frame, "counters": {name: value}}.
  void publish_stats(std::uint64_t frame, const std::map<std::string, double>& counters,
                     std::uint64_t log_time_ns, std::uint64_t stamp_ns);

 private:
  enum Topic { points_uniform, points_zoomed, range, intensity, saliency, plan, roi, tf, stats, count };
  bool wanted(Topic t) const { return !wanted_ || wanted_(ids_[t]); }
  void send(Topic t, std::uint64_t log_ns, std::uint64_t stamp_ns, std::string_view text);
  ros::ChannelSink& sink_;
  FrameNames names_;
  std::function<bool(ros::ChannelId)> wanted_;
  ros::ChannelId ids_[count]{};
};

}  // namespace fovea::foxglove
