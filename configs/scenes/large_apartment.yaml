# Large apartment: nine rooms (living, kitchen, bedrooms, study, bathroom,
# storage) off a long hall, about 140 m^2; loops through neighbouring rooms.
scene:
  type: procedural
  layout: apartment
  num_rooms: 9
  total_area: 140
  furniture_density: 0.5
  texture_set: mixed
  wall_height_min: 2.5
  wall_height_max: 2.8
  windows: true
  texture_resolution: 256
  seed: 2
