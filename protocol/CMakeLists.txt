find_package(ZLIB REQUIRED)
fovea_add_module(NAME protocol PUBLIC_DEPS fovea::core PRIVATE_DEPS ZLIB::ZLIB)
