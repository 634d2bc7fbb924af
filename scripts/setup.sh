#!/usr/bin/env bash
# Sets up triaxcal on a Debian 12 machine: installs the Debian packages it needs (when run as
# root and something is missing), configures a Release build in ./build and builds it.
# Idempotent: a second run with nothing changed only re-checks and returns in seconds.
#
#   scripts/setup.sh            # install what is missing, configure, build
#   BUILD_DIR=build-asan CMAKE_ARGS="-DTRIAXCAL_SANITIZE=ON" scripts/setup.sh
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(build-essential cmake libeigen3-dev libnlopt-cxx-dev nlohmann-json3-dev libcli11-dev
          libopenmpi-dev openmpi-bin
          catch2 libomp-dev python3 python3-matplotlib)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -eq 0 ]; then
    echo "setup: installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  else
    echo "setup: missing Debian packages: ${missing[*]}" >&2
    echo "setup: run as root, or: sudo apt-get install ${missing[*]}" >&2
    exit 1
  fi
fi

build_dir=${BUILD_DIR:-build}
jobs=$(nproc 2>/dev/null || echo 2)
# A portable binary by default: it runs on any x86-64 CPU and takes the kernel's AVX2+FMA or
# AVX-512 loops where the CPU has them (chosen at run time), as fast as a -march=native build
# on the AVX-512 Zen 5 host (`triaxcal bench`, 1 thread: 2.36e7 vs 2.30e7 particle-steps/s,
# within the host's noise) and with the same bits. CMAKE_ARGS=-DTRIAXCAL_NATIVE=ON compiles the
# rest for this CPU too.
# shellcheck disable=SC2086
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DTRIAXCAL_NATIVE=OFF ${CMAKE_ARGS:-} >/dev/null
cmake --build "$build_dir" -j "$jobs"
echo "setup: built $build_dir/triaxcal"
