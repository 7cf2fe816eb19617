#!/usr/bin/env bash
# Installs every Debian 12 package posetransfer needs to build, test and run.
# Idempotent: when everything is already present it prints nothing and exits 0.
#   scripts/install-deps.sh                 build, test and run (what the README's commands use)
#   scripts/install-deps.sh --no-test-tools leave out what only the tests need beyond the
#                                           build (Node.js, podman); the container build uses it
set -euo pipefail
test_tools=1
case "${1:-}" in
  "") ;;
  --no-test-tools) test_tools=0 ;;
  *) echo "usage: scripts/install-deps.sh [--no-test-tools]" >&2; exit 2 ;;
esac

packages=(
  # toolchain
  cmake ninja-build pkg-config g++ ccache mold clang libclang-rt-14-dev
  # LibTorch (CPU) with a fast BLAS and the Gloo backend for data-parallel training
  libtorch-dev libopenblas0-openmp libgloo-dev libssl-dev
  # gRPC + Protobuf + Abseil
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler libabsl-dev
  # the server's /metrics endpoint
  libcpp-httplib-dev
  # geometry and mesh codec
  libeigen3-dev libdraco-dev draco
  # glTF / GLB in the CLI
  libtinygltf-dev
  # procedural characters, data sidecars and previews
  libmeshoptimizer-dev nlohmann-json3-dev libpng-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
)
# The independent Node.js gRPC client test (its npm packages install on first run) needs
# node and npm: Debian's nodejs + npm, unless a node with its own npm is already there.
if ((test_tools)); then
  if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
    packages+=(nodejs npm)
  fi
  # The container test (deploy/container-test.sh): podman without a Docker engine, a
  # debootstrap base image.
  packages+=(podman buildah runc debootstrap curl)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
((${#missing[@]} == 0)) && exit 0

if [[ $(id -u) -ne 0 ]]; then
  echo "install-deps: missing packages (${missing[*]}); run this script as root." >&2
  exit 1
fi
echo "install-deps: installing ${#missing[@]} package(s): ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
