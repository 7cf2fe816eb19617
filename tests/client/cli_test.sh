#!/usr/bin/env bash
# The posetransfer CLI against a real posetransfer-server subprocess on the shipped models:
# every command, every format in and out with the vertex order kept, rigged GLBs checked
# by an independent reader (glTF-Transform), motion from files, folders and a glTF
# animation with BVH, and the documented exit codes.
# Usage: cli_test.sh BIN_DIR MODEL_ROOT SAMPLES_DIR WORK_DIR NODE_MODULES
set -euo pipefail
bin=$1 models=$2 samples=$3 work=$4 node_modules=$5
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work" && mkdir -p "$work"
source "$here/../testing/start_server.sh"
start_server "$bin/posetransfer-server" "$work/server.log" --model_root "$models" \
  --default_model humanoid --worker_threads 1
port=$server_port
cli() { "$bin/posetransfer" --server "127.0.0.1:$port" "$@"; }
meshtool() { "$bin/posetransfer-meshtool" "$@"; }
gltf_check() { NODE_PATH="$node_modules" node "$here/../node/gltf_check.js" "$@"; }
expect_code() {  # CODE COMMAND...
  local want=$1; shift
  set +e; "$@" > "$work/out.txt" 2> "$work/err.txt"; local got=$?; set -e
  if [[ $got != "$want" ]]; then
    echo "FAIL: '$*' exited $got, expected $want" >&2; cat "$work/out.txt" "$work/err.txt" >&2; exit 1
  fi
}
same_vertices() {  # A B: vertex i of A is vertex i of B (within float / quantisation error)
  expect_code 0 meshtool compare "$1" "$2" --tolerance 2e-3
}
for _ in $(seq 1 600); do cli health --deadline 1 > /dev/null 2>&1 && break; sleep 0.2; done
src=$samples/humanoid_src.obj tgt=$samples/humanoid_tgt.obj
src_vertices=$(grep -c '^v ' "$src") tgt_vertices=$(grep -c '^v ' "$tgt")

# models, health, help.
expect_code 0 cli health
expect_code 0 cli models
newest=$("$here/../../scripts/newest-version.sh" "$models/humanoid")  # served: latest
grep -q "humanoid/$newest.*AVAILABLE" "$work/out.txt"
for command in transfer motion analyze models health; do
  expect_code 0 cli "$command" --help
  grep -q "usage: posetransfer $command" "$work/out.txt"
done

# transfer: OBJ in, every format out, each the reference's vertex order; weights as CSV
# and NPY; the preview PNG.
expect_code 0 cli transfer "$src" "$tgt" -o "$work/ref.obj" --weights "$work/w.csv" \
  --preview "$work/p.png"
[[ -s $work/p.png ]]
[[ $(grep -c . "$work/w.csv") == $((src_vertices + 1)) ]]
expect_code 0 cli transfer "$src" "$tgt" -o "$work/out.ply" --weights "$work/w.npy"
[[ $(head -c 6 "$work/w.npy" | tail -c 5) == NUMPY ]]
grep -aq "'shape': ($src_vertices, 24)" "$work/w.npy"
for ext in ply drc glb gltf; do
  [[ -f $work/out.$ext ]] || expect_code 0 cli transfer "$src" "$tgt" -o "$work/out.$ext"
  same_vertices "$work/ref.obj" "$work/out.$ext"
done

# meshtool render: one 320-pixel tile per mesh (PNG width 960 = bytes 0 0 3 192).
expect_code 0 meshtool render "$work/sheet.png" "$src" "$tgt" "$work/ref.obj" --yaw 0
[[ $(od -An -tu1 -j16 -N4 "$work/sheet.png" | tr -s ' ') == " 0 0 3 192" ]]
expect_code 2 meshtool render "$work/none.png"
expect_code 3 meshtool render "$work/none.png" "$work/missing.obj"

# Every format in: the source converted gives the reference's result, vertex for vertex.
# DRC through edgebreaker renumbers vertices and reorders faces and corners inside the
# bitstream: the result still comes back in the file's vertex order, and the surface
# points the networks read depend on the shape only, so it is the same result.
for ext in ply drc glb gltf; do
  meshtool convert "$src" "$work/src.$ext" --method edgebreaker > /dev/null
  expect_code 0 cli transfer "$work/src.$ext" "$tgt" -o "$work/from_$ext.obj"
  same_vertices "$work/ref.obj" "$work/from_$ext.obj"
done

# A new GLB result carries the predicted rig; the independent reader loads its skin.
gltf_check inspect "$work/out.glb" --vertices "$src_vertices" --joints 24

# analyze: an automatic rig, loaded with its skin by the independent reader.
expect_code 0 cli analyze "$tgt" -o "$work/rig.glb" --weights "$work/rig.csv" \
  --rig_out "$work/rig.json"
gltf_check inspect "$work/rig.glb" --vertices "$tgt_vertices" --joints 24 > "$work/out.txt"
grep -q '"skins":1' "$work/out.txt"
# A rigged GLB source keeps its rig in a GLB result.
expect_code 0 cli transfer "$work/rig.glb" "$src" -o "$work/kept.glb"
gltf_check inspect "$work/kept.glb" --vertices "$tgt_vertices" --joints 24
# Rig files: the source's predicted rig (analyze --rig_out) sent back as its own stands
# for what the server reads of it (the same result within 2% of the diagonal: a rig's
# source is read facing its joints' facing, and its twist from the whole set of samples,
# where the server reads the facing network's estimate and two subsets; measured 0.32%
# without the crop refiner, 1.11% with its two rounds, which move the joints the rig
# carries); a target takes a rig file's joints; broken or mismatched files are refused.
expect_code 0 cli analyze "$src" -o "$work/src_rig.glb" --rig_out "$work/src_rig.json"
grep -q '"joints":{"pelvis":\[' "$work/src_rig.json"
expect_code 0 cli transfer "$src" "$tgt" -o "$work/rigged.obj" --source_rig "$work/src_rig.json"
expect_code 0 meshtool compare "$work/ref.obj" "$work/rigged.obj" --tolerance 0.02
expect_code 0 cli transfer "$src" "$tgt" -o "$work/rigged_both.obj" \
  --source_rig "$work/src_rig.json" --target_rig "$work/rig.json"
expect_code 3 cli transfer "$src" "$tgt" -o "$work/x.obj" --source_rig "$work/rig.json"
grep -q "weights for $tgt_vertices vertices, but the mesh has $src_vertices" "$work/err.txt"
sed 's/"pelvis"/"hips"/' "$work/src_rig.json" > "$work/bad_rig.json"
expect_code 4 cli transfer "$src" "$tgt" -o "$work/x.obj" --source_rig "$work/bad_rig.json"
grep -q "source.rig.joints: unknown joint 'hips'" "$work/err.txt"
echo '{"joints": {"pelvis": [0, 1]}}' > "$work/bad_rig.json"
expect_code 3 cli transfer "$src" "$tgt" -o "$work/x.obj" --target_rig "$work/bad_rig.json"
# A rigged glTF's own skin as its rig (its bones carry the model's names here; a joint
# map renames others): the predicted rig, stored top-4, gives the plain result again.
expect_code 0 cli transfer "$work/rig.glb" "$src" -o "$work/kept_rig.glb" --source_rig "$work/rig.glb"
expect_code 0 meshtool compare "$work/kept.glb" "$work/kept_rig.glb" --tolerance 0.02
echo '{"pelvis": "pelvis"}' > "$work/map.json"
expect_code 4 cli transfer "$work/rig.glb" "$src" -o "$work/x.glb" --source_rig "$work/rig.glb" \
  --joint_map "$work/map.json"
grep -q "source.rig.joints: every joint of the model is needed; missing left_hip" "$work/err.txt"

# motion: files and a folder, one frame per target in order, with BVH.
mkdir -p "$work/poses"
cp "$tgt" "$work/poses/b.obj"
cp "$src" "$work/poses/a.obj"
expect_code 0 cli motion "$src" "$tgt" "$work/poses" -o "$work/frames" --bvh "$work/m.bvh" --batch 2
grep -q "3/3 frames" "$work/err.txt"   # the progress bar
[[ $(ls "$work/frames" | wc -l) == 3 ]]
same_vertices "$work/ref.obj" "$work/frames/frame_0000.obj"
same_vertices "$work/ref.obj" "$work/frames/frame_0002.obj"   # poses/b.obj is the target
grep -q "^Frames: 3$" "$work/m.bvh"
[[ $(grep -c "JOINT\|ROOT" "$work/m.bvh") == 24 ]]
# motion from a glTF animation written by the independent library: 1 s at 4 fps = 5 poses.
gltf_check animate "$work/rig.glb" "$work/anim.glb" left_elbow
gltf_check inspect "$work/anim.glb" --animations 1 > /dev/null
expect_code 0 cli motion "$src" "$work/anim.glb" -o "$work/anim" --fps 4 --format glb \
  --bvh "$work/anim.bvh"
[[ $(ls "$work/anim" | wc -l) == 5 ]]
grep -q "^Frames: 5$" "$work/anim.bvh"
gltf_check inspect "$work/anim/frame_0002.glb" --vertices "$src_vertices" --joints 24 > /dev/null
# The animation returns to its first pose at 1 s; halfway it differs.
same_vertices "$work/anim/frame_0000.glb" "$work/anim/frame_0004.glb"
expect_code 1 meshtool compare "$work/anim/frame_0000.glb" "$work/anim/frame_0002.glb" --tolerance 1e-3

# Exit codes: 2 usage, 3 input file, 4 refused by the server, 5 unavailable.
expect_code 2 cli transfer "$src"
expect_code 2 cli frobnicate
expect_code 2 cli transfer "$src" "$tgt" -o "$work/x.fbx"
expect_code 2 cli transfer "$src" "$tgt" -o "$work/x.obj" --weights "$work/w.txt"
expect_code 2 cli analyze "$src" -o "$work/x.obj"
expect_code 2 cli motion "$src" "$tgt" -o "$work/m2" --batch 0
expect_code 2 cli transfer "$src" "$tgt" -o "$work/x.obj" --up sideways
expect_code 2 cli transfer "$src" "$tgt" -o "$work/x.obj" --forward +y   # along up
expect_code 0 cli transfer "$src" "$tgt" -o "$work/forward.obj" --forward +z
# Each mesh's own axis: the target said to face +X is read otherwise (another result), and
# the same axis given both ways gives the same result.
expect_code 0 cli transfer "$src" "$tgt" -o "$work/forward_x.obj" --forward +z --target_forward +x
expect_code 1 meshtool compare "$work/forward.obj" "$work/forward_x.obj" --tolerance 1e-3
expect_code 0 cli transfer "$src" "$tgt" -o "$work/forward_z.obj" --source_forward +z --target_forward +z
expect_code 0 meshtool compare "$work/forward.obj" "$work/forward_z.obj" --tolerance 1e-6
expect_code 2 cli transfer "$src" "$tgt" -o "$work/x.obj" --target_forward sideways
grep -q -- "--target_forward" "$work/err.txt"
expect_code 3 cli transfer "$work/missing.obj" "$tgt" -o "$work/x.obj"
printf 'not a mesh\n' > "$work/bad.obj"
expect_code 3 cli transfer "$work/bad.obj" "$tgt" -o "$work/x.obj"
grep -q "bad.obj" "$work/err.txt"
printf 'glTF\x02\x00\x00\x00garbage' > "$work/bad.glb"
expect_code 3 cli analyze "$work/bad.glb" -o "$work/x.glb"
expect_code 3 cli motion "$src" "$work/no_such_folder" -o "$work/m3"
expect_code 4 cli transfer "$src" "$tgt" -o "$work/x.obj" --model dragon
grep -q "field model" "$work/err.txt"
# Only -1 means the server's default: another negative count reaches the server, which refuses it.
expect_code 4 cli transfer "$src" "$tgt" -o "$work/x.obj" --fit_steps -5
grep -q "options.fit_steps" "$work/err.txt"
expect_code 4 cli analyze "$src" -o "$work/x.glb" --model humanoid --version 99
expect_code 5 "$bin/posetransfer" --server 127.0.0.1:1 --deadline 2 models
stop_server
expect_code 5 cli health --deadline 2

# A server with TLS, client certificates and tokens: the CLI gets in only with all three;
# the token comes from $POSETRANSFER_TOKEN or --token_file, never from a flag value.
"$here/../testing/make_test_certs.sh" "$work/certs"
token=cli-test-token-0123456789
printf '%s\n' "$token" > "$work/tokens.txt"
start_server "$bin/posetransfer-server" "$work/tls_server.log" --model_root "$models" \
  --default_model humanoid --worker_threads 1 --tls_cert "$work/certs/server.pem" \
  --tls_key "$work/certs/server.key" --tls_client_ca "$work/certs/ca.pem" \
  --auth_tokens "$work/tokens.txt" --public_health=false
port=$server_port
tls=(--tls_ca "$work/certs/ca.pem" --tls_cert "$work/certs/client.pem" --tls_key "$work/certs/client.key")
for _ in $(seq 1 600); do
  POSETRANSFER_TOKEN=$token cli "${tls[@]}" health --deadline 1 > /dev/null 2>&1 && break; sleep 0.2
done
POSETRANSFER_TOKEN=$token expect_code 0 cli "${tls[@]}" transfer "$src" "$tgt" -o "$work/tls.obj"
same_vertices "$work/ref.obj" "$work/tls.obj"
printf '%s\n' "$token" > "$work/my_token"
expect_code 0 cli "${tls[@]}" --token_file "$work/my_token" models
expect_code 4 cli "${tls[@]}" models                         # no token
grep -q "bearer token" "$work/err.txt"
POSETRANSFER_TOKEN=wrong-token-0123456789 expect_code 4 cli "${tls[@]}" models
POSETRANSFER_TOKEN=$token expect_code 5 cli --tls_ca "$work/certs/ca.pem" models --deadline 5  # no client cert
POSETRANSFER_TOKEN=$token expect_code 5 cli models --deadline 5                                 # plaintext
POSETRANSFER_TOKEN=$token expect_code 5 cli --tls_ca "$work/certs/ca.pem" --tls_cert "$work/certs/expired.pem" \
  --tls_key "$work/certs/expired.key" models --deadline 5
expect_code 2 cli --tls_cert "$work/certs/client.pem" models  # certificate without key
expect_code 3 cli --tls_ca "$work/certs/missing.pem" models
expect_code 3 cli "${tls[@]}" --token_file "$work/missing_token" models
stop_server
echo "cli_test: ok"
