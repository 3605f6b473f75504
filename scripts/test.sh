#!/usr/bin/env bash
# The test command of the README: installs what is missing, builds, runs the whole suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
cd build
ctest -j"${OCC_JOBS:-$(nproc)}" --output-on-failure --timeout 900 "$@"
