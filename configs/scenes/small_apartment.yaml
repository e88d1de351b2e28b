# Small apartment: the default scene of `make demo`. Four rooms off a hall,
# about 60 m^2 of floor, medium furniture, textured surfaces and windows.
scene:
  type: procedural
  layout: apartment          # rooms on both sides of a hall
  num_rooms: 4               # not counting the hall
  total_area: 60             # m^2 of floor, hall included
  furniture_density: 0.5     # 0 = empty .. 1 = crowded (a walkable path is always kept)
  texture_set: mixed         # mixed | plain (low-texture stress test) | rich
  wall_height_min: 2.5       # metres; the height is drawn from the seed in [min, max]
  wall_height_max: 2.8
  windows: true              # glowing window panes in outer walls
  texture_resolution: 256    # pixels per side of each procedural texture
  seed: 1                    # same seed, same scene, byte for byte
