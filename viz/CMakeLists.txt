fovea_add_module(NAME viz PUBLIC_DEPS fovea::core opencv_imgproc)
