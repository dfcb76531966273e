# ROS 2 messages (CDR, ros2msg schemas) of fovea's frames, and the channel interface that the
# MCAP recorder and the Foxglove server share.
fovea_add_module(NAME ros
  PUBLIC_DEPS fovea::core fovea::planner nlohmann_json::nlohmann_json)
