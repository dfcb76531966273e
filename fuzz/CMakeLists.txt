# libFuzzer targets. Built only with -DFOVEA_BUILD_FUZZERS=ON and clang, in a build
# whose CMAKE_CXX_FLAGS instrument the libraries for coverage and the sanitizers, e.g.
#   -DCMAKE_CXX_COMPILER=clang++-14
#   -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all"
# (scripts/fuzz.sh does exactly this). Each target links -fsanitize=fuzzer (libFuzzer's main).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FOVEA_BUILD_FUZZERS needs clang (libFuzzer); use scripts/fuzz.sh")
endif()

# fovea_add_fuzzer(<name> <libs...>): fuzz/<name>.cpp -> executable fuzz_<name>.
function(fovea_add_fuzzer name)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  fovea_target_defaults(fuzz_${name})
endfunction()

fovea_add_fuzzer(protocol fovea::protocol fovea::core)
fovea_add_fuzzer(sequence fovea::io fovea::core)
fovea_add_fuzzer(plan fovea::core)
fovea_add_fuzzer(mcap fovea::mcap fovea::ros fovea::core)
fovea_add_fuzzer(point_cloud fovea::ros fovea::core)
fovea_add_fuzzer(sweep fovea::cloud fovea::core)
fovea_add_fuzzer(foxglove fovea::foxglove nlohmann_json::nlohmann_json)
