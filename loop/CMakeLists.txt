fovea_add_module(NAME loop PUBLIC_DEPS fovea::sensor fovea::replay fovea::receiver fovea::attention fovea::planner)
