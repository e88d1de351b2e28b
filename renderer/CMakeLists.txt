simslam_module(renderer simslam_scenes simslam_core simslam_raycast embree TBB::tbb PkgConfig::OSMESA)
