# Sourced by the shell tests: `expect CODE PATTERN -- command...` runs the command and checks its
# exit status and that its output (stdout + stderr) contains PATTERN; a mismatch prints the tail
# of the output and sets fail=1 (the caller starts with fail=0 and exits with $fail).
expect() {
  local code=$1 pattern=$2
  shift 3
  local out rc
  out=$("$@" 2>&1)
  rc=$?
  if [ "$rc" -ne "$code" ] || ! grep -qF -- "$pattern" <<<"$out"; then
    echo "FAIL: $* -> rc=$rc (want $code, '$pattern'), output:"
    echo "$out" | tail -5
    fail=1
  else
    echo "ok: $* -> $rc"
  fi
}

# wait_for_checkpoint DIR N: polls DIR/checkpoints/last until it names step_K.pt with K >= N
# (waiting for step_N itself can miss it: a fast run moves on within one poll).
wait_for_checkpoint() {
  local n
  for _ in $(seq 1 2000); do
    n=$(sed -n 's/.*step_\([0-9]*\)\.pt.*/\1/p' "$1/checkpoints/last" 2>/dev/null)
    [ "${n:-0}" -ge "$2" ] && return 0
    sleep 0.01
  done
  return 1
}

# start_otql_server LOG PORT_FILE ARGS...: `$otql serve` in the background on a free loopback
# port; waits for its port file, then sets `port` and `server_pid`. Exits the test (1) when the
# server does not come up, with the tail of LOG.
start_otql_server() {
  local log=$1 port_file=$2
  shift 2
  rm -f "$port_file"
  "$otql" serve --listen 127.0.0.1:0 --port-file "$port_file" "$@" >"$log" 2>&1 &
  server_pid=$!
  for _ in $(seq 1 600); do
    [ -s "$port_file" ] && { port=$(cat "$port_file"); return 0; }
    kill -0 "$server_pid" 2>/dev/null || break
    sleep 0.1
  done
  echo "FAIL: the server did not start"; tail -5 "$log"; exit 1
}
