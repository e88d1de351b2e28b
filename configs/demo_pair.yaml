# `make demo`'s dataset: a MAOMaps-like pair (two robot tours through one
# small procedural flat whose observed floor areas overlap with an IoU in
# [0.2, 0.6]) at 320x240 and 10 Hz, about 190 frames per sequence, in ~30 s
# on 2 idle cores; `make demo` then runs the SLAM on both.
scene:
  type: procedural
  layout: apartment
  num_rooms: 3
  total_area: 40
  furniture_density: 0.4
  texture_resolution: 128
  texture_set: rich         # strong contrast: features for the SLAM on every wall
  seed: 1
trajectory:
  type: tour               # through the rooms' doors, looping inside each
  rate_hz: 10              # 7 cm between frames at full speed: ~200 frames per sequence, enough for the SLAM to track
  max_speed: 0.7           # m/s
  camera_height: 0.8       # m, a wheeled robot's camera
  motion: {model: robot, wobble_amplitude: 0.5}
camera: {width: 320, height: 240, hfov_deg: 90}
renderer: {backend: embree, preset: fast}
sensor:
  depth: {model: kinect_v1}   # depth_sensor/ next to the exact depth/
output:
  gt_cloud_voxel: 0.02        # m; coarse enough for a quick look in MeshLab
pair:
  iou_min: 0.2
  iou_max: 0.6
  attempts: 30
seed: 1
