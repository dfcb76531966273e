#pragma once
// What fovea publishes to Foxglove as JSON (foxglove.SceneUpdate, foxglove.FrameTransform,
// foxglove.RawImage with their JSON Schemas from @foxglove/schemas, and the statistics), and
// the user input a client may publish back. Encoders are pure: a FrameEvent in, message text
// out. PointCloud2 (cdr) comes from the ros module's FramePublisher.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include "fovea/protocol/messages.hpp"
#include "fovea/ros/channel.hpp"

namespace fovea::foxglove {

/// The topic clients publish user input on (json; parse_user_input's format).
inline constexpr std::string_view kUserInputTopic = "/fovea/user_input";

/// Frames of reference: the sensor's, and the world its odometry is given in.
struct FrameNames {
  std::string sensor = "fovea";  ///< as ros::FramePublisher names it, so recordings and live views agree
  std::string world = "world";
};

/// The jsonschema channels (schema text embedded from @foxglove/schemas).
ros::Channel scene_update_channel(std::string topic);
ros::Channel frame_transform_channel(std::string topic);
ros::Channel raw_image_channel(std::string topic);
ros::Channel stats_channel(std::string topic);  ///< a fovea schema: {"frame", "counters": {...}}

/// Nanoseconds of a sensor-clock time in seconds (negative and non-finite: 0).
std::uint64_t stamp_ns(double time_s) noexcept;

/// The plan of a uniform frame's event as a SceneUpdate in the sensor frame: entity "plan",
/// one line strip per planned line across the horizontal field at draw_range_m. nullopt when
/// the event carries no plan.
std::optional<std::string> plan_scene_json(const ros::FrameEvent& event, const FrameNames& names,
                                           double draw_range_m = 10.0);
/// Entity "roi": the outline of each region of interest the plan chose (no lines when nothing
/// is salient). nullopt when the event carries no plan.
std::optional<std::string> roi_scene_json(const ros::FrameEvent& event, const FrameNames& names,
                                          double draw_range_m = 10.0);

/// world -> sensor from the frame's odometry; nullopt without odometry.
std::optional<std::string> frame_transform_json(const Frame& frame, const FrameNames& names);

/// A RawImage of one image: CV_32F as 32FC1, CV_16U as 16UC1, CV_8U as mono8 (others: throws
/// std::invalid_argument). Rows top first.
std::string raw_image_json(const cv::Mat& image, std::uint64_t stamp_ns,
                           const std::string& frame_id);
/// The frame's range in millimetres (16UC1, 0 where invalid or beyond 65.535 m) and its
/// intensity scaled to [0, 255] (mono8).
cv::Mat range_mm_16u(const Frame& frame);
cv::Mat intensity_8u(const Frame& frame);

/// Parses one user input message (docs/foxglove.md, "User input"). Exactly one of: "roi"
/// {"top_deg", "bottom_deg", "frames"?}, "attention" (algorithm) and/or "parameters"
/// {name: number}, "heuristics" (bool), "withdraw" (true); optional "request_id". An absent
/// algorithm is left empty (the host fills in the one in force). nullopt with `error` naming
/// the field when malformed; ranges are checked by runtime::decide_steering.
std::optional<protocol::UserInput> parse_user_input(std::string_view text, std::string* error);

}  // namespace fovea::foxglove
