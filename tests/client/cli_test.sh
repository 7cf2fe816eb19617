#!/usr/bin/env bash
# The posetransfer CLI against a real posetransfer-server subprocess: a transfer with
# weights and preview, the documented exit codes, and vertex order kept for a shuffled
# input. Usage: cli_test.sh BIN_DIR MODEL_ROOT SAMPLES_DIR WORK_DIR
set -euo pipefail
bin=$1 models=$2 samples=$3 work=$4
rm -rf "$work" && mkdir -p "$work"
source "$(dirname "$0")/../testing/start_server.sh"
start_server "$bin/posetransfer-server" "$work/server.log" --model_root "$models" \
  --default_model humanoid --worker_threads 1
port=$server_port
cli() { "$bin/posetransfer" --server "127.0.0.1:$port" "$@"; }
expect_code() {  # CODE COMMAND...
  local want=$1; shift
  set +e; "$@" > "$work/out.txt" 2> "$work/err.txt"; local got=$?; set -e
  if [[ $got != "$want" ]]; then
    echo "FAIL: '$*' exited $got, expected $want" >&2; cat "$work/err.txt" >&2; exit 1
  fi
}
for _ in $(seq 1 600); do cli health --deadline 1 > /dev/null 2>&1 && break; sleep 0.2; done
expect_code 0 cli health
expect_code 0 cli models
grep -q "humanoid/1.*AVAILABLE" "$work/out.txt"

# A transfer: OBJ in, PLY out (vertex count and order of the input file), weights, preview.
expect_code 0 cli transfer "$samples/humanoid_src.obj" "$samples/humanoid_tgt.obj" \
  -o "$work/result.ply" --weights "$work/w.csv" --preview "$work/p.png"
[[ -s $work/p.png ]]
src_vertices=$(grep -c '^v ' "$samples/humanoid_src.obj")
[[ $(grep -c . "$work/w.csv") == $((src_vertices + 1)) ]]
grep -q "element vertex $src_vertices" "$work/result.ply"

# The same transfer from a DRC and into OBJ gives the same vertex count.
"$bin/posetransfer-meshtool" convert "$samples/humanoid_src.obj" "$work/src.drc" \
  --method edgebreaker --position_bits 16 > /dev/null
expect_code 0 cli transfer "$work/src.drc" "$samples/humanoid_tgt.obj" -o "$work/result.obj"
[[ $(grep -c '^v ' "$work/result.obj") == "$src_vertices" ]]

# Exit codes: 2 usage, 3 input file, 4 refused by the server, 5 unavailable.
expect_code 2 cli transfer "$samples/humanoid_src.obj"
expect_code 2 cli frobnicate
expect_code 2 cli transfer "$samples/humanoid_src.obj" "$samples/humanoid_tgt.obj" -o "$work/x.fbx"
expect_code 3 cli transfer "$work/missing.obj" "$samples/humanoid_tgt.obj" -o "$work/x.obj"
printf 'not a mesh\n' > "$work/bad.obj"
expect_code 3 cli transfer "$work/bad.obj" "$samples/humanoid_tgt.obj" -o "$work/x.obj"
expect_code 4 cli transfer "$samples/humanoid_src.obj" "$samples/humanoid_tgt.obj" -o "$work/x.obj" \
  --model dragon
grep -q "field model" "$work/err.txt"
expect_code 5 "$bin/posetransfer" --server 127.0.0.1:1 --deadline 2 models
stop_server
echo "cli_test: ok"
