#!/bin/bash
# The paper-scale configs: scripts/paper_configs.py's output is up to date, and every paper
# config (configs/*/paper/*.yaml) and every locomotion config loads (every key known and in range).
set -u
otql=$1 root=$2
cd "$root" || exit 1
/usr/bin/python3 scripts/paper_configs.py --check || exit 1
fail=0 n=0
for f in configs/*/paper/*.yaml configs/antmaze/*.yaml configs/humanoidmaze/*.yaml; do
  case "$f" in */collect_*) continue ;; esac  # collect configs: `otql collect`'s schema
  n=$((n + 1))
  if ! out=$("$otql" config show --config "$f" 2>&1); then
    echo "FAIL: $f: $out"; fail=1
  fi
done
[ $n -ge 128 ] || { echo "FAIL: only $n paper configs"; fail=1; }
[ $fail = 0 ] && echo "ok: $n paper configs load"
exit $fail
