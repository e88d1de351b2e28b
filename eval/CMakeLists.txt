simslam_module(eval simslam_core simslam_raycast octomap TBB::tbb nlohmann_json::nlohmann_json)
