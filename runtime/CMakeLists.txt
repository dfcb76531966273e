find_package(nlohmann_json 3 REQUIRED)
fovea_add_module(NAME runtime PUBLIC_DEPS fovea::protocol fovea::loop fovea::io
  PRIVATE_DEPS Threads::Threads nlohmann_json::nlohmann_json)
if(TARGET fovea_runtime)
  # Standalone Asio (Debian libasio-dev), header-only.
  target_compile_definitions(fovea_runtime PRIVATE ASIO_STANDALONE ASIO_NO_DEPRECATED)
endif()
