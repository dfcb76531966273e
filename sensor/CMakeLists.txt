fovea_add_module(NAME sensor PUBLIC_DEPS fovea::core)
# Extra compile options for the simulator's ray casting (scripts/sanitize.sh): instrumented for
# use-after-scope and UBSan it runs ~60x slower than Release, which the sanitizer suite in CI
# cannot afford; ASan's heap, global and stack-overflow checks stay on (docs/reliability.md).
set(FOVEA_SIMULATOR_COMPILE_OPTIONS "" CACHE STRING
    "extra compile options for sensor/src/scene.cpp (the ray casting), ;-separated")
if(TARGET fovea_sensor AND FOVEA_SIMULATOR_COMPILE_OPTIONS)
  set_source_files_properties(src/scene.cpp TARGET_DIRECTORY fovea_sensor PROPERTIES
                              COMPILE_OPTIONS "${FOVEA_SIMULATOR_COMPILE_OPTIONS}")
endif()
