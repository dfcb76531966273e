fovea_add_module(NAME planner PUBLIC_DEPS fovea::core PRIVATE_DEPS opencv_imgproc)
