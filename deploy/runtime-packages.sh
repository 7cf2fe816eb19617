#!/usr/bin/env bash
# Prints the Debian packages that own the shared libraries BINARY... link, one per line:
# what the runtime image installs. Usage: runtime-packages.sh BINARY...
set -euo pipefail
for binary in "$@"; do
  ldd "$binary" | awk '/=> \// { print $3 } /^\t\/lib/ { print $1 }'
done | sort -u | while read -r lib; do
  # dpkg knows /lib/... or /usr/lib/... depending on the package (merged /usr).
  dpkg -S "$lib" 2>/dev/null || dpkg -S "$(realpath "$lib")" 2>/dev/null || dpkg -S "${lib#/usr}" 2>/dev/null \
    || { echo "runtime-packages: no package owns $lib" >&2; exit 1; }
done | cut -d: -f1 | sort -u
