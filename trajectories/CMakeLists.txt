simslam_module(trajectories simslam_scenes simslam_core embree TBB::tbb)
