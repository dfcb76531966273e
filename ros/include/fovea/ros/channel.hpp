#pragma once
// The outputs robotics tools read (an MCAP recording, a Foxglove WebSocket server) meet the
// loop here: a FrameEvent is what one step produced, a Channel is one topic with its schema,
// and a ChannelSink carries timestamped messages to wherever they go.

#include <cstdint>
#include <span>
#include <string>

#include "fovea/core/frame.hpp"
#include "fovea/core/saliency.hpp"
#include "fovea/planner/planner.hpp"

namespace fovea::ros {

/// One topic and its schema, as both MCAP and the Foxglove WebSocket protocol describe it.
struct Channel {
  std::string topic;             ///< e.g. "/fovea/points/uniform"
  std::string message_encoding;  ///< "cdr" or "json"
  std::string schema_name;       ///< e.g. "sensor_msgs/msg/PointCloud2", "foxglove.RawImage"
  std::string schema_encoding;   ///< "ros2msg" or "jsonschema"
  std::string schema;            ///< the schema text
};

using ChannelId = std::uint32_t;

/// Where published messages go. Implementations are thread-safe and never block the caller on
/// a slow consumer: they queue with a bound, drop and count.
class ChannelSink {
 public:
  virtual ~ChannelSink() = default;
  /// Registers a channel and returns the sink's id for it.
  virtual ChannelId advertise(const Channel& channel) = 0;
  /// One message. log_time_ns: when it was produced (nanoseconds, wall clock since the Unix
  /// epoch); publish_time_ns: the data's own stamp (the sensor clock).
  virtual void publish(ChannelId channel, std::uint64_t log_time_ns,
                       std::uint64_t publish_time_ns, std::span<const std::uint8_t> data) = 0;
};

/// What one loop step produced, from `fovea run` (loop::StepResult) or `fovea node`
/// (runtime::NodeObservation). Pointers are valid only during the call that hands it over;
/// null where the step did not produce it (zoomed frames have no saliency or plan).
struct FrameEvent {
  const Frame* frame = nullptr;
  const ScanGeometry* geometry = nullptr;
  const SaliencyMap* saliency = nullptr;
  const planner::PlanResult* plan = nullptr;
  std::uint64_t plan_target = 0;  ///< the zoomed frame `plan` steers
};

}  // namespace fovea::ros
