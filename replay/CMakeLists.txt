fovea_add_module(NAME replay PUBLIC_DEPS fovea::sensor PRIVATE_DEPS fovea::io)
