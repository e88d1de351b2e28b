simslam_module(eval simslam_core embree TBB::tbb nlohmann_json::nlohmann_json)
