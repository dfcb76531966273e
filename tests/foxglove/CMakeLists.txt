# The Foxglove server's tests: test_foxglove (GoogleTest: message parsing, queue policy, JSON
# encoders, the server over loopback) and foxglove.client (Foxglove's own npm client, schemas
# and CDR decoder against `fovea run --foxglove`).
file(GLOB foxglove_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(TARGET fovea_foxglove AND foxglove_test_sources)
  find_package(Boost 1.74 REQUIRED)
  fovea_add_test(NAME foxglove SOURCES ${foxglove_test_sources}
    LIBS fovea::foxglove fovea::ros Boost::headers Threads::Threads nlohmann_json::nlohmann_json)
endif()

if(TARGET fovea AND TARGET fovea_foxglove)
  add_test(NAME foxglove.client
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/client_test.sh $<TARGET_FILE:fovea>
            ${CMAKE_CURRENT_BINARY_DIR}/client)
  set_tests_properties(foxglove.client PROPERTIES TIMEOUT 400 LABELS foxglove)
endif()
