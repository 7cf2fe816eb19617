#!/usr/bin/env bash
# Runs interop.test.js against a real posetransfer-server subprocess.
# Usage: run_interop_test.sh SERVER_BINARY MODEL_ROOT WORK_DIR
# The npm packages are in WORK_DIR/node_modules (install_packages.sh WORK_DIR).
set -euo pipefail
server=$1 models=$2 work=$3
here=$(cd "$(dirname "$0")" && pwd)
log="$work/server.log"
source "$here/../testing/start_server.sh"
start_server "$server" "$log" --model_root "$models" --worker_threads 1
POSETRANSFER_ADDRESS=127.0.0.1:$server_port NODE_PATH="$work/node_modules" node --test "$here/interop.test.js"
stop_server
grep -q "rpc=Transfer" "$log"
