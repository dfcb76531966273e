# One GoogleTest binary per module folder: tests/<module>/*.cpp -> test_<module>.
# Tests link every fovea library that exists (they use public headers only) and may use the
# fixture helpers in tests/support/.
set(fovea_modules core io sensor replay receiver viz attention planner loop eval reports protocol runtime peers)
set(fovea_libs "")
foreach(m ${fovea_modules})
  if(TARGET fovea_${m})
    list(APPEND fovea_libs fovea::${m})
  endif()
endforeach()
foreach(m ${fovea_modules} apps)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${m}/*.cpp)
  if(srcs)
    fovea_add_test(NAME ${m} SOURCES ${srcs} LIBS ${fovea_libs} opencv_imgcodecs)
    target_compile_definitions(test_${m} PRIVATE FOVEA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endforeach()

# The viewer: its server's GoogleTest binary and the browser test (tests/viewer/).
add_subdirectory(viewer)

# The fovea command end to end, as a user runs it (tests/cli/cli_test.sh).
if(TARGET fovea)
  add_test(NAME cli.end_to_end COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh $<TARGET_FILE:fovea>)
  set_tests_properties(cli.end_to_end PROPERTIES TIMEOUT 300 LABELS cli)
  add_test(NAME cli.bench_quick COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/bench_test.sh $<TARGET_FILE:fovea>)
  set_tests_properties(cli.bench_quick PROPERTIES TIMEOUT 300 LABELS cli)
  add_test(NAME cli.no_truth COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/no_truth_test.sh $<TARGET_FILE:fovea>)
  set_tests_properties(cli.no_truth PROPERTIES TIMEOUT 300 LABELS cli)
  add_test(NAME cli.demo_quick COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/demo_test.sh $<TARGET_FILE:fovea>)
  set_tests_properties(cli.demo_quick PROPERTIES TIMEOUT 900 LABELS cli)
endif()

# tests/apps/ drive the built fovea command as child processes.
if(TARGET test_apps AND TARGET fovea)
  target_compile_definitions(test_apps PRIVATE FOVEA_BINARY="$<TARGET_FILE:fovea>")
  add_dependencies(test_apps fovea)
endif()
