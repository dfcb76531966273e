# metrics.cpp needs OpenCV core only (through fovea::core). The report code's public header
# includes nlohmann/json; the figure writers draw with fovea::viz and write with imgcodecs.
fovea_add_module(NAME eval
  PUBLIC_DEPS fovea::core nlohmann_json::nlohmann_json
  PRIVATE_DEPS fovea::viz opencv_imgcodecs)
