# Target defaults shared by every fovea library, app, test and benchmark.

function(fovea_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  endif()
endfunction()

# fovea_add_module(NAME <m> [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# Builds library fovea_<m> (alias fovea::<m>) from <m>/src/*.cpp with public
# headers in <m>/include/fovea/<m>/.
function(fovea_add_module)
  cmake_parse_arguments(ARG "" "NAME" "PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  if(NOT ARG_NAME)
    message(FATAL_ERROR "fovea_add_module: NAME is missing (in ${CMAKE_CURRENT_SOURCE_DIR})")
  endif()
  # src/ may hold a folder per program or part (runtime/src/node/, ...).
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  if(NOT sources)
    message(FATAL_ERROR "fovea: module ${ARG_NAME} has no sources in "
                        "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
  endif()
  # A fovea dependency must be defined first: add_subdirectory order in CMakeLists.txt is the
  # layering, lower modules before the ones that use them.
  foreach(dep ${ARG_PUBLIC_DEPS} ${ARG_PRIVATE_DEPS})
    if(dep MATCHES "^fovea::" AND NOT TARGET ${dep})
      message(FATAL_ERROR "fovea: module ${ARG_NAME} depends on ${dep}, which is not defined "
                          "yet; add its add_subdirectory() before ${ARG_NAME}'s")
    endif()
  endforeach()
  add_library(fovea_${ARG_NAME} ${sources})
  add_library(fovea::${ARG_NAME} ALIAS fovea_${ARG_NAME})
  target_include_directories(fovea_${ARG_NAME}
    PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(fovea_${ARG_NAME} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  fovea_target_defaults(fovea_${ARG_NAME})
endfunction()

# fovea_add_test(NAME <t> SOURCES ... LIBS ...): one GoogleTest binary, tests discovered by CTest.
function(fovea_add_test)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(test_${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(test_${ARG_NAME} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  fovea_target_defaults(test_${ARG_NAME})
  gtest_discover_tests(test_${ARG_NAME} DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 300 LABELS ${ARG_NAME})
endfunction()
