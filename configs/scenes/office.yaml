# Office floor: ten rooms (offices, a meeting room, a kitchen) on both sides
# of a corridor of about 19 m, 180 m^2 in all; every room opens onto the
# corridor, so long straight runs and many similar doors test loop closure.
scene:
  type: procedural
  layout: office
  num_rooms: 10
  total_area: 180
  furniture_density: 0.5
  texture_set: mixed
  wall_height_min: 2.6
  wall_height_max: 3.0
  windows: true
  texture_resolution: 256
  seed: 3
