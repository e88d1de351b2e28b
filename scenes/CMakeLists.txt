simslam_module(scenes simslam_core assimp::assimp)
