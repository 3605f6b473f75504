#!/usr/bin/env bash
# Installs playwright-core (npm) into tests/studio/e2e/node (git-ignored) for the studio's
# end-to-end test in headless Chromium (Debian's `chromium`, installed by install-deps.sh).
# playwright-core drives an existing browser and downloads none. Idempotent.
set -euo pipefail
prefix="$(cd "$(dirname "$0")/.." && pwd)/tests/studio/e2e/node"
version=1.66.0
if [ -f "$prefix/node_modules/playwright-core/package.json" ] &&
   grep -q "\"version\": \"$version\"" "$prefix/node_modules/playwright-core/package.json"; then
  exit 0
fi
if ! command -v npm >/dev/null 2>&1; then
  echo "install-studio-e2e: npm not found (install nodejs); the studio end-to-end test will fail" >&2
  exit 1
fi
mkdir -p "$prefix"
npm install --silent --no-audit --no-fund --prefix "$prefix" "playwright-core@$version"
echo "install-studio-e2e: playwright-core $version in $prefix"
