simslam_module(scenes simslam_core assimp::assimp nlohmann_json::nlohmann_json)
