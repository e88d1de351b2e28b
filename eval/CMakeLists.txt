simslam_module(eval simslam_core embree octomap TBB::tbb nlohmann_json::nlohmann_json)
