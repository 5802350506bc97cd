#!/usr/bin/env bash
# Installs the Debian packages simip needs; idempotent and quiet when all are present.
set -euo pipefail
pkgs=(cmake make g++ pkg-config libbullet-dev libosmesa6-dev libopencv-dev libeigen3-dev
      libtorch-dev libopenblas0-openmp libglm-dev nlohmann-json3-dev libgtest-dev
      libbenchmark-dev libcli11-dev clang libclang-rt-14-dev python3-dev python3-pybind11
      python3-numpy python3-pytest libassimp-dev liburdfdom-dev libbullet-extras-dev
      python3-imageio python3-pil libdeflate-dev)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "setup: installing ${missing[*]}" >&2
sudo=""
[ "$(id -u)" -ne 0 ] && sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
