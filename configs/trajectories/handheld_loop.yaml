# A hand-held closed-loop tour of every room of the default apartment: the
# camera comes back to where it started, so SLAM sees a loop closure.
trajectory:
  type: tour
  rate_hz: 30
  seed: 3                     # loop directions, corner jitter and shake phases
  clearance: 0.3
  camera_height: 1.4          # chest height
  max_speed: 0.6
  max_acceleration: 0.8
  look_ahead: 0.6
  tour:
    start_room: hall
    max_rooms: 0              # all rooms
    close_loop: true
  motion:
    model: handheld
    shake_translation: 0.004  # metres per camera axis
    shake_rotation: 0.6       # degrees per axis
    shake_cutoff: 2.0         # Hz
    shake_components: 4
