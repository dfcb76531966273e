#pragma once
// Turns each loop step (a FrameEvent) into the ROS 2 / Foxglove messages of docs/mcap.md and
// hands them to a ChannelSink (an MCAP recording, a Foxglove server).
//
// Topics (all in the sensor frame `frame_id` except /tf):
//   /fovea/points/uniform, /fovea/points/zoomed   sensor_msgs/msg/PointCloud2
//   /fovea/range (16UC1), /fovea/intensity (mono8) foxglove_msgs/msg/RawImage, both kinds
//   /fovea/saliency (32FC1)                        RawImage, uniform frames
//   /fovea/plan, /fovea/roi                        foxglove_msgs/msg/SceneUpdate, uniform frames
//   /tf                                            foxglove_msgs/msg/FrameTransform world->sensor,
//                                                  frames with odometry
//   /fovea/stats                                   JSON (jsonschema): per-frame counters
// Message stamps (publish time) are the frame's sensor-clock start; log time is the caller's.

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "fovea/ros/channel.hpp"
#include "fovea/ros/messages.hpp"

namespace fovea::ros {

struct PublisherConfig {
  std::string frame_id = "fovea";      ///< the sensor's frame, non-empty
  std::string world_frame = "world";   ///< parent of /tf, non-empty, differs from frame_id
  double range_unit_m = 0.001;         ///< /fovea/range counts, (0, 1]
  double draw_range_m = 10.0;          ///< plan and ROI lines drawn this far out, (0, 1000]
  void validate() const;               ///< throws ConfigError("publisher.<field>", ...)
};

/// The topics FramePublisher advertises, in order.
std::vector<Channel> fovea_channels(const PublisherConfig& config);

/// Thread-safe after construction: publish() may be called from several threads at once (the
/// node's attention and receiver threads) as long as the sink is thread-safe.
class FramePublisher {
 public:
  /// Validates the config and advertises every channel on `sink` (which must outlive this).
  FramePublisher(ChannelSink& sink, PublisherConfig config);
  /// Encodes and publishes everything `event` holds. log_time_ns: wall clock, ns since epoch.
  void publish(const FrameEvent& event, std::uint64_t log_time_ns);
  /// Publishes a JSON object on /fovea/stats (e.g. the node's statistics).
  void publish_stats(const nlohmann::json& stats, std::uint64_t log_time_ns,
                     std::uint64_t publish_time_ns);
  std::uint64_t published() const noexcept { return published_.load(); }  ///< messages

 private:
  enum Topic { points_uniform, points_zoomed, range, intensity, saliency, plan, roi, tf, stats, count };
  void send(Topic topic, std::uint64_t log_ns, std::uint64_t stamp_ns,
            const std::vector<std::uint8_t>& data);
  ChannelSink& sink_;
  PublisherConfig config_;
  ChannelId ids_[count]{};
  std::atomic<std::uint64_t> published_{0};
};

/// Wall clock now, nanoseconds since the Unix epoch (MCAP's and Foxglove's log time).
std::uint64_t wall_time_ns() noexcept;

}  // namespace fovea::ros
