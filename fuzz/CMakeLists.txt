# libFuzzer targets for simslam's file readers (docs/fuzzing.md): a project of
# its own, built with clang, holding only what the readers need (core's
# sources and eval's trajectory reader) instrumented for ASan + UBSan.
#   cmake -S fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz
cmake_minimum_required(VERSION 3.20)
project(simslam_fuzz CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "libFuzzer needs clang: -DCMAKE_CXX_COMPILER=clang++")
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(TBB REQUIRED)
find_package(nlohmann_json REQUIRED)

set(root ${CMAKE_CURRENT_SOURCE_DIR}/..)
set(sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined)
# -O1 with line tables (no build type): quick to build in CI, readable sanitizer stacks.
set(optimisation -O1 -gline-tables-only)
file(GLOB core_sources CONFIGURE_DEPENDS ${root}/core/src/*.cc)
add_library(fuzz_readers STATIC ${core_sources} ${root}/eval/src/trajectory_io.cc)
target_include_directories(fuzz_readers PUBLIC ${root}/core/include ${root}/eval/include)
target_compile_options(fuzz_readers PUBLIC ${sanitizers} ${optimisation} PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(fuzz_readers PUBLIC ${sanitizers})
target_link_libraries(fuzz_readers PUBLIC Eigen3::Eigen yaml-cpp OpenImageIO::OpenImageIO TBB::tbb
                                          nlohmann_json::nlohmann_json)

set(SIMSLAM_FUZZ_TARGETS ply pgm tum trajectory calibration config png)
foreach(t ${SIMSLAM_FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_${t}.cc)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${t} PRIVATE fuzz_readers)
endforeach()
