# Depth sources for the SLAM (gt, sensor, mono network). Behind the wall:
# core and OpenCV only, never scenes, renderer or trajectories.
simslam_module(depth simslam_core opencv_core opencv_imgproc opencv_dnn TBB::tbb nlohmann_json::nlohmann_json)
