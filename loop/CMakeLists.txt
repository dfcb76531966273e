fovea_add_module(NAME loop PUBLIC_DEPS fovea::odometry fovea::sensor fovea::replay fovea::receiver fovea::attention fovea::planner)
