# The full regression suite: every sequence of the demo pair whole (~190
# frames each) with exact and noisy depth, the hand-held demo sequence
# (30 Hz, loops), repeated runs of the threaded SLAM for its spread, and the
# exploration with the SLAM in the loop. About ten minutes on 2 cores with
# -j 2 (docs/suite.md has the measured times).
name: full
defaults:
  timeout_s: 1800
  tolerance: {abs: 0.004, rel: 0.5}
datasets:
  pair-first: {config: ../configs/demo_pair.yaml, seed: 1, sequence: first}
  pair-second: {config: ../configs/demo_pair.yaml, seed: 1, sequence: second}
  handheld: {config: ../configs/demo_sequence.yaml, seed: 1}
scenarios:
  - name: pair-first-gt
    dataset: pair-first
    system: {type: slam, depth: gt}
    repeat: 2
    metrics:
      ate.rmse: {max: 0.03}
      rpe_trans.rmse: {max: 0.03}
      tracked_fraction: {min: 0.95, tolerance: {abs: 0.03, rel: 0}}
      ame_nn.rmse: {max: 0.05}
      ame_view.all.rmse: {max: 0.05}
  - name: pair-first-sensor
    dataset: pair-first
    system: {type: slam, depth: sensor}
    metrics:
      ate.rmse: {max: 0.05}
      tracked_fraction: {min: 0.95, tolerance: {abs: 0.03, rel: 0}}
  - name: pair-second-gt
    dataset: pair-second
    system: {type: slam, depth: gt}
    repeat: 2
    metrics:
      ate.rmse: {max: 0.03}
      tracked_fraction: {min: 0.95, tolerance: {abs: 0.03, rel: 0}}
      ame_nn.rmse: {max: 0.05}
  - name: pair-second-sensor
    dataset: pair-second
    system: {type: slam, depth: sensor}
    metrics:
      ate.rmse: {max: 0.05}
      tracked_fraction: {min: 0.95, tolerance: {abs: 0.03, rel: 0}}
  - name: handheld-gt
    dataset: handheld
    system: {type: slam, depth: gt}
    metrics:
      ate.rmse: {max: 0.05}
      kitti.t_err_percent: {}
      tracked_fraction: {min: 0.9, tolerance: {abs: 0.05, rel: 0}}
  - name: handheld-sensor-odometry
    dataset: handheld
    system: {type: slam, depth: sensor, options: {loop: {enabled: false}}}
    metrics:
      ate.rmse: {max: 0.15}
      tracked_fraction: {min: 0.9, tolerance: {abs: 0.05, rel: 0}}
  - name: explore-slam
    system: {type: explore, config: ../configs/explore/small_apartment.yaml, steps: 300, pose: slam}
    metrics:
      coverage: {min: 0.5, tolerance: {abs: 0.1, rel: 0.2}}
      collisions: {max: 10, tolerance: {abs: 3}}
      ate_rmse_m: {tolerance: {abs: 0.2, rel: 1.0}}
