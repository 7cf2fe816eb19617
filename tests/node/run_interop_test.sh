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
"$server" --address 127.0.0.1:0 --model_root "$models" --worker_threads 1 2> "$log" &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
port=""
for _ in $(seq 1 300); do
  port=$(sed -n 's/.*listening on port \([0-9]*\).*/\1/p' "$log")
  [[ -n $port ]] && break
  kill -0 $pid 2>/dev/null || { cat "$log" >&2; exit 1; }
  sleep 0.1
done
[[ -n $port ]] || { echo "server did not start" >&2; cat "$log" >&2; exit 1; }
POSETRANSFER_ADDRESS=127.0.0.1:$port NODE_PATH="$work/node_modules" node --test "$here/interop.test.js"
# SIGTERM drains and exits 0.
kill -TERM $pid
wait $pid
trap - EXIT
grep -q "rpc=Transfer" "$log"
