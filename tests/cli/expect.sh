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
