# Exploration policies (frontiers, planner, controller). Behind the wall: core
# and the SLAM's public types only, never scenes, renderer or trajectories.
simslam_module(explore simslam_core simslam_slam nlohmann_json::nlohmann_json)
