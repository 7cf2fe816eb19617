#!/usr/bin/env bash
# Prints the highest version number among the numbered folders of a model's directory
# (ROOT/NAME), the one the server's default "latest" policy serves; nothing when none.
#   scripts/newest-version.sh models/humanoid
set -euo pipefail
ls "$1" | grep -E '^[0-9]+$' | sort -n | tail -n 1
