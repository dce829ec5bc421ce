#!/usr/bin/env bash
# Configure and build one configuration of skinvdb.
#   tools/build.sh [release|asan]   → build/ or build-asan/
set -euo pipefail
cd "$(dirname "$0")/.."
config="${1:-release}"
jobs="$(nproc 2>/dev/null || echo 2)"
case "$config" in
  release) dir=build; flags=(-DCMAKE_BUILD_TYPE=Release -DSKIN_WERROR=ON) ;;
  asan)    dir=build-asan; flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DSKIN_WERROR=ON -DSKIN_SANITIZE=ON) ;;
  *) echo "usage: tools/build.sh [release|asan]" >&2; exit 2 ;;
esac
cmake -S . -B "$dir" -G Ninja "${flags[@]}" >/dev/null
cmake --build "$dir" -j "$jobs"
