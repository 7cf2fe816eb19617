#!/usr/bin/env bash
# The benchmark: installs dependencies, builds, generates the procedural data set and
# scores every method on its test pair lists, writing everything to out/benchmark/:
#  1. posetransfer-synth -> out/benchmark/data (about 100 s, ~580 MB) and its contact sheet;
#  2. posetransfer-eval for the source / oracle / oracle-no-twist baselines and the
#     shipped models (the newest version of models/humanoid on the humanoid and
#     cross-resolution lists, of models/quadruped on the quadruped list, as the server
#     serves them), JSON reports and preview PNGs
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
humanoid=models/humanoid/$(scripts/newest-version.sh models/humanoid)
quadruped=models/quadruped/$(scripts/newest-version.sh models/quadruped)
echo "== $humanoid (humanoid, cross_resolution)"
"$bin/posetransfer-eval" --data "$data" --method model --model "$humanoid" \
  --lists humanoid,cross_resolution --json "$out/model_humanoid.json" --preview "$out/preview"
echo "== $quadruped (quadruped)"
"$bin/posetransfer-eval" --data "$data" --method model --model "$quadruped" \
  --lists quadruped --json "$out/model_quadruped.json" --preview "$out/preview"

real="$root/../shared/data/real-dev"
if [[ -d "$real" ]]; then
  echo "== real development characters (x1e-4): no transfer, then $humanoid"
  "$bin/posetransfer-eval" --triplets "$real" | tail -n 1
  "$bin/posetransfer-eval" --triplets "$real" --model "$humanoid" | tail -n 1
fi
echo
echo "benchmark: wrote $out"
