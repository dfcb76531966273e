file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(app_sources AND TARGET fovea_loop)
  add_executable(fovea ${app_sources})
  target_link_libraries(fovea PRIVATE fovea::runtime fovea::mcap fovea::cloud fovea::foxglove fovea::viewer fovea::loop fovea::eval fovea::reports fovea::peers fovea::io fovea::viz opencv_imgcodecs
    CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads)
  fovea_target_defaults(fovea)
  target_compile_definitions(fovea PRIVATE FOVEA_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
endif()
