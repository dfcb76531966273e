find_package(liblzf REQUIRED)
fovea_add_module(NAME cloud PUBLIC_DEPS fovea::io fovea::core PRIVATE_DEPS liblzf::liblzf)
