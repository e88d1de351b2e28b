# A MAOMaps-like benchmark: 20 pairs of overlapping robot sequences, each
# pair in its own procedural apartment (set k uses seeds + k for scene,
# trajectory and noise), 320x240 at 90 deg, Kinect v1 depth noise beside
# the exact depth. Output: DIR/set_000 .. set_019, each with first/,
# second/, gt_cloud_merged.ply, gt_grid_merged.pgm/.yaml and pair.json.
# Long: shard it on a cluster (docs/slurm.md).
sets: 20
scene:
  type: procedural
  layout: apartment
  num_rooms: 5
  total_area: 80
  furniture_density: 0.5
  texture_set: mixed
  seed: 100
trajectory:
  type: tour
  rate_hz: 15
  max_speed: 0.5
  camera_height: 0.6        # m, a TurtleBot-height camera
  motion: {model: robot, wobble_amplitude: 0.5}
camera: {width: 320, height: 240, hfov_deg: 90}
renderer: {preset: quality}
sensor:
  depth: {model: kinect_v1}
output:
  gt_cloud_voxel: 0.05      # MAOMaps' GT maps are 5 cm clouds of 90k-500k points
  grid_resolution: 0.05
  grid_height_band: [0.1, 0.8]  # the robot's own height decides what blocks it
pair:
  iou_min: 0.2
  iou_max: 0.6
  attempts: 40
  min_length: 4             # m, MAOMaps' trajectories are 4-33 m long
  max_length: 33
seed: 100
