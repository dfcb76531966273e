fovea_add_module(NAME io PUBLIC_DEPS fovea::core PRIVATE_DEPS opencv_imgcodecs nlohmann_json::nlohmann_json)
