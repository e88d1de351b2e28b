# A TurtleBot-like robot touring three rooms of the default apartment with a
# camera 0.6 m above the floor that rocks slightly on its suspension.
trajectory:
  type: tour
  seed: 1
  clearance: 0.3
  camera_height: 0.6
  max_speed: 0.4
  max_acceleration: 0.5
  tour:
    max_rooms: 3
    close_loop: true
  motion:
    model: robot
    max_angular_speed: 60         # deg/s
    max_angular_acceleration: 120 # deg/s^2
    pursuit_distance: 0.1
    wobble_amplitude: 0.5         # deg of pitch and roll
    wobble_frequency: 1.5         # Hz
