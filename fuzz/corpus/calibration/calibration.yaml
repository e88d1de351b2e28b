# simslam sequence calibration
width: 64
height: 48
fx: 52.5
fy: 52.5
cx: 31.5
cy: 23.5
distortion: radtan
coeffs: [0.01, -0.002, 0.0001, 0.0, 0.0]
depth_scale: 5000
depth_kind: depth_z
max_range: 8.0
camera_height: 1.2
floor_z: 0.0
