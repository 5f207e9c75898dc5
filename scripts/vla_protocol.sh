#!/usr/bin/env bash
# The VLA post-training protocol of issue 16, one command per stage (configs/vla/*.yaml):
#   data      pixel datasets: pretraining demos/play of several tasks + 10 open-microwave demos
#   pretrain  otql pretrain: the vision-language backbone (frozen from here on)
#   sft       the action head alone on the 10 demos (NFE 10), 50 evaluation episodes
#   rounds    30 episodes of the SFT policy, sparse reward, written as a dataset
#   otql      OTQL on the 10 demos + 30 rollouts (NFE 3), 50 evaluation episodes
#   table     ROOT/results.md and ROOT/results.csv from the runs' summary.json
# Usage: scripts/vla_protocol.sh [--otql BIN] [--root DIR] [--seed N] [--tiny] [--sft-steps N] [--otql-steps N]
#        [--eval-every N] STAGE... | all
# --eval-every: evaluate (50 episodes) every N steps of SFT and OTQL for learning curves (default: at the end only).
# --tiny: 16x16 frames, a few steps and episodes per stage (the end-to-end test, ~1-2 min).
set -euo pipefail
otql=build/otql
root=runs/vla
seed=0
tiny=0
sft_steps=2000
otql_steps=2000
eval_every=0
stages=()
while (($#)); do
  case $1 in
    --otql) otql=$2; shift 2 ;;
    --root) root=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --tiny) tiny=1; shift ;;
    --sft-steps) sft_steps=$2; shift 2 ;;
    --otql-steps) otql_steps=$2; shift 2 ;;
    --eval-every) eval_every=$2; shift 2 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    all) stages+=(data pretrain sft rounds otql table); shift ;;
    data|pretrain|sft|rounds|otql|table) stages+=("$1"); shift ;;
    *) echo "vla_protocol.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
((${#stages[@]})) || { echo "vla_protocol.sh: no stage given (see --help)" >&2; exit 2; }
here=$(cd "$(dirname "$0")/.." && pwd)
cfg=$here/configs/vla
mkdir -p "$root"
data=$root/data
[[ $tiny == 1 ]] || data=datasets
size=32
[[ $tiny == 1 ]] && size=16
px="obs_mode=pixels image_size=$size cameras=[front] threads=1"
backbone=$root/backbone.pt
demos=$data/vla-open-microwave-demos10.h5
rollouts=$root/vla-open-microwave-rollouts30-seed$seed.h5
# task:mode:episodes:seed:file (the files configs/vla/pretrain.yaml lists; the measured run used these)
pre_sets=(arrange-boxes:demos:40:1:vla-arrange-boxes-demos cube-single-task1:demos:15:1:vla-cube-single-task1-demos
  cube-single-task2:demos:15:2:vla-cube-single-task2-demos cube-single-task3:demos:15:3:vla-cube-single-task3-demos
  scene-task1:demos:8:1:vla-scene-task1-demos scene-task2:demos:8:2:vla-scene-task2-demos
  cube-single-task1:play:4:9:vla-cube-single-play)
if [[ $tiny == 1 ]]; then
  pre_sets=(arrange-boxes:demos:2:1:vla-arrange-boxes-demos cube-single-task1:demos:2:1:vla-cube-single-task1-demos)
  s_pre="steps=6 batch=8 log_every=2 patch=8 d_model=64 heads=2 layers=1 head.d_model=16 head.heads=2 head.layers=2"
  s_head="agent.flow.head.d_model=16 agent.flow.head.heads=2 agent.flow.head.layers=2 agent.flow.head.token_dim=32"
  s_sft="runner.steps=4 runner.batch=8 runner.log_every=2 runner.eval_every=4 runner.checkpoint_every=4 runner.eval_episodes=2"
  s_rounds="runner.batch=8 runner.rounds.episodes_per_round=2 runner.rounds.total_episodes=2"
  s_otql="runner.steps=4 runner.batch=8 runner.log_every=2 runner.eval_every=4 runner.checkpoint_every=4 runner.eval_episodes=2 agent.critic.hidden=[32]"
  sft_steps=4
else
  s_pre="" s_head="" s_rounds=""
  ev_sft=$sft_steps ev_otql=$otql_steps
  ((eval_every > 0)) && ev_sft=$eval_every ev_otql=$eval_every
  s_sft="runner.steps=$sft_steps runner.eval_every=$ev_sft runner.checkpoint_every=$sft_steps"
  s_otql="runner.steps=$otql_steps runner.eval_every=$ev_otql runner.checkpoint_every=$otql_steps"
fi
pre_files=()
for s in "${pre_sets[@]}"; do
  IFS=: read -r task mode eps dseed name <<<"$s"
  pre_files+=("$data/$name.h5")
done
join() { local IFS=,; echo "$*"; }

for stage in "${stages[@]}"; do
  case $stage in
    data)
      mkdir -p "$data"
      for s in "${pre_sets[@]}"; do
        IFS=: read -r task mode eps dseed name <<<"$s"
        extra=""
        [[ $mode == play ]] && extra="episode_steps=200"
        # shellcheck disable=SC2086
        "$otql" collect task="$task" mode="$mode" episodes="$eps" $extra $px seed="$dseed" path="$data/$name.h5" \
          --out "$root/collect-$name" --overwrite
      done
      "$otql" collect task=open-microwave mode=demos episodes=10 $px seed=0 path="$demos" \
        --out "$root/collect-open-microwave" --overwrite
      ;;
    pretrain)
      # shellcheck disable=SC2086
      "$otql" pretrain --config "$cfg/pretrain.yaml" $px datasets="[$(join "${pre_files[@]}")]" output="$backbone" \
        seed="$seed" $s_pre --out "$root/pretrain" --overwrite
      ;;
    sft)
      # shellcheck disable=SC2086
      "$otql" train --config "$cfg/sft.yaml" $px dataset.path="$demos" vla.backbone="$backbone" seed="$seed" $s_head \
        $s_sft --out "$root/sft-seed$seed" --overwrite
      ;;
    rounds)
      # shellcheck disable=SC2086
      "$otql" train --config "$cfg/collect_rounds.yaml" $px dataset.path="$demos" vla.backbone="$backbone" seed="$seed" \
        agent.base_checkpoint="$root/sft-seed$seed/checkpoints/step_$sft_steps.pt" \
        runner.rounds.save_rollouts="$rollouts" $s_head $s_rounds --out "$root/rounds-seed$seed" --overwrite
      ;;
    otql)
      # shellcheck disable=SC2086
      "$otql" train --config "$cfg/otql.yaml" $px dataset.path="$demos" dataset.extra_paths="[$rollouts]" \
        vla.backbone="$backbone" seed="$seed" agent.base_checkpoint="$root/sft-seed$seed/checkpoints/step_$sft_steps.pt" \
        $s_head $s_otql --out "$root/otql-seed$seed" --overwrite
      ;;
    table)
      /usr/bin/python3 - "$root" <<'PY'
import csv, glob, json, os, sys
root = sys.argv[1]
rows = []
for sft in sorted(glob.glob(os.path.join(root, "sft-seed*", "summary.json"))):
    seed = sft.split("sft-seed")[1].split("/")[0]
    def load(stage):
        p = os.path.join(root, f"{stage}-seed{seed}", "summary.json")
        return json.load(open(p)) if os.path.exists(p) else None
    s, r, o = load("sft"), load("rounds"), load("otql")
    def ev(j, k):
        return j["final"].get(k) if j and j.get("final") else None
    rows.append({
        "seed": seed,
        "sft_success": ev(s, "success_rate"), "sft_eval_episodes": None,
        "sft_ms_per_chunk": ev(s, "ms_per_chunk"), "sft_nfe": ev(s, "nfe_per_action"),
        "rollout_successes": r.get("train_successes") if r else None,
        "rollouts": r["episodes"] if r else None,
        "otql_success": ev(o, "success_rate"), "otql_ms_per_chunk": ev(o, "ms_per_chunk"),
        "otql_nfe": ev(o, "nfe_per_action"),
    })
keys = ["seed", "sft_success", "sft_ms_per_chunk", "sft_nfe", "rollout_successes", "rollouts", "otql_success",
        "otql_ms_per_chunk", "otql_nfe"]
with open(os.path.join(root, "results.csv"), "w", newline="") as f:
    w = csv.DictWriter(f, keys, extrasaction="ignore")
    w.writeheader()
    for row in rows: w.writerow(row)
fmt = lambda v, p=2: "-" if v is None else (f"{v:.{p}f}" if isinstance(v, float) else str(v))
with open(os.path.join(root, "results.md"), "w") as f:
    f.write("| seed | SFT success (NFE 10) | SFT ms/chunk | SFT rollouts: successes | SFT+OTQL success (NFE 3) | OTQL ms/chunk |\n")
    f.write("|---|---:|---:|---:|---:|---:|\n")
    for x in rows:
        f.write(f"| {x['seed']} | {fmt(x['sft_success'])} | {fmt(x['sft_ms_per_chunk'], 1)} | "
                f"{fmt(x['rollout_successes'])}/{fmt(x['rollouts'])} | {fmt(x['otql_success'])} | {fmt(x['otql_ms_per_chunk'], 1)} |\n")
    f.write("| paper (SmolVLA, real robot) | 14/30, 9/30 | | | 24/30, 22/30 (38% -> 76%) | |\n")
print(open(os.path.join(root, "results.md")).read())
PY
      ;;
  esac
done
