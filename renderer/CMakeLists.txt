simslam_module(renderer simslam_scenes simslam_core simslam_raycast embree TBB::tbb PkgConfig::OSMESA)
# GCC takes over 22 CPU-minutes on this file at -O1 with the sanitizers
# (docs/sanitize.md); it stays at -O0 in that build only.
if(SIMSLAM_SANITIZE)
  set_source_files_properties(src/embree_renderer.cc PROPERTIES COMPILE_OPTIONS -O0)
endif()
