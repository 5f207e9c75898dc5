#!/usr/bin/env bash
# `otql bench update|act|env` run on tiny settings and write the documented JSON rows
# (speed figures themselves are benchmarks, not tests).
set -u
otql=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() {  # check FILE KEY...: every key appears in the JSON report
  local f=$1
  shift
  for k in "$@"; do
    grep -q "\"$k\"" "$f" || { echo "FAIL: $f has no \"$k\""; fail=1; }
  done
}
"$otql" bench update --config "$src/configs/bench/update.yaml" --out "$tmp/u" --json "$tmp/u.json" steps=2 warmup=1 \
  thread_counts=[1] "agent.flow.hidden=[16]" "agent.critic.hidden=[16]" batch=16 >/dev/null 2>&1 || { echo "FAIL: bench update"; fail=1; }
check "$tmp/u.json" machine steps_per_s ms_per_step phases coupling critic_update gflop_per_step gemm_gflops fraction_of_gemm
"$otql" bench act --config "$src/configs/bench/act.yaml" --out "$tmp/a" --json "$tmp/a.json" nfes=[1,2] samples=[1,5] \
  batches=[1,3] seconds_per_setting=0.01 min_repeats=2 "agent.flow.hidden=[16]" "agent.critic.hidden=[16]" \
  >/dev/null 2>&1 || { echo "FAIL: bench act"; fail=1; }
check "$tmp/a.json" nfe n batch latency_ms_median latency_ms_p99
rows=$(grep -o '"latency_ms_median"' "$tmp/a.json" | wc -l)
[ "$rows" -eq 8 ] || { echo "FAIL: bench act wrote $rows rows, want 2x2x2 = 8"; fail=1; }
"$otql" bench env --config "$src/configs/bench/env.yaml" --out "$tmp/e" --json "$tmp/e.json" num_envs=4 chunks=3 \
  single_steps=50 thread_counts=[1,2] "agent.flow.hidden=[16]" "agent.critic.hidden=[16]" >/dev/null 2>&1 ||
  { echo "FAIL: bench env"; fail=1; }
check "$tmp/e.json" env_steps_per_s fraction_of_inference_alone
"$otql" bench update --agent nonesuch --out "$tmp/x" >/dev/null 2>&1 && { echo "FAIL: unknown agent accepted"; fail=1; }
[ $fail = 0 ] && echo "ok: bench update, act, env reports"
exit $fail
