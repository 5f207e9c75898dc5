#!/usr/bin/env bash
# scripts/aggregate: the headline is the mean of each run's last 3 evaluations, then mean ± std
# over seeds with the seed count; unfinished runs are counted, not averaged; folders that are not
# training runs (collect, bench) are skipped with a line on stderr naming each; "seeds" counts
# distinct seeds (runs sharing one are averaged); the folder above a sweep groups as the sweep.
set -euo pipefail
src=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
mk() {  # mk DIR SEED final best successes... (DIR under $tmp/sweep, or absolute)
  local d=$1 seed=$2; shift 2
  [ "${d#/}" != "$d" ] || d=$tmp/sweep/$d
  local final=$1 best=$2; shift 2
  mkdir -p "$d"
  : >"$d/config.yaml"
  printf 'step,env_steps,episodes,wall_time_s,success_rate,mean_return,mean_length,nfe_per_action,ms_per_chunk,unstable\n' >"$d/eval.csv"
  local k=0
  for s in "$@"; do k=$((k + 1000)); printf '%d,0,0,1,%s,-1,1,2,0.1,0\n' "$k" "$s" >>"$d/eval.csv"; done
  cat >"$d/summary.json" <<J
{"task": "t1", "agent": "a", "seed": $seed, "steps": $k, "final": {"success_rate": $final, "nfe_per_action": 2, "ms_per_chunk": 0.1},
 "best": {"success_rate": $best}, "wall_time_s": 60, "gradient_steps_per_s": 10}
J
}
mk t1/a/seed0 0 0.6 0.9 0.9 0.0 0.3 0.6   # last 3: (0.0 + 0.3 + 0.6) / 3 = 0.3
mk t1/a/seed1 1 0.8 0.8 0.1 0.4 0.6 0.8   # last 3: 0.6
# Not training runs, skipped: what `otql collect` and `otql bench env` write.
mkdir -p "$tmp/sweep/collect-x" "$tmp/sweep/bench-y"
printf 'task: t1\nepisodes: 2\npath: x.h5\n' >"$tmp/sweep/collect-x/config.yaml"
echo '{"path": "x.h5", "transitions": 40, "mode": "navigate", "generation_s": 1.0, "bytes": 5000}' \
  >"$tmp/sweep/collect-x/summary.json"
printf 'task: t1\nagent:\n  name: otql\n' >"$tmp/sweep/bench-y/config.yaml"
echo '{"machine": {"cores": 2}, "rows": [{"setting": "single env", "env_steps_per_s": 361}]}' >"$tmp/sweep/bench-y/summary.json"
mkdir -p "$tmp/sweep/t1/a/seed2/checkpoints"   # unfinished: config.yaml (written at the start), no summary
printf 'seed: 2\ntask: t1\nagent:\n  name: a\n  flow:\n    name: x\n' >"$tmp/sweep/t1/a/seed2/config.yaml"
out=$(/usr/bin/python3 "$src/scripts/aggregate" "$tmp/sweep" --csv "$tmp/out.csv" 2>"$tmp/err")
echo "$out"; cat "$tmp/err"
for d in collect-x bench-y; do
  [ "$(grep -c "^aggregate: skipped $tmp/sweep/$d (not a training run" "$tmp/err")" = 1 ] || { echo "FAIL: no skip line for $d"; exit 1; }
done
[ "$(wc -l <"$tmp/err")" = 2 ] || { echo "FAIL: stderr has more than the two skip lines"; exit 1; }
# Runs written before eval.csv had `progress`: "—"; a run with it: the mean of its last 3.
grep -q '| t1 | a | 2 (+1 unfinished) | .* | — |$' <<<"$out" || { echo "FAIL: progress of old-format runs"; exit 1; }
pd=$tmp/progress/t9/b/seed0
mkdir -p "$pd"; : >"$pd/config.yaml"
printf 'step,env_steps,episodes,wall_time_s,success_rate,mean_return,mean_length,nfe_per_action,ms_per_chunk,unstable,progress\n1,0,0,1,0,-1,1,2,0.1,0,0.1\n2,0,0,1,0,-1,1,2,0.1,0,0.5\n3,0,0,1,0.5,-1,1,2,0.1,0,0.6\n4,0,0,1,0.5,-1,1,2,0.1,0,0.7\n' >"$pd/eval.csv"
echo '{"task": "t9", "agent": "b", "seed": 0, "steps": 4, "final": {"success_rate": 0.5, "nfe_per_action": 2, "ms_per_chunk": 0.1}, "best": {"success_rate": 0.5}, "wall_time_s": 60, "gradient_steps_per_s": 10}' >"$pd/summary.json"
pout=$(/usr/bin/python3 "$src/scripts/aggregate" "$tmp/progress")
grep -q '| t9 | b | 1 | .* | 0.60 |$' <<<"$pout" || { echo "$pout"; echo "FAIL: progress column"; exit 1; }
# mean 0.45, sample std of (0.3, 0.6) = 0.2121
grep -q '| t1 | a | 2 (+1 unfinished) | 0.45 ± 0.21 | 0.70 ± 0.14 | 0.85 ± 0.07 |' <<<"$out" || { echo "FAIL: table row"; exit 1; }
/usr/bin/python3 - "$tmp/out.csv" <<'P'
import csv, sys
r = next(csv.DictReader(open(sys.argv[1])))
assert r["seeds"] == "2" and abs(float(r["last3_success"]) - 0.45) < 1e-9, r
assert abs(float(r["last3_std"]) - 0.212132) < 1e-5 and r["unfinished"] == "1", r
P
# Distinct seeds: the same seed under a second root (success 0.8 in its last 3) is averaged with
# the first (0.6) into one seed of 0.7, with a warning; the rows: seed 0 = 0.3, seed 1 = 0.7.
mk "$tmp/other/t1/a/seed1" 1 0.8 0.8 0.8 0.8 0.8 0.8
out=$(/usr/bin/python3 "$src/scripts/aggregate" "$tmp/sweep" "$tmp/other" 2>"$tmp/err")
echo "$out"; cat "$tmp/err"
grep -q '| t1 | a | 2 (+1 unfinished) | 0.50 ± 0.28 |' <<<"$out" || { echo "FAIL: distinct seeds"; exit 1; }
grep -q "^aggregate: t1/a: seed 1 has 2 runs" "$tmp/err" || { echo "FAIL: no warning for a repeated seed"; exit 1; }
# The same run reached through two roots counts once; the folder above the sweep groups the same.
out=$(/usr/bin/python3 "$src/scripts/aggregate" "$tmp" "$tmp/sweep" 2>"$tmp/err")
grep -q '| t1 | a | 2 (+1 unfinished) | 0.50 ± 0.28 |' <<<"$out" || { echo "$out"; echo "FAIL: parent root"; exit 1; }
! grep -q "has 2 runs.*sweep/t1/a/seed0" "$tmp/err" || { echo "FAIL: a run counted twice"; exit 1; }
# A variant (sweep --vary) stays apart from the plain runs when the root is inside <task>/<agent>.
mk t1/a/k=v/seed0 0 0.2 0.2 0.2 0.2 0.2
out=$(/usr/bin/python3 "$src/scripts/aggregate" "$tmp/sweep/t1/a" 2>"$tmp/err")
grep -q '| t1 | a (k=v) | 1 | 0.20 ± n/a |' <<<"$out" || { echo "$out"; echo "FAIL: variant under an agent root"; exit 1; }
! grep -q "has 2 runs" "$tmp/err" || { cat "$tmp/err"; echo "FAIL: a variant merged with the plain run"; exit 1; }
rm -r "$tmp/sweep/t1/a/k=v"
# A plain `otql train --out DIR` folder with a variant-free identity from its summary.json.
mk "$tmp/plain" 5 0.5 0.5 0.5
out=$(/usr/bin/python3 "$src/scripts/aggregate" "$tmp/plain")
grep -q '| t1 | a | 1 | 0.50 ± n/a (1 eval) |' <<<"$out" || { echo "$out"; echo "FAIL: plain folder"; exit 1; }
# Only folders that are not training runs: exit 1, saying so.
if /usr/bin/python3 "$src/scripts/aggregate" "$tmp/sweep/collect-x" 2>"$tmp/err"; then echo "FAIL: exit 0 without runs"; exit 1; fi
grep -q "no training runs under" "$tmp/err" || { echo "FAIL: no message without runs"; exit 1; }
# Configs: runs whose config.yaml differ on a key both have (not seed, threads, paths) are not
# averaged: a group of their own, named on stderr; a key only one has (an older otql) does not split.
mk "$tmp/cfg/t1/a/seed0" 0 0.1 0.1 0.1 0.1 0.1
mk "$tmp/cfg/t1/a/seed1" 1 0.3 0.3 0.3 0.3 0.3
mk "$tmp/cfg/t1/a/seed2" 2 0.9 0.9 0.9 0.9 0.9
printf 'seed: 0\nthreads: 1\nagent:\n  name: a\n  alpha: 1\ndataset:\n  path: /x/d.h5\n' >"$tmp/cfg/t1/a/seed0/config.yaml"
printf 'seed: 1\nthreads: 2\nagent:\n  name: a\n  alpha: 1\n  new_key: 3\ndataset:\n  path: /y/d.h5\n' >"$tmp/cfg/t1/a/seed1/config.yaml"
printf 'seed: 2\nagent:\n  name: a\n  alpha: 5\n' >"$tmp/cfg/t1/a/seed2/config.yaml"
out=$(/usr/bin/python3 "$src/scripts/aggregate" "$tmp/cfg" 2>"$tmp/err")
echo "$out"; cat "$tmp/err"
grep -q '| t1 | a | 2 | 0.20 ± 0.14 |' <<<"$out" || { echo "FAIL: seeds 0 and 1 (same config on common keys) not averaged"; exit 1; }
grep -q '| t1 | a (\[config 2\]) | 1 | 0.90 ± n/a |' <<<"$out" || { echo "FAIL: the run with another alpha not apart"; exit 1; }
grep -q "t1/a: 1 run(s) with another config (agent.alpha)" "$tmp/err" || { echo "FAIL: the differing key not named"; exit 1; }
# Different step counts in one group: refused (exit 2) unless --mixed-steps.
mk "$tmp/steps/t1/a/seed0" 0 0.1 0.1 0.1 0.1 0.1
mk "$tmp/steps/t1/a/seed1" 1 0.3 0.3 0.3 0.3 0.3 0.3
printf 'seed: 0\nrunner:\n  steps: 5000\n' >"$tmp/steps/t1/a/seed0/config.yaml"
printf 'seed: 1\nrunner:\n  steps: 6000\n' >"$tmp/steps/t1/a/seed1/config.yaml"
rc=0; /usr/bin/python3 "$src/scripts/aggregate" "$tmp/steps" >/dev/null 2>"$tmp/err" || rc=$?
[ "$rc" = 2 ] && grep -q "runs of different budgets in one group (runner.steps 5000; runner.steps 6000" "$tmp/err" ||
  { cat "$tmp/err"; echo "FAIL: mixed budgets not refused"; exit 1; }
/usr/bin/python3 "$src/scripts/aggregate" "$tmp/steps" --mixed-steps >/dev/null 2>"$tmp/err" || { echo "FAIL: --mixed-steps"; exit 1; }
echo "aggregate: ok"
