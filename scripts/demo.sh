#!/usr/bin/env bash
# The main job: installs dependencies, builds, and runs the most complete path that exists
# today, writing everything to out/demo/.
#
# What it does now (the transfer server, its CLI and the learned model are not built yet):
#  1. builds every binary into build/bin/;
#  2. generates the procedural benchmark (posetransfer-synth, about 30 s, ~400 MB) and its
#     contact sheet;
#  3. transfers the benchmark's test pairs with the oracle (true keypoints, twist and
#     weights through the project's IK/FK/LBS) and writes preview PNGs
#     (source | target | result | truth);
#  4. round-trips a real character through the upload codec and scores the no-transfer
#     baseline on the real development characters.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

scripts/install-deps.sh
echo "== building (build/)"
scripts/build.sh

out="$root/out/demo"
mkdir -p "$out"
bin=build/bin

echo "== generating the procedural data set (out/demo/data)"
if [[ ! -f "$out/data/dataset.json" ]]; then
  "$bin/posetransfer-synth" --out "$out/data" | tail -n 5
else
  echo "(already there; delete out/demo/data to regenerate)"
fi

echo "== oracle transfer on the test pairs, previews in out/demo/preview"
"$bin/posetransfer-eval" --data "$out/data" --method oracle --preview "$out/preview" \
  --json "$out/oracle.json"

data="$root/../shared/data/real-dev"
if [[ -d "$data" ]]; then
  echo "== codec round trip of a real character (mrfixit, 1504 vertices)"
  "$bin/posetransfer-meshtool" convert "$data/00_src.obj" "$out/00_src.drc" \
    --method edgebreaker --position_bits 14
  "$bin/posetransfer-meshtool" convert "$out/00_src.drc" "$out/00_src_roundtrip.obj"
  echo "== no-transfer baseline on the real development set (x1e-4)"
  "$bin/posetransfer-eval" --triplets "$data" | tail -n 1
fi

echo
echo "demo: wrote $out (data set, contact sheet data/contact_sheet.png, oracle.json, previews)"
echo "demo: pose transfer through the server and CLI is not built yet; this run exercised the"
echo "demo: generator, the kinematics (oracle), the codec and the benchmark metrics."
