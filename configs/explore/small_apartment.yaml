# Closed-loop exploration of the small apartment (configs/scenes/small_apartment.yaml):
# four rooms off a hall, ~60 m^2, a 0.18 m robot with its camera at 0.8 m,
# Habitat-like discrete actions, the frontier policy on the SLAM's own pose
# and map, 1000 steps (ANS's budget). docs/explore.md documents every key.
scene:
  type: procedural
  layout: apartment
  num_rooms: 4
  total_area: 60
  furniture_density: 0.5
  texture_set: mixed
  wall_height_min: 2.5
  wall_height_max: 2.8
  windows: true
  texture_resolution: 256
  seed: 1
camera: {width: 320, height: 240, hfov_deg: 90}
renderer: {backend: embree, preset: fast}
robot:
  radius: 0.18              # m, a round base
  height: 0.9               # m; obstacles from obstacle_min_height up to here block it
  camera_height: 0.8        # m, level camera at the base's centre
  forward_step: 0.25        # m, discrete forward
  turn_step_deg: 10         # discrete turn
  forward_sigma: 0.01       # m, actuation noise per forward step
  turn_sigma_deg: 0.5       # actuation noise per action
actions: discrete
policy: {name: frontier}
pose: slam
steps: 1000
seed: 1
