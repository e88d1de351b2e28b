# The system under test: it sees sensor data only, so it links core and
# nothing that knows the ground truth (scenes, renderer, trajectories).
simslam_module(slam simslam_core Ceres::ceres opencv_core opencv_imgproc opencv_features2d opencv_calib3d TBB::tbb nlohmann_json::nlohmann_json)
