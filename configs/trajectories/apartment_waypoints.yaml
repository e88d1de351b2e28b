# A scripted walk through the default apartment (configs/scenes/small_apartment.yaml):
# from the hall into the living room, round it, and through its side door
# into bedroom 1, camera at 1.2 m looking half a metre ahead.
trajectory:
  type: waypoints
  rate_hz: 30
  start_time: 1.0
  clearance: 0.3              # metres from walls and furniture, checked on every pose
  max_speed: 0.5              # m/s, walking slowly
  max_acceleration: 0.5       # m/s^2 ramps at start and end
  orientation: look_ahead
  look_ahead: 0.5
  waypoints:
    - [3.53, 3.98, 1.2]       # hall
    - [1.68, 3.98, 1.2]
    - [1.98, 4.58, 1.2]       # door hall -> living
    - [1.83, 5.43, 1.2]       # living
    - [2.78, 5.88, 1.2]
    - [2.68, 7.83, 1.2]
    - [1.33, 7.98, 1.2]
    - [1.33, 5.88, 1.2]
    - [2.78, 5.88, 1.2]
    - [3.53, 6.88, 1.2]       # door living -> bedroom 1
    - [4.33, 6.73, 1.2]
    - [5.33, 6.33, 1.2]       # bedroom 1
