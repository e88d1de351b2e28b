# simslam: synthetic RGB-D dataset generator and SLAM test harness.
cmake_minimum_required(VERSION 3.25)
project(simslam VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(SIMSLAM_WERROR "Treat warnings as errors (CI)" OFF)
option(SIMSLAM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SIMSLAM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SIMSLAM_BUILD_BENCH "Build the Google Benchmark suite" ON)

include(cmake/SimslamModule.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(assimp REQUIRED)
find_package(TBB REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(embree 3 REQUIRED)

# The version string every output records (manifest, scene export headers).
add_compile_definitions(SIMSLAM_VERSION="${PROJECT_VERSION}")

add_subdirectory(core)
add_subdirectory(scenes)
add_subdirectory(tools)

if(SIMSLAM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SIMSLAM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
