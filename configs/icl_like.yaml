# ICL-NUIM-like: a hand-held camera at 640x480 and 30 Hz looping through a
# living room and back (loop closure), the ICL-NUIM depth noise model in
# depth_sensor/, exact depth in depth/.
scene:
  type: procedural
  layout: apartment
  num_rooms: 3
  total_area: 50
  furniture_density: 0.6
  texture_set: rich
  seed: 7
trajectory:
  type: tour
  rate_hz: 30
  max_speed: 0.4
  camera_height: 1.5
  motion: {model: handheld, shake_translation: 0.008, shake_rotation: 0.8}
  tour: {max_rooms: 2, close_loop: true}
# ICL-NUIM intrinsics; their fy = -480 flips y, OpenCV y-down makes it +480.
camera: {width: 640, height: 480, fx: 481.2, fy: 480.0, cx: 319.5, cy: 239.5}
renderer: {preset: quality}
sensor:
  depth: {model: icl_nuim}
output: {normals: true}
seed: 7
