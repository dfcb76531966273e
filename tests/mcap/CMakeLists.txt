# Third-party MCAP readers and writers (@mcap/core, @foxglove/rosmsg2-serialization) against
# `fovea run --record` and `fovea import` (mcap_interop.sh; needs node and npm).
if(TARGET fovea)
  add_test(NAME mcap.interop
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mcap_interop.sh $<TARGET_FILE:fovea> ${CMAKE_CURRENT_BINARY_DIR}/npm)
  set_tests_properties(mcap.interop PROPERTIES TIMEOUT 300 LABELS mcap)
endif()
