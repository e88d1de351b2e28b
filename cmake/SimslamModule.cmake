# Shared compile settings (warnings, sanitizers) and the one-call module definition.
add_library(simslam_warnings INTERFACE)
target_compile_options(simslam_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-missing-field-initializers)
# GCC 12 reports -Wrestrict false positives inside std::string's operator+ at
# -O2/-O3 (GCC bug 105329); the warning finds nothing real in our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(simslam_warnings INTERFACE -Wno-restrict)
endif()
if(SIMSLAM_WERROR)
  target_compile_options(simslam_warnings INTERFACE -Werror)
endif()
if(SIMSLAM_SANITIZE)
  # -O1, as ASan advises: at -O0 the tests run a median 47x their Release
  # time (docs/sanitize.md), too slow for the whole suite in one sitting.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -O1)
  add_link_options(-fsanitize=address,undefined)
endif()

# simslam_module(NAME DEPS...): library simslam_NAME from NAME/src/*.cc with
# public headers in NAME/include. Sources are globbed so a new file needs no
# CMake edit; CONFIGURE_DEPENDS re-globs on every build.
function(simslam_module name)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
  if(NOT srcs)
    message(STATUS "simslam_${name}: no sources yet, module skipped")
    return()
  endif()
  add_library(simslam_${name} STATIC ${srcs})
  target_include_directories(simslam_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(simslam_${name} PUBLIC ${ARGN} PRIVATE simslam_warnings)
endfunction()
