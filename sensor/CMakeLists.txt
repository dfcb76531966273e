fovea_add_module(NAME sensor PUBLIC_DEPS fovea::core)
