#!/usr/bin/env bash
# The manipulation-suite experiments of the README (issue 12), each stage one resumable sweep:
# finished runs are skipped, killed ones resumed, so the script can be run again after any stop
# (or in pieces, one stage at a time, on several machines sharing runs/ through the sweep locks).
#   scripts/manip_experiments.sh [--seeds "0 1 2"] [--jobs J] [--dry-run] STAGE...
# Stages:
#   datasets  the play datasets of cube-single/cube-double/scene/puzzle-3x3 and the demos
#   offline   six agents on cube-double/scene/puzzle-3x3 task1 (10k steps) + cube-single control
#   offline2  the same six agents on task2 of each family (the task1 configs with task=<family>-task2)
#   offline3, offline4, offline5  the same on task3, task4, task5 (puzzle-3x3 first: there the
#             agents differ most on task1-2)
#   online    open-microwave: flow_bc base on the 10 demos, then otql/fql/ewfm/qc online
#   online2   arrange-boxes, the same protocol: OTQL from its own config (N 5, the paper's
#             arrange-boxes setting), fql/ewfm/qc from the open-microwave configs with the task
#             and its demos swapped (nothing else in them is the task's)
#   nfe       training-NFE ablation: OTQL at NFE 1, 2, 3, 5, 10 on scene-task1 and open-microwave
#   candidates  the best-of-N study: finished puzzle-3x3 QC and OTQL runs re-evaluated from their
#             step-10000 checkpoints at N 1-16 (NFE 10) and N 5 (NFE 2), the same 50 episodes
#   targetn   the TD target's best-of-N: OTQL on puzzle-3x3-task2 with agent.num_samples 5 and 32,
#             then both arms re-evaluated at N 1-16 (NFE 2) and N 5 (NFE 10); on scene-task1 the
#             target's N alone (agent.target_samples=32, inference at the config's N 5)
#   reward    the reward ablation: OTQL and FQL on puzzle-3x3-task1 and scene-task1 with the suite's
#             per-subtask reward (runner.sparse_reward=false) against the table's sparse one (qc/qam's --sparse)
#   report    archive under docs/results, then aggregate, family tables and learning curves from
#             the archive (this session's runs and every earlier session's archived ones)
#   all       every stage above in this order but offline3-5 (named alone: 54 runs each, ~9 h of one core)
# Equal gradient steps, data, networks and batch per table (configs/manip/). Runs archived in
# docs/results by an earlier session count as finished (scripts/sweep.sh --archive). Exit
# status: that of the first failing sweep (1 a run failed, 2 bad arguments or a missing dataset).
set -euo pipefail
cd "$(dirname "$0")/.."
OTQL=${OTQL:-build/otql}
seeds="0 1 2" jobs=1 dry=()
usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }  # the header comment
stages=()
while [ $# -gt 0 ]; do
  case $1 in
    --seeds) seeds=${2:?--seeds needs values}; shift 2 ;;
    --jobs) jobs=${2:?--jobs needs a number}; shift 2 ;;
    --dry-run) dry=(--dry-run); shift ;;
    -h|--help) usage; exit 0 ;;
    datasets|offline|offline[2-5]|online|online2|nfe|candidates|targetn|reward|report|all) stages+=("$1"); shift ;;
    *) echo "manip_experiments.sh: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
[ ${#stages[@]} -gt 0 ] || { usage >&2; exit 2; }
[[ $jobs =~ ^[1-9][0-9]*$ ]] || { echo "manip_experiments.sh: --jobs must be a positive integer" >&2; exit 2; }
for s in $seeds; do [[ $s =~ ^[0-9]+$ ]] || { echo "manip_experiments.sh: --seeds: '$s' is not a seed" >&2; exit 2; }; done
[[ " ${stages[*]} " == *" all "* ]] && stages=(datasets offline online nfe offline2 candidates targetn reward online2 report)

sweep() { scripts/sweep.sh --jobs "$jobs" --threads 1 --seeds "$seeds" "${dry[@]}" "$@"; }
online_base="agent.base_checkpoint=runs/manip-online/{task}/flow_bc/seed{seed}/checkpoints/step_3000.pt"

for stage in "${stages[@]}"; do
  echo "== $stage"
  case $stage in
    datasets)
      for f in cube-single cube-double scene puzzle-3x3; do
        [ -f "datasets/$f-play.h5" ] || { [ ${#dry[@]} -gt 0 ] && echo "would collect datasets/$f-play.h5"; } ||
          "$OTQL" collect --config "configs/manip/collect_${f}_play.yaml"
      done
      for f in open-microwave arrange-boxes; do
        [ -f "datasets/$f-demos.h5" ] || { [ ${#dry[@]} -gt 0 ] && echo "would collect datasets/$f-demos.h5"; } ||
          "$OTQL" collect --config "configs/manip/collect_${f}_demos.yaml"
      done ;;
    offline)
      # QC last in each family: N 32 x NFE 10 candidates per target make it 3-4x slower.
      sweep --name manip-offline --agents "otql fql ewfm flow_bc dsrl qc" \
        --tasks "scene-task1 puzzle-3x3-task1 cube-double-task1" --configs 'configs/manip/{task}_{agent}.yaml'
      sweep --name manip-offline --agents "flow_bc otql" --tasks cube-single-task1 \
        --configs 'configs/manip/{task}_{agent}.yaml' ;;
    offline2)
      for fam in scene puzzle-3x3 cube-double; do
        sweep --name manip-offline --agents "otql fql ewfm flow_bc dsrl qc" --tasks "$fam-task2" \
          --configs "configs/manip/$fam-task1_{agent}.yaml"
      done ;;
    offline[3-5])
      for fam in puzzle-3x3 scene cube-double; do
        sweep --name manip-offline --agents "otql fql ewfm flow_bc dsrl qc" --tasks "$fam-task${stage#offline}" \
          --configs "configs/manip/$fam-task1_{agent}.yaml"
      done ;;
    online)
      # --no-archive: the online runs start from this base's checkpoint, which the archive does not keep.
      sweep --name manip-online --agents flow_bc --tasks open-microwave --configs 'configs/manip/{task}_{agent}.yaml' --no-archive
      sweep --name manip-online --agents "otql fql ewfm qc" --tasks open-microwave \
        --configs 'configs/manip/{task}_{agent}_online.yaml' --set "$online_base"
      sweep --name manip-online --agents otql --tasks open-microwave --vary agent.coupling.alpha=3 \
        --configs 'configs/manip/{task}_{agent}_online.yaml' --set "$online_base" ;;
    online2)
      sweep --name manip-online --agents flow_bc --tasks arrange-boxes --configs 'configs/manip/{task}_{agent}.yaml' --no-archive
      sweep --name manip-online --agents otql --tasks arrange-boxes \
        --configs 'configs/manip/{task}_{agent}_online.yaml' --set "$online_base"
      sweep --name manip-online --agents "fql ewfm qc" --tasks arrange-boxes \
        --configs 'configs/manip/open-microwave_{agent}_online.yaml' --set "$online_base dataset.path=datasets/{task}-demos.h5" ;;
    nfe)
      sweep --name manip-nfe --agents otql --tasks scene-task1 --vary agent.flow.nfe=1,2,3,5,10 \
        --configs 'configs/manip/{task}_{agent}.yaml'
      # --no-archive: the online runs start from this base's checkpoint, which the archive does not keep.
      sweep --name manip-online --agents flow_bc --tasks open-microwave --configs 'configs/manip/{task}_{agent}.yaml' --no-archive
      sweep --name manip-nfe --agents otql --tasks open-microwave --vary agent.flow.nfe=1,2,3,5,10 \
        --configs 'configs/manip/{task}_{agent}_online.yaml' --set "$online_base agent.coupling.alpha=3" ;;
    candidates)
      runs=()
      for r in runs/manip-offline/puzzle-3x3-task*/{qc,otql}/seed*; do
        [ -f "$r/summary.json" ] && [ -f "$r/checkpoints/step_10000.pt" ] && runs+=("$r")
      done
      [ ${#runs[@]} -gt 0 ] || { echo "candidates: no finished puzzle-3x3 qc/otql run with step_10000.pt"; continue; }
      [ ${#dry[@]} -gt 0 ] && { printf 'would re-evaluate %s\n' "${runs[@]}"; continue; }
      mkdir -p runs/manip-candidates
      for nk in "10:1 2 5 10 16" "2:5"; do
        OTQL=$OTQL scripts/nfe_eval.sh --out "runs/manip-candidates/nfe${nk%%:*}.csv" --nfes "${nk%%:*}" \
          --num-samples "${nk#*:}" --checkpoint step_10000.pt "${runs[@]}"
      done ;;
    targetn)
      sweep --name manip-target-n --agents otql --tasks puzzle-3x3-task2 --vary agent.num_samples=5,32 \
        --configs 'configs/manip/puzzle-3x3-task1_{agent}.yaml'
      sweep --name manip-target-n --agents otql --tasks scene-task1 --vary agent.target_samples=32 \
        --configs 'configs/manip/{task}_{agent}.yaml'
      [ ${#dry[@]} -gt 0 ] && continue
      mkdir -p runs/manip-candidates
      for arm in 5 32; do
        runs=()
        for s in $seeds; do
          r=runs/manip-target-n/puzzle-3x3-task2/otql/agent.num_samples=$arm/seed$s
          [ -f "$r/checkpoints/step_10000.pt" ] && runs+=("$r")
        done
        [ ${#runs[@]} -gt 0 ] || continue
        OTQL=$OTQL scripts/nfe_eval.sh --out "runs/manip-candidates/target-n$arm.csv" --nfes 2 \
          --num-samples "1 2 5 10 16" --checkpoint step_10000.pt "${runs[@]}"
        OTQL=$OTQL scripts/nfe_eval.sh --out "runs/manip-candidates/target-n$arm-nfe10.csv" --nfes 10 \
          --num-samples 5 --checkpoint step_10000.pt "${runs[@]}"
      done ;;
    reward)
      sweep --name manip-reward --agents "otql fql" --tasks "puzzle-3x3-task1 scene-task1" --vary runner.sparse_reward=false \
        --configs 'configs/manip/{task}_{agent}.yaml' ;;
    report)
      archived="manip-offline manip-online manip-nfe manip-target-n manip-reward"  # one list: the message cannot go stale
      [ ${#dry[@]} -gt 0 ] && { echo "would archive runs/{${archived// /,}}, then aggregate and plot docs/results/…"; continue; }
      for name in $archived; do
        # exit 1 = nothing finished to archive (only unfinished runs there): not an error here
        if [ -d "runs/$name" ]; then scripts/archive_results "runs/$name" --dest docs/results || [ $? = 1 ]; fi
        [ -d "docs/results/$name" ] || { echo "$name: not run yet"; continue; }
        mkdir -p "runs/$name"
        scripts/aggregate "docs/results/$name" --csv "runs/$name/aggregate.csv" --md "runs/$name/aggregate.md"
        x=(); [ "$name" = manip-online ] && x=(--x env_steps)  # online curves against environment steps
        scripts/plot.py "docs/results/$name" --out "docs/plots/$name" "${x[@]}"
      done
      if [ -d runs/manip-candidates ]; then  # the tables only: the cells stay in runs/
        mkdir -p docs/results/manip-candidates && cp runs/manip-candidates/*.csv docs/results/manip-candidates/
      fi
      if [ -f runs/manip-offline/aggregate.csv ]; then
        scripts/family_table.py runs/manip-offline/aggregate.csv --paper docs/paper-offline.csv
      fi ;;
  esac
done
