simslam_module(sim simslam_renderer simslam_trajectories simslam_scenes simslam_core TBB::tbb nlohmann_json::nlohmann_json)
