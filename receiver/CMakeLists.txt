fovea_add_module(NAME receiver PUBLIC_DEPS fovea::core)
