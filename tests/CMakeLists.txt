# One GoogleTest binary per module folder: tests/<module>/*.cpp -> test_<module>, linking only
# its module's library (and so what that library itself links publicly) plus the fixture modules
# listed below, so a test that reaches into a module its own does not depend on fails to link.
# Tests may use the header-only helpers in tests/support/.
set(fovea_modules core odometry io cloud sensor replay receiver viz attention planner ros mcap loop eval reports protocol runtime peers)
# Modules a test folder uses to make its data, beyond its own module's dependencies.
set(fovea_test_fixtures_io nlohmann_json::nlohmann_json)  # writes malformed sequence.json files
set(fovea_test_fixtures_replay fovea::io)  # records the sequences it replays
set(fovea_test_fixtures_attention fovea::sensor fovea::receiver)
# The improvement tests score runs with the metrics; the source tests record a sequence.
set(fovea_test_fixtures_loop fovea::eval fovea::io)
# tests/apps drive the fovea binary, read what it writes and write MCAP sources for import.
set(fovea_test_fixtures_apps fovea::io fovea::mcap fovea::ros nlohmann_json::nlohmann_json)
foreach(m ${fovea_modules} apps)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${m}/*.cpp)
  if(NOT srcs)
    continue()
  endif()
  set(libs ${fovea_test_fixtures_${m}})
  if(NOT m STREQUAL "apps")
    if(NOT TARGET fovea_${m})
      message(FATAL_ERROR "tests/${m}: module ${m} is not defined")
    endif()
    list(APPEND libs fovea::${m})
  endif()
  fovea_add_test(NAME ${m} SOURCES ${srcs} LIBS ${libs} opencv_imgcodecs opencv_imgproc)
  target_compile_definitions(test_${m} PRIVATE FOVEA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

# The cloud tests write PCD binary_compressed files with liblzf's compressor.
if(TARGET test_cloud)
  find_package(liblzf REQUIRED)
  target_link_libraries(test_cloud PRIVATE liblzf::liblzf)
endif()

# The viewer: its server's GoogleTest binary and the browser test (tests/viewer/).
add_subdirectory(viewer)

# MCAP: third-party readers and writers against fovea's recordings and importer (tests/mcap/).
add_subdirectory(mcap)

# The Foxglove WebSocket server (tests/foxglove/).
add_subdirectory(foxglove)

# The fovea command end to end, as a user runs it (tests/cli/cli_test.sh).
if(TARGET fovea)
  add_test(NAME cli.end_to_end COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh $<TARGET_FILE:fovea>)
  set_tests_properties(cli.end_to_end PROPERTIES TIMEOUT 300 LABELS cli)
  add_test(NAME cli.bench_quick COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/bench_test.sh $<TARGET_FILE:fovea>)
  set_tests_properties(cli.bench_quick PROPERTIES TIMEOUT 300 LABELS cli)
  add_test(NAME cli.method COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/method_test.sh $<TARGET_FILE:fovea>)
  set_tests_properties(cli.method PROPERTIES TIMEOUT 600 LABELS cli)
  add_test(NAME cli.no_truth COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/no_truth_test.sh $<TARGET_FILE:fovea>)
  set_tests_properties(cli.no_truth PROPERTIES TIMEOUT 300 LABELS cli)
  add_test(NAME cli.demo_quick COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/demo_test.sh $<TARGET_FILE:fovea>)
  set_tests_properties(cli.demo_quick PROPERTIES TIMEOUT 900 LABELS cli)
  add_test(NAME cli.import COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/import_test.sh $<TARGET_FILE:fovea>)
  set_tests_properties(cli.import PROPERTIES TIMEOUT 300 LABELS "cli;cloud")
endif()

# tests/apps/ drive the built fovea command as child processes.
if(TARGET test_apps AND TARGET fovea)
  target_compile_definitions(test_apps PRIVATE FOVEA_BINARY="$<TARGET_FILE:fovea>")
  add_dependencies(test_apps fovea)
endif()
