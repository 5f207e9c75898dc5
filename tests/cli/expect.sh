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
