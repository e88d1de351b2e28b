# Google Benchmark binaries (bench_<name>), run by `make bench`, not by ctest.
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(src ${bench_srcs})
  get_filename_component(name ${src} NAME_WE)
  string(REPLACE "_bench" "" name ${name})
  add_executable(bench_${name} ${src})
  target_link_libraries(bench_${name} PRIVATE simslam_core simslam_scenes benchmark::benchmark simslam_warnings)
endforeach()
