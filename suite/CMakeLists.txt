simslam_module(suite simslam_core yaml-cpp nlohmann_json::nlohmann_json)
