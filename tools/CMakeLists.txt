file(GLOB tool_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(simslam ${tool_srcs})
target_link_libraries(simslam PRIVATE simslam_core simslam_scenes CLI11::CLI11 simslam_warnings)
