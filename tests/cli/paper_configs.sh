#!/bin/bash
# The paper-scale configs: scripts/paper_configs.py's output is up to date, and every paper
# config (configs/*/paper/*.yaml) and every locomotion config loads (every key known and in range).
set -u
otql=$1 root=$2
cd "$root" || exit 1
/usr/bin/python3 scripts/paper_configs.py --check || exit 1
# One process for all of them (`otql config check`): about 1 s per otql start on a loaded machine.
files=()
for f in configs/*/paper/*.yaml configs/antmaze/*.yaml configs/humanoidmaze/*.yaml; do
  case "$f" in */collect_*) continue ;; esac  # collect configs: `otql collect`'s schema
  files+=("$f")
done
fail=0
out=$("$otql" config check "${files[@]}" 2>&1) || { echo "$out" | grep -v '^ok '; fail=1; }
n=${#files[@]}
[ $n -ge 128 ] || { echo "FAIL: only $n paper configs"; fail=1; }
# A broken file is reported by name with exit 2 (the check can fail).
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
printf 'runner:\n  stpes: 3\n' >"$tmp/bad.yaml"
if "$otql" config check "${files[0]}" "$tmp/bad.yaml" >"$tmp/out" 2>&1; then echo "FAIL: config check passed a bad file"; fail=1; fi
grep -q "FAIL  $tmp/bad.yaml: .*stpes" "$tmp/out" || { echo "FAIL: config check did not name the bad file and key"; cat "$tmp/out"; fail=1; }
[ $fail = 0 ] && echo "ok: $n paper configs load"
exit $fail
