#!/usr/bin/env bash
# Builds the Dockerfile with podman (no Docker engine, no registry: the debian:bookworm
# base image comes from debootstrap) and tests the container on loopback: health (from
# the host and the image's HEALTHCHECK), a transfer with the host's CLI, /metrics, a new
# model version copied into the mounted volume and served (hot reload), a version trained
# by the trainer in a second container on the same volume and served, and SIGTERM
# draining an in-flight motion before the server exits 0. Run as root on Debian 12.
#   deploy/container-test.sh BIN_DIR    (BIN_DIR holds the host's posetransfer CLI)
# WORK (default /var/tmp/posetransfer-container) keeps podman's storage, so the base image
# and unchanged layers are reused by the next run; the host's ccache is mounted into the
# build (CCACHE_DIR, default ~/.cache/ccache).
set -euo pipefail
bin=$(realpath "${1:?usage: deploy/container-test.sh BIN_DIR}")
root=$(cd "$(dirname "$0")/.." && pwd)
WORK=${WORK:-/var/tmp/posetransfer-container}
IMAGE=${IMAGE:-localhost/posetransfer:ci}
NAME=${NAME:-posetransfer-ci}
VOLUME=${VOLUME:-posetransfer-ci-models}
GRPC_PORT=${GRPC_PORT:-18051}
METRICS_PORT=${METRICS_PORT:-19090}
ccache_dir=${CCACHE_DIR:-$HOME/.cache/ccache}

t0=$SECONDS
say() { printf '[container-test %4ss] %s\n' "$((SECONDS - t0))" "$*"; }
fail() { echo "FAIL: $*" >&2; exit 1; }
for tool in podman runc debootstrap curl; do
  command -v "$tool" > /dev/null || fail "$tool is missing (scripts/install-deps.sh installs it)"
done

# podman configuration and storage inside $WORK.
mkdir -p "$WORK" "$ccache_dir"
cat > "$WORK/storage.conf" <<EOF
[storage]
driver = "overlay"
runroot = "$WORK/run"
graphroot = "$WORK/storage"
EOF
# crun refuses hybrid cgroup layouts -> runc; podman's default rlimits can exceed the hard
# limits of a CI machine -> cap them.
nofile=$(ulimit -Hn); [[ $nofile == unlimited || $nofile -gt 1048576 ]] && nofile=1048576
cat > "$WORK/containers.conf" <<EOF
[containers]
default_ulimits = ["nofile=$nofile:$nofile", "nproc=16384:16384"]
[engine]
runtime = "runc"
cgroup_manager = "cgroupfs"
events_logger = "file"
EOF
export CONTAINERS_STORAGE_CONF=$WORK/storage.conf CONTAINERS_CONF=$WORK/containers.conf

# The base image, made once by debootstrap from this machine's Debian mirror.
if ! podman image exists localhost/debian:bookworm; then
  mirror=$(awk '/^URIs:/ { print $2; exit }' /etc/apt/sources.list.d/*.sources 2>/dev/null || true)
  [[ -n $mirror ]] || mirror=$(awk '$1 == "deb" { print $2; exit }' /etc/apt/sources.list 2>/dev/null || true)
  [[ -n $mirror ]] || fail "no Debian mirror in the apt sources"
  rootfs=$WORK/rootfs
  rm -rf "$rootfs"
  say "debootstrap bookworm (minbase) from $mirror"
  debootstrap --variant=minbase bookworm "$rootfs" "$mirror" > "$WORK/debootstrap.log" 2>&1 \
    || { tail -20 "$WORK/debootstrap.log"; fail "debootstrap"; }
  rm -f "$rootfs/etc/apt/sources.list"
  cat > "$rootfs/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: $mirror
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: ${mirror%/debian}/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/lib/apt/lists/*
  tar -C "$rootfs" -c . | podman import -q --change 'CMD ["bash"]' \
    --change 'ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
    - localhost/debian:bookworm > /dev/null
  podman tag localhost/debian:bookworm docker.io/library/debian:bookworm
  rm -rf "$rootfs"
  say "base image imported"
fi

# --format docker keeps HEALTHCHECK; --pull=never: FROM debian:bookworm resolves locally.
say "building $IMAGE"
podman build --format docker --pull=never --volume "$ccache_dir:/ccache" -t "$IMAGE" "$root" \
  > "$WORK/build.log" 2>&1 || { tail -40 "$WORK/build.log"; fail "podman build"; }
say "image built: $(podman image inspect "$IMAGE" --format '{{.Size}}' | awk '{ printf "%.0f MB", $1 / 1e6 }')"
[[ $(podman image inspect "$IMAGE" --format '{{.Config.User}}') == posetransfer:posetransfer ]] \
  || fail "the image does not run as the posetransfer user"

podman rm -f -t 1 "$NAME" > /dev/null 2>&1 || true
podman volume rm -f "$VOLUME" > /dev/null 2>&1 || true
podman volume create "$VOLUME" > /dev/null
cleanup() {
  podman logs "$NAME" > "$WORK/server.log" 2>&1 || true
  podman rm -f -t 3 "$NAME" > /dev/null 2>&1 || true
  podman volume rm -f "$VOLUME" "$VOLUME-work" > /dev/null 2>&1 || true
}
trap cleanup EXIT
# A read-only root file system, as the Kubernetes manifests run it.
podman run -d --read-only --name "$NAME" -p "127.0.0.1:$GRPC_PORT:50051" \
  -p "127.0.0.1:$METRICS_PORT:9090" -v "$VOLUME:/models" "$IMAGE" > /dev/null
cli() { "$bin/posetransfer" --server "127.0.0.1:$GRPC_PORT" "$@"; }

# Health from the host, then the image's own HEALTHCHECK.
for _ in $(seq 1 180); do cli health --deadline 1 > /dev/null 2>&1 && break; sleep 1; done
cli health > /dev/null || { podman logs "$NAME" | tail -20; fail "the server never became healthy"; }
podman healthcheck run "$NAME" > /dev/null || fail "HEALTHCHECK"
say "serving on 127.0.0.1:$GRPC_PORT, HEALTHCHECK passes"

# A transfer from the host's CLI.
out=$WORK/out
rm -rf "$out" && mkdir -p "$out"
cli transfer "$root/samples/humanoid_src.obj" "$root/samples/humanoid_tgt.obj" -o "$out/result.obj" \
  > "$out/transfer.txt"
[[ $(grep -c '^v ' "$out/result.obj") == $(grep -c '^v ' "$root/samples/humanoid_src.obj") ]] \
  || fail "the result does not have the source's vertices"
# The image ships versions 1..N of the humanoid; the server serves the newest.
shipped=$("$root/scripts/newest-version.sh" "$root/models/humanoid")
copied=$((shipped + 1)) trained=$((shipped + 2))
grep -q "model humanoid/$shipped" "$out/transfer.txt" || fail "not served by humanoid/$shipped"
curl -fsS "http://127.0.0.1:$METRICS_PORT/metrics" | grep -q '^posetransfer_requests_total' \
  || fail "/metrics"
say "transfer and /metrics answer"

# Hot reload: a new version appears in the mounted volume (copied, then renamed into place).
models=$(podman volume inspect "$VOLUME" --format '{{.Mountpoint}}')
[[ -d $models/humanoid/$shipped ]] || fail "the volume was not seeded with the image's models"
cp -r "$root/models/humanoid/$shipped" "$models/humanoid/.incoming-$copied"
mv "$models/humanoid/.incoming-$copied" "$models/humanoid/$copied"
for _ in $(seq 1 120); do
  cli models 2> /dev/null | grep -qP "^humanoid/$copied\tAVAILABLE" && break
  sleep 1
done
cli models | grep -qP "^humanoid/$copied\tAVAILABLE" || fail "humanoid/$copied was not loaded"
cli transfer "$root/samples/humanoid_src.obj" "$root/samples/humanoid_tgt.obj" -o "$out/copied.obj" \
  | grep -q "model humanoid/$copied" || fail "humanoid/$copied does not serve"
say "hot reload: humanoid/$copied serves"

# The compose file's trainer service: the same image as the trainer, in a second container
# sharing the volume, publishes the next version (quick preset); the server loads it.
trainer="${NAME}-trainer"
podman rm -f "$trainer" > /dev/null 2>&1 || true
podman volume rm -f "$VOLUME-work" > /dev/null 2>&1 || true
podman run --rm --read-only --name "$trainer" -v "$VOLUME:/models" -v "$VOLUME-work:/work" \
  --entrypoint /bin/sh "$IMAGE" -c \
  "posetransfer-synth --out /work/data --preset small > /dev/null && posetransfer-train \
   --data /work/data --species humanoid --preset quick --model_root /models --name humanoid \
   --work_dir /work/train" > "$WORK/trainer.log" 2>&1 || { tail -20 "$WORK/trainer.log"; fail "the trainer"; }
for _ in $(seq 1 120); do
  cli models 2> /dev/null | grep -qP "^humanoid/$trained\tAVAILABLE" && break
  sleep 1
done
cli transfer "$root/samples/humanoid_src.obj" "$root/samples/humanoid_tgt.obj" -o "$out/trained.obj" \
  | grep -q "model humanoid/$trained" || fail "the trained humanoid/$trained does not serve"
say "trainer container published humanoid/$trained and it serves"

# Drain: SIGTERM while a 40-frame motion is running; it completes and the server exits 0.
targets=()
for _ in $(seq 1 40); do targets+=("$root/samples/humanoid_tgt.obj"); done
cli motion "$root/samples/humanoid_src.obj" "${targets[@]}" -o "$out/frames" --batch 40 \
  > "$out/motion.txt" 2> "$out/motion.err" &
motion=$!
for _ in $(seq 1 300); do grep -q "/s" "$out/motion.err" 2> /dev/null && break; sleep 0.1; done
grep -q "/s" "$out/motion.err" || fail "the motion did not start"
podman stop -t 60 "$NAME" > /dev/null
wait "$motion" || { cat "$out/motion.err"; fail "the in-flight motion did not complete"; }
[[ $(ls "$out/frames" | wc -l) == 40 ]] || fail "the motion wrote $(ls "$out/frames" | wc -l) frames"
[[ $(podman inspect "$NAME" --format '{{.State.ExitCode}}') == 0 ]] || fail "the server did not exit 0"
podman logs "$NAME" 2>&1 | grep -q "drained, exiting" || fail "no drain in the server log"
say "SIGTERM drained the in-flight motion (40 frames) and the server exited 0"
say "all container checks passed"
