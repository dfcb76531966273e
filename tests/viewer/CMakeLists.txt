# The viewer's tests: test_viewer (GoogleTest: server, encoding, glue) and viewer.browser
# (headless Chromium through playwright-core against `fovea run --http`).
file(GLOB viewer_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(TARGET fovea_viewer AND viewer_test_sources)
  find_package(Boost 1.74 REQUIRED)
  fovea_add_test(NAME viewer SOURCES ${viewer_test_sources}
    LIBS fovea::viewer fovea::loop Boost::headers Threads::Threads)
endif()

# Headless Chromium against `fovea run --http` (browser_test.sh; needs node, npm, chromium).
if(TARGET fovea)
  add_test(NAME viewer.browser
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.sh $<TARGET_FILE:fovea>
            ${CMAKE_CURRENT_BINARY_DIR}/browser)
  set_tests_properties(viewer.browser PROPERTIES TIMEOUT 300 LABELS viewer)
endif()
