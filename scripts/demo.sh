#!/usr/bin/env bash
# The main job: installs dependencies, builds, and runs the most complete path that exists
# today on the real development characters, writing results to out/demo/.
#
# What it does now (the transfer server and its CLI are not built yet):
#  1. builds every binary into build/bin/;
#  2. round-trips a real character through the upload codec: OBJ -> Draco (edgebreaker,
#     14-bit positions, original vertex order recorded) -> OBJ, and reports the sizes;
#  3. scores the no-transfer baseline (output = source) on the 30 real triplets with the
#     project's PMD and Chamfer metrics.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

scripts/install-deps.sh
echo "== building (build/)"
scripts/build.sh posetransfer-meshtool

data="$root/../shared/data/real-dev"
if [[ ! -d "$data" ]]; then
  echo "demo: the real development set is expected at $data" >&2
  exit 3
fi
out="$root/out/demo"
mkdir -p "$out"
tool=build/bin/posetransfer-meshtool

echo "== codec round trip of a real character (mrfixit, 1504 vertices)"
"$tool" convert "$data/00_src.obj" "$out/00_src.drc" --method edgebreaker --position_bits 14
"$tool" convert "$out/00_src.drc" "$out/00_src_roundtrip.obj"

echo "== no-transfer baseline on the real development set (x1e-4)"
"$tool" score "$data" | tee "$out/real_dev_baseline.txt"

echo
echo "demo: wrote $out/00_src.drc, $out/00_src_roundtrip.obj and $out/real_dev_baseline.txt"
echo "demo: pose transfer through the server and CLI is not built yet; this run exercised"
echo "demo: the build, the Draco upload path and the evaluation metrics."
