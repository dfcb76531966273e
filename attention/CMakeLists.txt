fovea_add_module(NAME attention PUBLIC_DEPS fovea::core PRIVATE_DEPS opencv_imgproc)
