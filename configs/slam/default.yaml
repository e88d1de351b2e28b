# simslam RGB-D SLAM parameters: the built-in defaults, written out. Every key
# is optional; docs/slam.md explains each stage and parameter.
features:
  num_features: 1000      # ORB keypoints per frame
  num_levels: 8
  scale_factor: 1.2
  fast_threshold: 12
  min_fast_threshold: 5    # a second detection at this threshold when a frame has few corners
  grid_cell_px: 40        # keypoints are spread over cells of this size
tracking:
  reprojection_error_px: 2.0
  min_inliers: 20
  ransac_iterations: 100
  search_radius_px: 12.0
  max_hamming: 60
  match_ratio: 0.85
  local_keyframes: 8
  min_depth: 0.1
  max_depth: 6.0
  depth_sigma_m: 0.0012   # depth noise sigma(z) = depth_sigma_m + depth_sigma_growth (z - 0.4)^2
  depth_sigma_growth: 0.0019
  relocalization_attempts: 5
  relocalization_frames: 3 # frames in a row that must agree before a relocalisation is taken
  max_speed_mps: 3.0       # faster implied motion = a wrong pose (lost)
  max_angular_speed_dps: 360.0
  max_bridge_s: 1.0        # untracked frames this soon after a tracked one get the motion model's pose
  dense_fallback: true     # too few feature inliers: dense RGB-D alignment against the last keyframe
keyframes:
  min_tracked_ratio: 0.7
  min_tracked: 120
  max_translation_m: 0.3
  max_rotation_deg: 20.0
  max_frames: 30
local_ba:
  enabled: true
  window_keyframes: 6
  max_iterations: 8
  huber_px: 2.45
  threaded: true          # false: bit-reproducible runs
loop:
  enabled: true
  min_inliers: 40
  max_residual_m: 0.10
  max_residual_deg: 5.0
  max_drift_m: 0.10        # a loop may correct the odometry by at most this
  max_drift_ratio: 0.05    # + this fraction of the path between its keyframes
  max_drift_deg: 3.0
  max_drift_deg_per_m: 1.0
  place_recognition:
    num_tables: 4
    bits_per_word: 16
    seed: 7
    exclude_recent: 20
    min_relative_score: 0.75
    min_score: 0.02
    consistency_queries: 3
    consistency_window: 5
  pose_graph:
    loop_loss_scale: 1.0
    max_iterations: 100
map:
  voxel_size: 0.02
  min_depth: 0.1
  max_depth: 4.0
  pixel_stride: 2
  max_edge_step: 0.03      # depth step to a neighbour (fraction) that marks a silhouette pixel
  grid_resolution: 0.05
  obstacle_min_height: 0.10
  obstacle_max_height: 1.50
  grid_margin: 0.5
  max_build_points: 2097152  # points voxel-sorted at a time for the final map (24 B each): memory, not bytes
deterministic: false           # true: mapping inline, byte-identical runs on any number of threads
depth_scale_correction: false  # true: rescale each keyframe's depth to the map (monocular depth)
