simslam_module(renderer simslam_scenes simslam_core embree TBB::tbb PkgConfig::OSMESA)
