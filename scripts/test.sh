#!/usr/bin/env bash
# Installs dependencies, builds and runs every test with ctest.
#   scripts/test.sh             release suite, then the sanitizer stage
#   scripts/test.sh --fast      release suite only
#   scripts/test.sh --sanitize  sanitizer stage only: the torch-free tests under
#                               ASan + UBSan (clang), plus the libFuzzer decode target
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

release=1
sanitize=1
case "${1:-}" in
  "") ;;
  --fast) sanitize=0 ;;
  --sanitize) release=0 ;;
  *) echo "usage: scripts/test.sh [--fast|--sanitize]" >&2; exit 2 ;;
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
