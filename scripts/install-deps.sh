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
  # GL without OSMesa (gone from Mesa 25): EGL surfaceless / device contexts (libEGL, libOpenGL)
  libegl-dev libgl-dev
  # exports
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev libcairo2-dev fonts-dejavu-core ffmpeg
  # IO, CLI, serving
  nlohmann-json3-dev libcli11-dev libzip-dev libdeflate-dev zlib1g-dev libcpp-httplib-dev
  # reading occ_infos.json: a nuScenes-sized file opens in ~2 s, not ~20 s (nlohmann-json's
  # parser alone takes ~5 s to tokenise it; docs/PERFORMANCE.md)
  libsimdjson-dev
  # PNG writes: ISA-L's igzip deflates 1080p image data ~5x faster than zlib level 1
  libisal-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev python3-numpy
  # figure and mesh tests: SVG parsed as XML (expat), PDFs probed and rasterised (poppler),
  # glTF checked by the Khronos validator (npm package, see tests/exports_fig/)
  libexpat1-dev poppler-utils nodejs
  # the studio: Boost.Beast serves the page and the WebSocket (header-only), libturbojpeg encodes
  # the streamed frames, Debian's chromium runs the end-to-end test (playwright-core drives it)
  libboost-dev libturbojpeg0-dev chromium
  # `occ studio --window`: GLFW opens the native window (ImGui's GLFW backend, shipped compiled in
  # libimgui-dev, is written for it); xvfb + xauth (xvfb-run) and libx11-dev (the test's click
  # helper sends X events) only for its tests, not at run time
  libglfw3-dev xvfb xauth libx11-dev
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive

# npm installs the Khronos glTF validator and playwright-core (below). Debian's nodejs package
# does not bring the npm command; Debian's npm package does. Only installed when no npm command
# exists, so a node/npm installed some other way (nvm, NodeSource) is left alone.
ensure_npm() {
  if command -v npm >/dev/null 2>&1; then return 0; fi
  echo "install-deps: no npm command; installing Debian's npm package"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends npm
}

# The Khronos glTF validator is an npm package, not a Debian one: installed into the test folder
# (git-ignored). The mesh tests fail, never skip, when it cannot run.
install_gltf_validator() {
  local prefix
  prefix="$(cd "$(dirname "$0")/.." && pwd)/tests/exports_fig/node"
  if [ -d "$prefix/node_modules/gltf-validator" ]; then return 0; fi
  npm install --silent --no-audit --no-fund --prefix "$prefix" gltf-validator@2.0.0-dev.3.10 ||
    echo "install-deps: could not install gltf-validator; the glTF validation tests will fail" >&2
}

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  ensure_npm
  install_gltf_validator
  bash "$(dirname "$0")/install-studio-e2e.sh"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} missing packages: ${missing[*]}"
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
ensure_npm
install_gltf_validator
bash "$(dirname "$0")/install-studio-e2e.sh"
echo "install-deps: done"
