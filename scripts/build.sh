#!/usr/bin/env bash
# Configures (once) and builds posetransfer. Binaries land in build/bin/.
#   scripts/build.sh [ninja targets...]
# POSETRANSFER_BUILD_DIR, POSETRANSFER_BUILD_TYPE (Release) and CXX choose another tree.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${POSETRANSFER_BUILD_DIR:-$root/build}
# Relative paths in ccache keys: clones in other folders (CI) reuse the same cache.
export CCACHE_BASEDIR="$root"
type=${POSETRANSFER_BUILD_TYPE:-Release}
if [[ ! -f "$build/build.ninja" ]]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE="$type" >/dev/null
fi
cmake --build "$build" -- "$@"
