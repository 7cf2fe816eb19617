#!/usr/bin/env bash
# The main job: installs dependencies, builds, starts posetransfer-server on the shipped
# models, transfers the sample pose through the CLI and writes the result to out/demo/:
#   result.obj   samples/humanoid_src.obj in the pose of samples/humanoid_tgt.obj
#   weights.csv  the source's predicted skinning weights (V x 24, joint names in row 1)
#   preview.png  source | target | result, rendered on the CPU
#   server.log   one line per request
# then scores the result against the sample's ground truth (samples/humanoid_gt.obj).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

scripts/install-deps.sh
echo "== building (build/)"
scripts/build.sh

out="$root/out/demo"
mkdir -p "$out"
bin=build/bin
port=${POSETRANSFER_DEMO_PORT:-50051}
address=127.0.0.1:$port

echo "== starting posetransfer-server on $address (models/)"
"$bin/posetransfer-server" --address "$address" --model_root models --default_model humanoid \
  2> "$out/server.log" &
server=$!
trap 'kill $server 2>/dev/null || true' EXIT
for _ in $(seq 1 600); do
  "$bin/posetransfer" health --server "$address" --deadline 1 > /dev/null 2>&1 && break
  kill -0 $server 2>/dev/null || { cat "$out/server.log" >&2; exit 1; }
  sleep 0.2
done
"$bin/posetransfer" models --server "$address"

echo "== transferring samples/humanoid_src.obj into the pose of samples/humanoid_tgt.obj"
"$bin/posetransfer" transfer samples/humanoid_src.obj samples/humanoid_tgt.obj \
  -o "$out/result.obj" --weights "$out/weights.csv" --preview "$out/preview.png" \
  --server "$address"

echo "== scoring against the sample's ground truth (x1e-4)"
sample="$out/sample"
mkdir -p "$sample"
cp samples/humanoid_src.obj "$sample/00_src.obj"
cp samples/humanoid_tgt.obj "$sample/00_tgt.obj"
cp samples/humanoid_gt.obj "$sample/00_gt.obj"
echo -n "no transfer (the source as is): "
rm -f "$sample/00_out.obj"
"$bin/posetransfer-eval" --triplets "$sample" | tail -n 1
echo -n "the transfer:                    "
cp "$out/result.obj" "$sample/00_out.obj"
"$bin/posetransfer-eval" --triplets "$sample" | tail -n 1

kill -TERM $server
wait $server
trap - EXIT
echo
echo "demo: wrote $out/result.obj, weights.csv, preview.png and server.log"
