simslam_module(trajectories simslam_scenes simslam_core simslam_raycast embree TBB::tbb)
