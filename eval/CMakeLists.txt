fovea_add_module(NAME eval PUBLIC_DEPS fovea::core)
