#!/usr/bin/env bash
# Installs simslam's Debian build dependencies; a no-op (well under a second)
# when they are all present, so every make target can call it.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libyaml-cpp-dev libopenimageio-dev openimageio-tools libassimp-dev
  libembree-dev libosmesa6-dev libgl-dev libopencv-dev libceres-dev
  libnanoflann-dev libtbb-dev libcli11-dev nlohmann-json3-dev liboctomap-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-14-dev libfuzzer-14-dev  # fuzz/: libFuzzer targets (make fuzz, ctest -L fuzz)
  python3-torch python3-onnx python3-opencv  # tests/cli/depth_cli.sh: the depth training smoke run
  slurm-wlm munge  # tools/slurm_local.sh: the one-node Slurm proof (ctest slurm.one_node, make test-slurm)
  librosbag-dev libsensor-msgs-dev libgeometry-msgs-dev  # dataset/: export maomaps writes ROS 1 bags (optional: SIMSLAM_ROSBAG)
  python3-rosbag  # tests/cli/dataset_cli.sh: `rosbag info` reads the exported bags
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${missing[*]}"
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo=sudo
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
