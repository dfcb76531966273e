fovea_add_module(NAME odometry PUBLIC_DEPS fovea::core)
