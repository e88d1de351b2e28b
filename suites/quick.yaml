# The quick regression suite: simslam's own CI runs it (`ctest -L
# regression`, part of `make test`) against suites/quick_baseline.json.
# Small 320x240 robot sequences of the demo pair (configs/demo_pair.yaml,
# first 80 frames of each), the SLAM with exact and with noisy depth, the
# same SLAM driven through the external-command path, and a short
# closed-loop exploration. A few minutes on 2 cores (docs/suite.md).
#
# The thresholds (min/max) are sanity bounds that only a broken system
# crosses; regressions are found by the comparison with the baseline, whose
# tolerances (abs 4 mm / rel 60 % for the trajectory errors) are loose
# enough that the run-to-run spread of the threaded SLAM never trips them and
# tight enough that a SLAM with a tenth of its ORB features
# (features.num_features: 100) is reported as a regression (docs/suite.md).
name: quick
defaults:
  timeout_s: 600
  tolerance: {abs: 0.004, rel: 0.6}
datasets:
  first: {config: ../configs/demo_pair.yaml, seed: 1, frames: 80, sequence: first}
  second: {config: ../configs/demo_pair.yaml, seed: 1, frames: 80, sequence: second}
scenarios:
  - name: slam-gt-first
    dataset: first
    system: {type: slam, depth: gt}
    metrics:
      ate.rmse: {max: 0.05}
      rpe_trans.rmse: {max: 0.05}
      tracked_fraction: {min: 0.8, tolerance: {abs: 0.03, rel: 0}}
      ame_nn.rmse: {max: 0.1}
  - name: slam-sensor-second
    dataset: second
    system: {type: slam, depth: sensor}
    metrics:
      ate.rmse: {max: 0.1}
      rpe_trans.rmse: {max: 0.1}
      tracked_fraction: {min: 0.8, tolerance: {abs: 0.03, rel: 0}}
  - name: external-slam-first
    dataset: first
    # The built-in SLAM as an external system would be plugged in: a shell
    # command that writes {out}/trajectory.txt (and a map) from {sequence}.
    system:
      type: command
      run: "{simslam} slam {sequence} --out {out} --depth sensor --quiet --force"
    metrics:
      ate.rmse: {max: 0.1}
      tracked_fraction: {min: 0.8, tolerance: {abs: 0.03, rel: 0}}
  - name: explore-oracle
    system: {type: explore, config: ../configs/explore/small_apartment.yaml, steps: 150, pose: oracle}
    metrics:
      coverage: {min: 0.2, tolerance: {abs: 0.05, rel: 0.2}}
      collisions: {max: 5, tolerance: {abs: 2}}
