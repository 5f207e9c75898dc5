#!/usr/bin/env bash
# Load on loopback (BENCHMARKS.md "otql serve"): OTQL's act setting (4x512 flow, 2x(4x512) critic,
# NFE 3, N 5, H 5) on pointmaze-medium-task1, served by `otql serve` and driven by `otql bench
# serve` with 1, 4 and 16 concurrent clients (one connection each) x REQUESTS requests, once per
# backend (torchscript: the `otql export` file; agent: the run itself, fused forward), one after
# the other in the same run; then the same setting in process (`otql bench act`, batch 1, 1
# thread) for comparison. Writes OUT_DIR/bench_serve_<backend>.json.
# Usage: scripts/bench_serve.sh OTQL_BINARY OUT_DIR [REQUESTS=1000] [WINDOW_MS=2] [BACKENDS="torchscript agent"]
set -euo pipefail
otql=$1
out=$2
requests=${3:-1000}
window=${4:-2}
backends=${5:-torchscript agent}
mkdir -p "$out"
tmp=$(mktemp -d)
trap '[ -n "${server:-}" ] && kill -TERM "$server" 2>/dev/null; rm -rf "$tmp"' EXIT
"$otql" collect task=pointmaze-medium-task1 episodes=2 episode_steps=100 path="$tmp/data.h5" --out "$tmp/c" >/dev/null 2>&1
"$otql" train task=pointmaze-medium-task1 dataset.path="$tmp/data.h5" agent.name=otql runner.steps=2 runner.batch=16 \
  runner.horizon=5 runner.eval_every=1000 runner.eval_episodes=1 runner.checkpoint_every=2 agent.num_samples=5 \
  agent.flow.nfe=3 "agent.flow.hidden=[512,512,512,512]" "agent.critic.hidden=[512,512,512,512]" agent.critic.num_critics=2 \
  --out "$tmp/run" >/dev/null 2>&1
"$otql" export --run "$tmp/run" --out "$out/policy.pt" --overwrite
for backend in $backends; do
  what=(--policy "$out/policy.pt")
  [ "$backend" = agent ] && what=(--run "$tmp/run" serve.backend=agent)
  rm -f "$tmp/port"
  "$otql" serve "${what[@]}" --listen 127.0.0.1:0 --port-file "$tmp/port" threads=1 \
    serve.batch_window_ms="$window" serve.request_log="$out/requests_$backend.csv" >"$out/serve_$backend.log" 2>&1 &
  server=$!
  for _ in $(seq 1 600); do [ -s "$tmp/port" ] && break; sleep 0.1; done
  echo "backend $backend:"
  "$otql" bench serve --server "127.0.0.1:$(cat "$tmp/port")" --clients 1 4 16 --requests "$requests" \
    --json "$out/bench_serve_$backend.json"
  kill -TERM "$server"; wait "$server" || true
  server=
  tail -2 "$out/serve_$backend.log"
done
"$otql" bench act --config configs/bench/act.yaml "nfes=[3]" "samples=[5]" "batches=[1]" "thread_counts=[1]" \
  peers.enabled=false obs_dim=4 --json "$out/bench_act.json" 2>&1 | tail -4
"$otql" bench act --config configs/bench/act.yaml "nfes=[3]" "samples=[5]" "batches=[1]" "thread_counts=[1]" \
  peers.enabled=false obs_dim=4 agent.fast_inference=false --json "$out/bench_act_libtorch.json" 2>&1 | tail -4
