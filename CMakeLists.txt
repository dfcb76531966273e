cmake_minimum_required(VERSION 3.25)
project(fovea VERSION 0.1.0 LANGUAGES CXX)

# Default the build type only when the user did not choose one.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(FoveaTargets)

option(FOVEA_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FOVEA_BUILD_BENCHMARKS "Build the Google Benchmark binaries" ON)

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)

# Modules, in dependency order. One folder = one library = one namespace.
add_subdirectory(core)
add_subdirectory(odometry)
add_subdirectory(io)
add_subdirectory(cloud)
add_subdirectory(sensor)
add_subdirectory(replay)
add_subdirectory(receiver)
add_subdirectory(viz)
add_subdirectory(attention)
add_subdirectory(planner)
add_subdirectory(ros)
add_subdirectory(mcap)
add_subdirectory(loop)
add_subdirectory(eval)
add_subdirectory(reports)
add_subdirectory(peers)
add_subdirectory(protocol)
add_subdirectory(runtime)
add_subdirectory(viewer)
add_subdirectory(foxglove)
add_subdirectory(apps)

if(FOVEA_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(FOVEA_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()

if(FOVEA_BUILD_FUZZERS)  # libFuzzer targets, clang only: scripts/fuzz.sh
  add_subdirectory(fuzz)
endif()
