# One short sequence through the default small apartment: 320x240, a
# hand-held camera, every channel written (range, normals, instance ids).
scene:
  type: procedural
  layout: apartment
  num_rooms: 4
  total_area: 60
  seed: 1
trajectory:
  type: tour
  rate_hz: 30
  max_speed: 0.5
  camera_height: 1.4
  motion: {model: handheld}
  tour: {max_rooms: 2, close_loop: true}
camera: {width: 320, height: 240, fx: 262.5, fy: 262.5, cx: 159.5, cy: 119.5}
renderer: {preset: fast}
sensor:
  depth: {model: kinect_v1}
output: {normals: true, instance: true}
seed: 1
