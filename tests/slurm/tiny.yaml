# tests/slurm/suite.yaml's dataset: 40 frames at 160x120 (a few seconds to render).
scene: {type: procedural, layout: apartment, num_rooms: 2, total_area: 24, seed: 1}
trajectory: {type: tour, rate_hz: 10, max_speed: 0.5, camera_height: 1.2, motion: {model: handheld}}
camera: {width: 160, height: 120, hfov_deg: 80}
renderer: {preset: fast}
seed: 1
