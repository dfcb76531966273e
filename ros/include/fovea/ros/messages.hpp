#pragma once
// The ROS 2 messages fovea publishes, as CDR with their ros2msg schemas (the definitions
// concatenated as rosbag2 writes them: the message itself, then each dependency after a line
// of 80 '=' and "MSG: pkg/Type"), and the decoder of sensor_msgs/msg/PointCloud2 for import.
// Frames: points and images in the sensor frame (REP 103, see core/geometry.hpp); the
// transform is world -> sensor. Stamps are the sensor clock's seconds (Frame::start_time_s).
// The functions are pure and may be called concurrently.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "fovea/core/frame.hpp"
#include "fovea/core/saliency.hpp"
#include "fovea/planner/planner.hpp"
#include "fovea/ros/channel.hpp"

namespace fovea::ros {

/// builtin_interfaces/msg/Time.
struct Stamp {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
  static Stamp from_seconds(double s) noexcept;  ///< negative or non-finite -> 0
  std::uint64_t nanoseconds() const noexcept;   ///< 0 for negative times
  double seconds() const noexcept { return sec + nanosec * 1e-9; }
};

/// Schema names and texts.
struct Schema {
  std::string_view name;      ///< e.g. "sensor_msgs/msg/PointCloud2"
  std::string_view encoding;  ///< "ros2msg" or "jsonschema"
  std::string_view text;
};
const Schema& point_cloud2_schema() noexcept;
const Schema& raw_image_schema() noexcept;       ///< foxglove_msgs/msg/RawImage
const Schema& scene_update_schema() noexcept;    ///< foxglove_msgs/msg/SceneUpdate
const Schema& frame_transform_schema() noexcept; ///< foxglove_msgs/msg/FrameTransform
/// A cdr channel of a ros2msg schema on `topic`.
Channel cdr_channel(std::string topic, const Schema& schema);

/// sensor_msgs/msg/PointCloud2 of every valid cell of `frame`, row-major, unorganised
/// (height 1), little-endian, 24-byte points: x y z intensity (float32, metres and [0, 1]),
/// time (float32, seconds since the frame's start), line (uint16, the scan line = row) and
/// slot (uint16, the sample slot within the line whose mirror azimuth is nearest the cell's,
/// for the line's sweep direction). Time and slot come from `geometry`'s mirror timing.
std::vector<std::uint8_t> encode_point_cloud(const Frame& frame, const ScanGeometry& geometry,
                                             std::string_view frame_id);

/// foxglove_msgs/msg/RawImage of the range image, 16UC1: counts of `range_unit_m` (0 where
/// invalid, farther ranges saturate at 65535).
std::vector<std::uint8_t> encode_range_image(const Frame& frame, double range_unit_m,
                                             std::string_view frame_id);
/// mono8 intensity image (intensity * 255, 0 where invalid).
std::vector<std::uint8_t> encode_intensity_image(const Frame& frame, std::string_view frame_id);
/// 32FC1 saliency map, stamped `stamp`.
std::vector<std::uint8_t> encode_saliency_image(const SaliencyMap& map, Stamp stamp,
                                                std::string_view frame_id);

/// What the scene entities look like: lines drawn at this distance from the sensor, across the
/// horizontal field.
struct SceneStyle {
  double draw_range_m = 10.0;  ///< (0, 1000]
  double fov_h_rad = 1.5708;   ///< azimuth span of the drawn lines
  void validate() const;       ///< throws ConfigError("scene.<field>", ...)
};
/// foxglove_msgs/msg/SceneUpdate with entity "plan": one line strip per planned line
/// elevation of the zoomed frame the plan steers, in `frame_id`. It replaces the previous
/// entity of that id.
std::vector<std::uint8_t> encode_plan_scene(const planner::PlanResult& plan, Stamp stamp,
                                            std::string_view frame_id, const SceneStyle& style);
/// SceneUpdate with entity "roi": one closed outline per region of interest (none when nothing
/// is salient).
std::vector<std::uint8_t> encode_roi_scene(const planner::PlanResult& plan, Stamp stamp,
                                           std::string_view frame_id, const SceneStyle& style);

/// foxglove_msgs/msg/FrameTransform parent -> child of `parent_from_child`.
std::vector<std::uint8_t> encode_frame_transform(const Eigen::Isometry3d& parent_from_child,
                                                 Stamp stamp, std::string_view parent,
                                                 std::string_view child);

/// A decoded sensor_msgs/msg/PointCloud2.
struct PointCloud {
  Stamp stamp;
  std::string frame_id;
  std::uint32_t width = 0, height = 0;  ///< as sent (height > 1: organised)
  /// Finite points in message order; points with a NaN or infinite coordinate (an organised
  /// cloud's "no return") are left out and counted.
  std::vector<Eigen::Vector3f> points;
  std::vector<float> intensity;  ///< empty without an intensity field, else one per point
  std::vector<std::uint16_t> ring;  ///< empty without a "ring" field, else one laser index per point
  std::size_t non_finite = 0;
};
/// Decodes a PointCloud2 in any field order and point_step. x, y, z required (any numeric
/// type, count 1); intensity optional (the field named "intensity", else "reflectivity",
/// "reflectance" or "i"); ring optional (the laser index Velodyne, Ouster and Hesai drivers
/// write, a whole number 0 .. 65535). Throws FormatError naming `what` and the problem: bad CDR,
/// a missing field, a field outside the point, unknown datatype, is_bigendian set, row_step
/// shorter than a row, data not row_step * height bytes, or a ring that is no laser index.
PointCloud decode_point_cloud(std::span<const std::uint8_t> cdr, const std::string& what);

}  // namespace fovea::ros
