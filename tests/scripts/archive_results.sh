#!/usr/bin/env bash
# scripts/archive_results: the small files of finished runs copied under the run's relative
# path, unfinished runs skipped, unchanged files not rewritten, a folder outside --base refused.
set -euo pipefail
src=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $1"; exit 1; }
r=$tmp/runs/sw/task1/otql/seed0
mkdir -p "$r/checkpoints" "$tmp/runs/sw/task1/otql/seed1"
printf 'task: task1\nseed: 0\n' >"$r/config.yaml"
echo '{"final": {}}' >"$r/summary.json"
printf 'step,success_rate\n10,0.5\n' >"$r/eval.csv"
printf 'step,wall_time_s\n10,1\n' >"$r/metrics.csv"
head -c 1000 /dev/urandom >"$r/checkpoints/step_10.pt"
printf 'task: task1\nseed: 1\n' >"$tmp/runs/sw/task1/otql/seed1/config.yaml"  # unfinished
cd "$tmp"
out=$(/usr/bin/python3 "$src/scripts/archive_results" runs/sw --dest arch 2>err) || fail "exit status"
grep -q "1 finished runs in arch (4 files written)" <<<"$out" || fail "summary line: $out"
grep -q "seed1: unfinished" err || fail "unfinished run not named"
for f in config.yaml summary.json eval.csv metrics.csv; do
  cmp -s "$r/$f" "arch/sw/task1/otql/seed0/$f" || fail "$f not copied"
done
[ ! -e arch/sw/task1/otql/seed0/checkpoints ] || fail "checkpoints copied"
[ ! -e arch/sw/task1/otql/seed1 ] || fail "unfinished run archived"
out=$(/usr/bin/python3 "$src/scripts/archive_results" runs/sw --dest arch 2>/dev/null)
grep -q "(0 files written)" <<<"$out" || fail "unchanged files rewritten: $out"
mkdir -p elsewhere
if /usr/bin/python3 "$src/scripts/archive_results" elsewhere --dest arch 2>err; then fail "folder outside --base accepted"; fi
grep -q "not below --base" err || fail "no message for a folder outside --base"
echo "archive_results: ok"
