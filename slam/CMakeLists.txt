# The system under test: it sees sensor data only, so it links core and
# nothing that knows the ground truth (scenes, renderer, trajectories);
# depth/ gives it its depth (gt, sensor or the mono network); opencv_rgbd
# (contrib) is the dense fallback tracker.
simslam_module(slam simslam_core simslam_depth Ceres::ceres opencv_core opencv_imgproc opencv_features2d opencv_calib3d opencv_rgbd TBB::tbb nlohmann_json::nlohmann_json)
