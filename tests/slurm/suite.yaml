# The suite `make test-slurm` runs through the one-node Slurm cluster
# (tools/slurm_local.sh --suite) and again with the local backend: the
# built-in SLAM twice (repeat) and an external command that replays the
# ground truth, so every run is a Slurm job and the two backends must agree.
# The SLAM thresholds only say it ran and tracked: 160x120 is small for it
# (about 60 % tracked, ATE ~9 cm), and speed is not the point here.
name: slurm-proof
datasets:
  tiny: {config: tiny.yaml, seed: 3, frames: 40}
scenarios:
  - name: slam-gt
    dataset: tiny
    system: {type: slam, depth: gt}
    repeat: 2
    timeout_s: 300
    metrics:
      ate.rmse: {max: 0.3}
      tracked_fraction: {min: 0.4}
  - name: replay-gt
    dataset: tiny
    system: {type: command, run: "cp {sequence}/groundtruth.txt {out}/replay.txt", trajectory: replay.txt}
    timeout_s: 120
    metrics:
      ate.rmse: {max: 0.000001}
      tracked_fraction: {min: 0.99}
