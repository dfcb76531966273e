# The live viewer: HTTP + WebSocket server on Boost.Beast (header-only; Boost.Asio),
# the page embedded into the library at build time.
find_package(Boost 1.74 REQUIRED)
fovea_add_module(NAME viewer
  PUBLIC_DEPS fovea::loop fovea::eval
  PRIVATE_DEPS fovea::net fovea::viz Boost::headers Threads::Threads nlohmann_json::nlohmann_json opencv_imgproc)
if(TARGET fovea_viewer)
  set(web_files
    ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html
    ${CMAKE_CURRENT_SOURCE_DIR}/web/app.js
    ${CMAKE_CURRENT_SOURCE_DIR}/web/style.css)
  set(web_cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets_data.cpp)
  add_custom_command(OUTPUT ${web_cpp}
    COMMAND ${CMAKE_COMMAND} "-DFILES=${web_files}" -DOUTPUT=${web_cpp}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_web.cmake
    DEPENDS ${web_files} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_web.cmake
    COMMENT "Embedding the viewer's page"
    VERBATIM)
  target_sources(fovea_viewer PRIVATE ${web_cpp})
  target_include_directories(fovea_viewer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  # No Beast or Asio configuration macros here (nor in fovea::net or the runtime): tests include
  # them too, and one instantiation of each template must be the same everywhere.
endif()
