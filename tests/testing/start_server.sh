# Sourced by the shell tests: start_server BINARY LOG ARGS... starts posetransfer-server on
# a free loopback port, sets $server_pid and $server_port, and kills the server on exit.
start_server() {
  local binary=$1 log=$2
  shift 2
  "$binary" --address 127.0.0.1:0 "$@" 2> "$log" &
  server_pid=$!
  trap 'kill $server_pid 2>/dev/null || true' EXIT
  server_port=""
  for _ in $(seq 1 300); do
    server_port=$(sed -n 's/.*listening on port \([0-9]*\).*/\1/p' "$log")
    [[ -n $server_port ]] && return 0
    kill -0 $server_pid 2>/dev/null || break
    sleep 0.1
  done
  echo "posetransfer-server did not start:" >&2
  cat "$log" >&2
  return 1
}

# stop_server: SIGTERM, which must drain and exit 0.
stop_server() {
  kill -TERM $server_pid
  wait $server_pid
  trap - EXIT
}
