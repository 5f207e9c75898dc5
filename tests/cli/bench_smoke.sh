#!/usr/bin/env bash
# `otql bench update|act|env` run on tiny settings and write the documented JSON rows
# (speed figures themselves are benchmarks, not tests); the PyTorch peers of act and update
# (scripts/peers/) run on tiny settings too, and their rows must carry the peer fields and
# pass the agreement checks (skipped, with a message, where python3-torch is missing).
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
  peers.enabled=false thread_counts=[1] "agent.flow.hidden=[16]" "agent.critic.hidden=[16]" batch=16 >/dev/null 2>&1 || { echo "FAIL: bench update"; fail=1; }
check "$tmp/u.json" machine steps_per_s ms_per_step phases coupling critic_update gflop_per_step gemm_gflops fraction_of_gemm fast_gemm_gflops fraction_of_best_gemm
"$otql" bench act --config "$src/configs/bench/act.yaml" --out "$tmp/a" --json "$tmp/a.json" nfes=[1,2] samples=[1,5] \
  batches=[1,3] thread_counts=[1] seconds_per_setting=0.01 min_repeats=2 peers.enabled=false "agent.flow.hidden=[16]" "agent.critic.hidden=[16]" \
  >/dev/null 2>&1 || { echo "FAIL: bench act"; fail=1; }
check "$tmp/a.json" nfe n batch latency_ms_median latency_ms_p99 calls threads
rows=$(grep -o '"latency_ms_median"' "$tmp/a.json" | wc -l)
[ "$rows" -eq 8 ] || { echo "FAIL: bench act wrote $rows rows, want 2x2x2 = 8"; fail=1; }
"$otql" bench env --config "$src/configs/bench/env.yaml" --out "$tmp/e" --json "$tmp/e.json" num_envs=4 chunks=3 \
  single_steps=50 thread_counts=[1,2] "agent.flow.hidden=[16]" "agent.critic.hidden=[16]" >/dev/null 2>&1 ||
  { echo "FAIL: bench env"; fail=1; }
check "$tmp/e.json" env_steps_per_s fraction_of_inference_alone contact_free_shortcut shortcut_fraction
# The switch: without the shortcut no step skips mj_step.
"$otql" bench env --config "$src/configs/bench/env.yaml" --out "$tmp/e2" --json "$tmp/e2.json" num_envs=2 chunks=2 \
  single_steps=50 thread_counts=[1] contact_free_shortcut=false "agent.flow.hidden=[16]" "agent.critic.hidden=[16]" \
  >/dev/null 2>&1 || { echo "FAIL: bench env contact_free_shortcut=false"; fail=1; }
/usr/bin/python3 - "$tmp/e.json" "$tmp/e2.json" <<'P' || fail=1
import json, sys
on, off = (json.load(open(f))["rows"][0] for f in sys.argv[1:])
if not (on["contact_free_shortcut"] and on["shortcut_fraction"] > 0):
    sys.exit(f"FAIL: bench env with the shortcut: {on}")
if off["contact_free_shortcut"] or off["shortcut_fraction"] != 0:
    sys.exit(f"FAIL: bench env contact_free_shortcut=false still skips steps: {off}")
P
"$otql" bench update --agent nonesuch --out "$tmp/x" >/dev/null 2>&1 && { echo "FAIL: unknown agent accepted"; fail=1; }

# The PyTorch peers: the same networks, inputs and random draws in PyTorch, same thread count.
# An interpreter without torch is refused before any work (exit 2, naming the way out).
out=$("$otql" bench act --config "$src/configs/bench/act.yaml" --out "$tmp/np" peers.python=/nonexistent/python3 2>&1)
[ $? = 2 ] && [[ $out == *"peers.enabled=false"* ]] && [ ! -e "$tmp/np" ] ||
  { echo "FAIL: bench act with a python that cannot import torch: $out"; fail=1; }
peer_check() {  # peer_check JSON KIND: every row has valid peers of the expected kinds
  /usr/bin/python3 - "$1" "$2" <<'P'
import json, sys
path, kind = sys.argv[1:]
report = json.load(open(path))
want = {"act": {"torch_eager", "torchscript_frozen"}, "update": {"torch_eager"}}[kind]
time_key = {"act": "latency_ms_median", "update": "ms_per_step"}[kind]
bad = []
for r in report["rows"]:
    peers = r.get("peers") or []
    if {p["impl"] for p in peers} != want:
        bad.append(f"row {r}: peers {[p.get('impl') for p in peers]}, want {sorted(want)}")
    for p in peers:
        for k in ("threads", "valid", "checks", "speedup", time_key, "calls" if kind == "act" else "steps"):
            if k not in p:
                bad.append(f"{p['impl']}: no '{k}'")
        if p.get("threads") != r["threads"]:
            bad.append(f"{p['impl']}: {p.get('threads')} threads, otql {r['threads']}")
        if not p.get("valid") or not p.get("checks") or not all(c["ok"] for c in p["checks"]):
            bad.append(f"{p['impl']}: agreement check failed: {[c for c in p.get('checks', []) if not c['ok']]}")
if "peer_machine" not in report.get("settings", {}):
    bad.append("settings: no peer_machine")
if bad:
    sys.exit("FAIL: " + path + ":\n  " + "\n  ".join(bad))
P
}
if /usr/bin/python3 -c 'import torch' 2>/dev/null; then
  "$otql" bench act --config "$src/configs/bench/act.yaml" --out "$tmp/pa" --json "$tmp/pa.json" nfes=[2] samples=[1,5] \
    batches=[1,3] thread_counts=[1,2] seconds_per_setting=0.01 min_repeats=3 "agent.flow.hidden=[16,16]" \
    "agent.critic.hidden=[16,16]" >"$tmp/pa.log" 2>&1 || { cat "$tmp/pa.log"; echo "FAIL: bench act with peers"; fail=1; }
  peer_check "$tmp/pa.json" act || fail=1
  # otql at 1 and 2 threads (2: the C++ update splits the batch into row blocks), qc at 1.
  for run in 'otql:[1,2]' 'qc:[1]'; do
    agent=${run%%:*}
    "$otql" bench update --agent $agent --config "$src/configs/bench/update.yaml" --out "$tmp/pu-$agent" \
      --json "$tmp/pu-$agent.json" steps=2 warmup=1 "thread_counts=${run#*:}" batch=32 agent.num_samples=3 \
      "agent.flow.hidden=[16,16]" "agent.critic.hidden=[16,16]" >"$tmp/pu.log" 2>&1 ||
      { cat "$tmp/pu.log"; echo "FAIL: bench update --agent $agent with peers"; fail=1; }
    peer_check "$tmp/pu-$agent.json" update || fail=1
  done
  [ $fail = 0 ] && echo "ok: PyTorch peers of bench act and update (otql, qc) agree with otql"
else
  echo "skip: /usr/bin/python3 cannot import torch (Debian: python3-torch): the PyTorch peer checks did not run"
fi
# The other two subcommands with --json: bench sinkhorn (without POT: the POT side needs its own
# Python) and toy moons, both on tiny settings.
"$otql" bench sinkhorn --config "$src/configs/bench/sinkhorn.yaml" --out "$tmp/s" --json "$tmp/s.json" sizes=[8] dims=[2] \
  eps=[0.1] batches=[1,2] thread_counts=[1] repeats=1 pot=false >"$tmp/s.log" 2>&1 || { cat "$tmp/s.log"; echo "FAIL: bench sinkhorn"; fail=1; }
check "$tmp/s.json" machine rows n batch iters marginal_err
"$otql" toy moons --out "$tmp/m" --json "$tmp/m.json" train.steps=2 train.batch=16 train.log_every=1 eval.conditions=1 \
  eval.samples=10 eval.ref_samples=100 eval.projections=4 "eval.nfe=[1]" >"$tmp/m.log" 2>&1 ||
  { cat "$tmp/m.log"; echo "FAIL: toy moons"; fail=1; }
check "$tmp/m.json" machine rows
[ $fail = 0 ] && echo "ok: bench update, act, env, sinkhorn and toy moons reports"
exit $fail
