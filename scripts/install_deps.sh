#!/usr/bin/env bash
# Installs every build and test dependency from Debian 12's apt (idempotent; uses sudo when not root).
# Set VOXFUSE_WITH_PEERS=1 to also install the benchmark peers (Open3D).
set -euo pipefail
packages=(build-essential cmake git pkg-config ccache
  libeigen3-dev libopenvdb-dev libtbb-dev libopencv-dev libpcl-dev
  libgtest-dev libgmock-dev libbenchmark-dev libgdal-dev gdal-bin libyaml-cpp-dev libceres-dev
  clang-14 libclang-rt-14-dev libomp-14-dev
  pybind11-dev python3-dev python3-numpy python3-pytest python3-dask python3-distributed)
if [ "${VOXFUSE_WITH_PEERS:-0}" = 1 ]; then packages+=(libopen3d-dev); fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} packages present"
  exit 0
fi
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
echo "install_deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install_deps: done"
