#!/usr/bin/env bash
# Installs dependencies, builds and runs every test with ctest.
#   scripts/test.sh             release suite, the sanitizer stage, then the container stage
#   scripts/test.sh --fast      release suite only
#   scripts/test.sh --sanitize  sanitizer stage only: the torch-free tests under
#                               ASan + UBSan (clang), plus the libFuzzer decode target
#   scripts/test.sh --container container stage only: build the Dockerfile with podman and
#                               test the image (deploy/container-test.sh; needs root)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

release=1
sanitize=1
container=1
case "${1:-}" in
  "") ;;
  --fast) sanitize=0 container=0 ;;
  --sanitize) release=0 container=0 ;;
  --container) release=0 sanitize=0 ;;
  *) echo "usage: scripts/test.sh [--fast|--sanitize|--container]" >&2; exit 2 ;;
esac

scripts/install-deps.sh
jobs=$(nproc)

if ((release)); then
  echo "== release build (build/)"
  scripts/build.sh
  echo "== release tests"
  ctest --test-dir build --output-on-failure -j "$jobs"
fi

if ((sanitize)); then
  echo "== sanitizer build (build-sanitize/, ASan + UBSan, torch-free targets)"
  CXX=clang++ POSETRANSFER_BUILD_DIR="$root/build-sanitize" POSETRANSFER_BUILD_TYPE=Sanitize \
    scripts/build.sh
  echo "== sanitizer tests"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir build-sanitize --output-on-failure -j "$jobs"
fi

if ((container)); then
  echo "== container image (podman, deploy/container-test.sh)"
  scripts/build.sh posetransfer
  deploy/container-test.sh build/bin
fi
