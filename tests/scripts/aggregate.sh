#!/usr/bin/env bash
# scripts/aggregate: the headline is the mean of each run's last 3 evaluations, then mean ± std
# over seeds with the seed count; unfinished runs are counted, not averaged.
set -euo pipefail
src=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
mk() {  # mk DIR SEED final best successes...
  local d=$tmp/sweep/$1 seed=$2; shift 2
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
mkdir -p "$tmp/sweep/collect-x"; : >"$tmp/sweep/collect-x/config.yaml"   # not a training run: skipped
echo '{"generation_s": 1.0}' >"$tmp/sweep/collect-x/summary.json"
mkdir -p "$tmp/sweep/t1/a/seed2/checkpoints"; : >"$tmp/sweep/t1/a/seed2/config.yaml"   # unfinished
out=$(/usr/bin/python3 "$src/scripts/aggregate" "$tmp/sweep" --csv "$tmp/out.csv")
echo "$out"
# mean 0.45, sample std of (0.3, 0.6) = 0.2121
grep -q '| t1 | a | 2 (+1 unfinished) | 0.45 ± 0.21 | 0.70 ± 0.14 | 0.85 ± 0.07 |' <<<"$out" || { echo "FAIL: table row"; exit 1; }
/usr/bin/python3 - "$tmp/out.csv" <<'P'
import csv, sys
r = next(csv.DictReader(open(sys.argv[1])))
assert r["seeds"] == "2" and abs(float(r["last3_success"]) - 0.45) < 1e-9, r
assert abs(float(r["last3_std"]) - 0.212132) < 1e-5 and r["unfinished"] == "1", r
P
echo "aggregate: ok"
