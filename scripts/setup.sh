#!/usr/bin/env bash
# Installs exactly the Debian packages autodig needs. Idempotent: does nothing when all are present.
set -euo pipefail
PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev liburdfdom-dev libyaml-cpp-dev libnlopt-cxx-dev libopencv-dev
  libmujoco-dev libqhull-dev libosmesa6-dev libhdf5-dev
  libgtest-dev libbenchmark-dev
  libtorch-dev libopenblas0-openmp
  python3-h5py
)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
