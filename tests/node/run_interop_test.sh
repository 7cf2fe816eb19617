#!/usr/bin/env bash
# Runs interop.test.js against a real posetransfer-server subprocess.
# Usage: run_interop_test.sh SERVER_BINARY MODEL_ROOT WORK_DIR
# The npm packages (package-lock.json) install once into WORK_DIR/node_modules.
set -euo pipefail
server=$1 models=$2 work=$3
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$work"
if ! cmp -s "$here/package-lock.json" "$work/package-lock.json" || [[ ! -d $work/node_modules ]]; then
  cp "$here/package.json" "$here/package-lock.json" "$work/"
  (cd "$work" && npm ci --no-audit --no-fund --loglevel=error)
fi
log="$work/server.log"
source "$here/../testing/start_server.sh"
start_server "$server" "$log" --model_root "$models" --worker_threads 1
POSETRANSFER_ADDRESS=127.0.0.1:$server_port NODE_PATH="$work/node_modules" node --test "$here/interop.test.js"
stop_server
grep -q "rpc=Transfer" "$log"
