fovea_add_module(NAME core PUBLIC_DEPS Eigen3::Eigen opencv_core)
