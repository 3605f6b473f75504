#!/usr/bin/env bash
# Installs the Debian packages this project builds and tests with. Idempotent: only what is
# missing is installed, so a second run is a no-op. Works as root on a bare Debian 12 machine.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake pkg-config ccache git
  # model runtime
  libtorch-dev libopenblas0-pthread libjemalloc-dev libsentencepiece-dev
  # renderer
  libembree-dev libosmesa6-dev libimgui-dev libassimp-dev libeigen3-dev libstb-dev libpng-dev
  # exports
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev libcairo2-dev fonts-dejavu-core ffmpeg
  # IO, CLI, serving
  nlohmann-json3-dev libcli11-dev libzip-dev zlib1g-dev libcpp-httplib-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev python3-numpy
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} missing packages: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
