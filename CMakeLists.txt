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
# x86-64-v2 (SSE4.2: every x86-64 CPU since 2009) by default: its blend
# instructions make the renderer's masked SIMD code about 6 % faster than the
# SSE2 baseline. `native` builds for this CPU (AVX-512 here: a third faster).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$")
  set(simslam_default_arch x86-64-v2)
else()
  set(simslam_default_arch "")
endif()
set(SIMSLAM_ARCH "${simslam_default_arch}" CACHE STRING
    "Target CPU for -march (x86-64-v2, native, ...); empty = the compiler's default")

# No fused multiply-add contraction, so a build for a wider instruction set
# (SIMSLAM_ARCH) computes the same floats and writes the same bytes as the
# portable one (checked on renders of the default apartment, docs/architecture.md).
add_compile_options(-ffp-contract=off)
if(SIMSLAM_ARCH)
  add_compile_options(-march=${SIMSLAM_ARCH})
endif()

include(cmake/SimslamModule.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(assimp REQUIRED)
find_package(TBB REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(embree 3 REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc features2d calib3d dnn)
find_package(Ceres REQUIRED)
find_package(octomap REQUIRED)

# The version string every output records (manifest, scene export headers).
add_compile_definitions(SIMSLAM_VERSION="${PROJECT_VERSION}")

add_subdirectory(core)
add_subdirectory(raycast)
add_subdirectory(scenes)
add_subdirectory(trajectories)
add_subdirectory(renderer)
add_subdirectory(depth)
add_subdirectory(slam)
add_subdirectory(explore)
add_subdirectory(eval)
add_subdirectory(sim)
add_subdirectory(suite)
add_subdirectory(dataset)
add_subdirectory(tools)
include(cmake/CheckWalls.cmake)

if(SIMSLAM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SIMSLAM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
