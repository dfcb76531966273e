#!/usr/bin/env bash
# Installs the Debian packages fovea needs (only the missing ones) and configures + builds it.
# Idempotent: quick when everything is installed and built. Compiles through ccache when installed.
#   scripts/setup.sh [build-dir] [extra cmake args...]
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config
  libopencv-dev libeigen3-dev libcli11-dev nlohmann-json3-dev libspdlog-dev
  zlib1g-dev libgtest-dev libgmock-dev libbenchmark-dev gnuplot-nox
  libopencv-contrib-dev libboost-dev
  liblzf-dev  # PCD binary_compressed sweeps (fovea import)
  libzstd-dev liblz4-dev  # MCAP chunk compression (--record, fovea import FILE.mcap)
)
# Only for the test command (sanitizers, fuzzers, the browser test): scripts/test.sh sets it.
if [[ ${FOVEA_TEST_TOOLS:-0} == 1 ]]; then
  packages+=(clang libclang-rt-14-dev chromium)
  command -v npm >/dev/null || packages+=(nodejs npm)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if ((${#missing[@]})); then
  echo "fovea setup: installing ${missing[*]}"
  sudo_cmd=()
  if [[ $(id -u) -ne 0 ]]; then
    command -v sudo >/dev/null || { echo "fovea setup: need root (or sudo) to apt-get install ${missing[*]}" >&2; exit 1; }
    sudo_cmd=(sudo)
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

build_dir=${1:-build}
shift || true
jobs=$(nproc 2>/dev/null || echo 2)
source scripts/ccache.sh
if [[ ! -f "$build_dir/build.ninja" ]]; then
  cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" "$@" >/dev/null
fi
cmake --build "$build_dir" -j "$jobs"
