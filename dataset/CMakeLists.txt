# dataset/: `simslam info`, `preview` and `export` over a simslam dataset,
# read through core's format reader; the MAOMaps export's ROS 1 bags through
# Debian's librosbag-dev when it is installed (SIMSLAM_ROSBAG).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
simslam_module(dataset simslam_core opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)

set(SIMSLAM_ROSBAG AUTO CACHE STRING
    "ROS 1 bags for `export maomaps`: ON, OFF, or AUTO (on when librosbag-dev is installed)")
if(NOT SIMSLAM_ROSBAG STREQUAL "OFF")
  find_path(SIMSLAM_ROSBAG_INCLUDE rosbag/bag.h)
  # Debian's rosbag headers include pluginlib and class_loader (ROS 2 style,
  # one folder deeper), which include rcpputils, rcutils and ament_index_cpp.
  set(rosbag_includes ${SIMSLAM_ROSBAG_INCLUDE})
  foreach(dep pluginlib class_loader rcpputils rcutils ament_index_cpp)
    find_path(SIMSLAM_ROSBAG_${dep}_INCLUDE ${dep} PATH_SUFFIXES ${dep} NO_CACHE)
    list(APPEND rosbag_includes ${SIMSLAM_ROSBAG_${dep}_INCLUDE})
  endforeach()
  set(rosbag_libs "")
  foreach(lib rosbag_storage roscpp_serialization rostime cpp_common console_bridge)
    find_library(SIMSLAM_ROSBAG_${lib}_LIB ${lib})
    list(APPEND rosbag_libs ${SIMSLAM_ROSBAG_${lib}_LIB})
  endforeach()
  if(SIMSLAM_ROSBAG_INCLUDE AND NOT rosbag_includes MATCHES "NOTFOUND" AND NOT rosbag_libs MATCHES "NOTFOUND")
    # ROS 1's generated messages use std::allocator<void>::rebind, gone in
    # C++20: the bag code is its own C++17 library with a ROS-free header.
    add_library(simslam_dataset_rosbag STATIC rosbag/bag_io.cc)
    set_target_properties(simslam_dataset_rosbag PROPERTIES CXX_STANDARD 17)
    target_include_directories(simslam_dataset_rosbag PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/rosbag)
    target_include_directories(simslam_dataset_rosbag SYSTEM PRIVATE ${rosbag_includes})
    target_link_libraries(simslam_dataset_rosbag PRIVATE ${rosbag_libs} simslam_warnings)
    target_link_libraries(simslam_dataset PUBLIC simslam_dataset_rosbag)
    target_compile_definitions(simslam_dataset PUBLIC SIMSLAM_HAVE_ROSBAG=1)
    message(STATUS "simslam_dataset: MAOMaps export with ROS 1 bags (librosbag-dev)")
  elseif(SIMSLAM_ROSBAG STREQUAL "ON")
    message(FATAL_ERROR "SIMSLAM_ROSBAG=ON but librosbag-dev, libsensor-msgs-dev or libgeometry-msgs-dev "
                        "is missing (tools/install-deps.sh installs them)")
  else()
    message(STATUS "simslam_dataset: no librosbag-dev: `export maomaps` is not available in this build")
  endif()
endif()
