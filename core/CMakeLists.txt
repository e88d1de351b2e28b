simslam_module(core Eigen3::Eigen yaml-cpp OpenImageIO::OpenImageIO TBB::tbb nlohmann_json::nlohmann_json)
