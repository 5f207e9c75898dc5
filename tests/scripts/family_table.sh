#!/usr/bin/env bash
# scripts/family_table.py: per-family tables from aggregate's CSV — one row per task, averages
# over the tasks each agent finished and, where those differ, over the tasks all of them
# finished, the paper's reference row, variants and unfinished groups left out, bad input refused.
set -euo pipefail
src=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
h=task,agent,variant,seeds,last3_success,last3_std,final_success,final_std,best_success,best_std,nfe_per_action,ms_per_chunk,grad_steps,grad_steps_per_s,wall_min,unfinished,evals_in_headline
cat >"$tmp/a.csv" <<C
$h
scene-task1,otql,,3,0.5,0.1,0,0,0,0,2,1,10,1,1,0,3
scene-task2,otql,,2,0.3,0.0,0,0,0,0,2,1,10,1,1,0,3
scene-task1,fql,,1,0.2,0.0,0,0,0,0,2,1,10,1,1,0,3
scene-task1,otql,agent.coupling.lambda=1,3,0.9,0.0,0,0,0,0,2,1,10,1,1,0,3
scene-task2,fql,,0,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,1,0
puzzle-3x3-task1,dsrl,,1,1.0,0.0,0,0,0,0,2,1,10,1,1,0,3
C
out=$(/usr/bin/python3 "$src/scripts/family_table.py" "$tmp/a.csv")
echo "$out"
fail() { echo "FAIL: $1"; exit 1; }
grep -q '^| scene-task1 | — | — | — | — | 0.20 ± n/a (1) | 0.50 ± 0.10 (3) |$' <<<"$out" || fail "task row"
grep -q '^| scene-task2 | — | — | — | — | — | 0.30 ± 0.00 (2) |$' <<<"$out" || fail "unfinished group shown as a result"
grep -q '^| average (tasks run) | — | — | — | — | 0.20 (1/5) | 0.40 (2/5) |$' <<<"$out" || fail "average"
grep -q '^| average (the 1 task every agent shown ran) | — | — | — | — | 0.20 | 0.50 |$' <<<"$out" || fail "common-task average"
grep -c 'every agent shown ran' <<<"$out" | grep -qx 1 || fail "common-task average where the task sets agree (puzzle-3x3)"
grep -q '^| paper, 1M steps, OGBench (5-task mean) | — | 0.99 | — | — | 0.78 | 0.99 |$' <<<"$out" || fail "paper row"
grep -q '^\*\*puzzle-3x3\*\*' <<<"$out" || fail "second family"
! grep -q '0.90' <<<"$out" || fail "a variant entered the table"
printf 'x,y\n1,2\n' >"$tmp/bad.csv"
if /usr/bin/python3 "$src/scripts/family_table.py" "$tmp/bad.csv" 2>"$tmp/err"; then fail "bad CSV accepted"; fi
grep -q "family_table: " "$tmp/err" || fail "no message for a bad CSV"
echo "family_table: ok"
