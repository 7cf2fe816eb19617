#!/usr/bin/env bash
# The benchmark: installs dependencies, builds, generates the procedural data set and
# scores every method on its test pair lists, writing everything to out/benchmark/:
#  1. posetransfer-synth -> out/benchmark/data (about 100 s, ~580 MB) and its contact sheet;
#  2. posetransfer-eval for the source / oracle / oracle-no-twist baselines and the
#     shipped models (models/humanoid/1 on the humanoid and cross-resolution lists,
#     models/quadruped/1 on the quadruped list), JSON reports and preview PNGs
#     (source | target | result | truth);
#  3. with ../shared/data/real-dev present: the real-character triplets, no transfer vs
#     the humanoid model.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

scripts/install-deps.sh
echo "== building (build/)"
scripts/build.sh

out="$root/out/benchmark"
data="$out/data"
mkdir -p "$out"
bin=build/bin

echo "== generating the procedural data set ($data)"
if [[ ! -f "$data/dataset.json" ]]; then
  "$bin/posetransfer-synth" --out "$data" | tail -n 5
else
  echo "(already there; delete it to regenerate)"
fi

for method in source oracle oracle-no-twist; do
  echo "== $method"
  "$bin/posetransfer-eval" --data "$data" --method "$method" --json "$out/$method.json"
done
echo "== models/humanoid/1 (humanoid, cross_resolution)"
"$bin/posetransfer-eval" --data "$data" --method model --model models/humanoid/1 \
  --lists humanoid,cross_resolution --json "$out/model_humanoid.json" --preview "$out/preview"
echo "== models/quadruped/1 (quadruped)"
"$bin/posetransfer-eval" --data "$data" --method model --model models/quadruped/1 \
  --lists quadruped --json "$out/model_quadruped.json" --preview "$out/preview"

real="$root/../shared/data/real-dev"
if [[ -d "$real" ]]; then
  echo "== real development characters (x1e-4): no transfer, then models/humanoid/1"
  "$bin/posetransfer-eval" --triplets "$real" | tail -n 1
  "$bin/posetransfer-eval" --triplets "$real" --model models/humanoid/1 | tail -n 1
fi
echo
echo "benchmark: wrote $out"
