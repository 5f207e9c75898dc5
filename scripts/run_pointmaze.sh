#!/usr/bin/env bash
# Point-maze results: collect the navigate datasets if missing, then train every
# (maze, agent, seed) with J parallel jobs, one thread each (2 cores → J = 2). A run whose
# summary.json exists is skipped. Usage: scripts/run_pointmaze.sh [J] [seeds...]
set -euo pipefail
cd "$(dirname "$0")/.."
J=${1:-2}
shift || true
SEEDS=${*:-0 1 2}
for maze in medium large; do
  [ -f "datasets/pointmaze-$maze-navigate.h5" ] ||
    build/otql collect --config "configs/pointmaze/collect_$maze.yaml" --out "runs/collect-$maze" --overwrite
done
jobs=()
for agent in otql flow_bc; do
  for maze in medium large; do
    for s in $SEEDS; do jobs+=("$maze $agent $s"); done
  done
done
printf '%s\n' "${jobs[@]}" | xargs -P "$J" -L 1 bash -c '
  maze=$0 agent=$1 seed=$2 out=runs/$maze-$agent-s$seed
  if [ -f "$out/summary.json" ]; then echo "skip $out"; exit 0; fi
  build/otql train --config "configs/pointmaze/${maze}_${agent}.yaml" --out "$out" --overwrite \
    seed="$seed" threads=1 > "$out.log" 2>&1 && echo "done $out" || echo "FAILED $out (see $out.log)"'
