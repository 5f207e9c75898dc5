#!/usr/bin/env bash
# scripts/manip_experiments.sh (issue 12's driver) in a scratch copy of scripts/ and configs/:
# --help and bad arguments, a missing dataset stops a stage (exit 2, naming the file and the
# collect command), the offline2 stage's runs (task2 of each family through the task1 configs),
# an archived run (docs/results) counted as finished, and the online base run even when archived
# (its checkpoint is not archived); report aggregates and plots the online archive. Dry runs
# and the report stage only: nothing is trained.
#   bash tests/scripts/manip_experiments.sh SOURCE_DIR
set -uo pipefail
src=$(cd "$1" && pwd)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/repo/scripts" && cp "$src/scripts/manip_experiments.sh" "$src/scripts/sweep.sh" "$tmp/repo/scripts/"
cp -r "$src/configs" "$tmp/repo/configs"
me=$tmp/repo/scripts/manip_experiments.sh
fail=0
. "$src/tests/cli/expect.sh"
export OTQL=otql-not-run  # a dry run never starts it

expect 0 "offline2  the same six agents on task2" -- "$me" --help
expect 0 "all       every stage above in this order but offline3-5" -- "$me" --help   # the whole header, not a fixed line range
expect 2 "unknown argument '--bogus'" -- "$me" --bogus
expect 2 "--jobs must be a positive integer" -- "$me" --jobs 0 offline
expect 2 "'x' is not a seed" -- "$me" --seeds "0 x" offline
# No datasets in the scratch copy: the first sweep stops before any run.
expect 2 "/datasets/scene-play.h5 (from configs/manip/scene-task1_" -- "$me" --dry-run offline2
expect 2 "collect --config configs/manip/collect_scene_play.yaml" -- "$me" --dry-run offline2

mkdir -p "$tmp/repo/datasets"
for f in scene puzzle-3x3 cube-double; do : >"$tmp/repo/datasets/$f-play.h5"; done
out=$("$me" --seeds "0 1" --dry-run offline2 2>&1); rc=$?
[ $rc = 0 ] || { echo "FAIL: offline2 dry run exit $rc"; echo "$out" | tail -5; fail=1; }
for want in "runs/manip-offline/scene-task2/qc/seed1 configs/manip/scene-task1_qc.yaml 1 task=scene-task2 seed=1" \
            "runs/manip-offline/puzzle-3x3-task2/otql/seed0 configs/manip/puzzle-3x3-task1_otql.yaml 1 task=puzzle-3x3-task2" \
            "runs/manip-offline/cube-double-task2/dsrl/seed1 configs/manip/cube-double-task1_dsrl.yaml"; do
  grep -qF -- "$want" <<<"$out" || { echo "FAIL: offline2 lacks '$want'"; fail=1; }
done
[ "$(grep -c '^runs/manip-offline/' <<<"$out")" = 36 ] || { echo "FAIL: offline2: 36 runs expected"; fail=1; }

# offline3..5: task K of each family through the task1 configs, puzzle-3x3 first.
out=$("$me" --seeds "0" --dry-run offline4 2>&1); rc=$?
[ $rc = 0 ] || { echo "FAIL: offline4 dry run exit $rc"; echo "$out" | tail -5; fail=1; }
grep -qF "runs/manip-offline/cube-double-task4/qc/seed0 configs/manip/cube-double-task1_qc.yaml 1 task=cube-double-task4 seed=0" <<<"$out" ||
  { echo "FAIL: offline4 lacks cube-double-task4's QC"; echo "$out" | head; fail=1; }
[ "$(grep -m1 '^runs/manip-offline/' <<<"$out")" = "runs/manip-offline/puzzle-3x3-task4/otql/seed0 configs/manip/puzzle-3x3-task1_otql.yaml 1 task=puzzle-3x3-task4 seed=0" ] ||
  { echo "FAIL: offline4 does not start with puzzle-3x3's OTQL"; echo "$out" | head; fail=1; }
[ "$(grep -c '^runs/manip-offline/' <<<"$out")" = 18 ] || { echo "FAIL: offline4: 18 runs expected"; fail=1; }
expect 2 "unknown argument 'offline6'" -- "$me" --dry-run offline6

# A run an earlier session archived is not run again.
mkdir -p "$tmp/repo/docs/results/manip-offline/scene-task2/otql/seed0"
echo '{}' >"$tmp/repo/docs/results/manip-offline/scene-task2/otql/seed0/summary.json"
expect 0 "archived  runs/manip-offline/scene-task2/otql/seed0 (docs/results/manip-offline/scene-task2/otql/seed0)" -- \
  "$me" --seeds "0 1" --dry-run offline2
out=$("$me" --seeds "0 1" --dry-run offline2 2>&1)
! grep -q '^runs/manip-offline/scene-task2/otql/seed0 ' <<<"$out" || { echo "FAIL: an archived run is listed"; fail=1; }
# reward: OTQL and FQL on puzzle-3x3-task1 and scene-task1 with the per-subtask reward, the sparse-reward configs otherwise.
out=$("$me" --seeds "0" --dry-run reward 2>&1); rc=$?
[ $rc = 0 ] || { echo "FAIL: reward dry run exit $rc"; echo "$out" | tail -5; fail=1; }
grep -qF "runs/manip-reward/puzzle-3x3-task1/otql/runner.sparse_reward=false/seed0 configs/manip/puzzle-3x3-task1_otql.yaml 1 task=puzzle-3x3-task1 seed=0 runner.sparse_reward=false" <<<"$out" ||
  { echo "FAIL: reward stage lacks the dense-reward run"; echo "$out" | head; fail=1; }
grep -qF "runs/manip-reward/puzzle-3x3-task1/fql/runner.sparse_reward=false/seed0 configs/manip/puzzle-3x3-task1_fql.yaml" <<<"$out" ||
  { echo "FAIL: reward stage lacks FQL"; fail=1; }
grep -qF "runs/manip-reward/scene-task1/otql/runner.sparse_reward=false/seed0 configs/manip/scene-task1_otql.yaml" <<<"$out" ||
  { echo "FAIL: reward stage lacks the second family (scene-task1)"; fail=1; }
# targetn: the scene-task1 arm changes the target's N alone.
out=$("$me" --seeds "0" --dry-run targetn 2>&1); rc=$?
[ $rc = 0 ] || { echo "FAIL: targetn dry run exit $rc"; echo "$out" | tail -5; fail=1; }
grep -qF "runs/manip-target-n/scene-task1/otql/agent.target_samples=32/seed0 configs/manip/scene-task1_otql.yaml" <<<"$out" ||
  { echo "FAIL: targetn stage lacks the scene-task1 target-N arm"; echo "$out" | head; fail=1; }
# The online base flow_bc is run again even when archived: its checkpoint is not in the archive.
: >"$tmp/repo/datasets/open-microwave-demos.h5"
mkdir -p "$tmp/repo/docs/results/manip-online/open-microwave/flow_bc/seed0"
echo '{}' >"$tmp/repo/docs/results/manip-online/open-microwave/flow_bc/seed0/summary.json"
out=$("$me" --seeds "0" --dry-run online 2>&1); rc=$?
[ $rc = 0 ] || { echo "FAIL: online dry run exit $rc"; echo "$out" | tail -5; fail=1; }
grep -q '^runs/manip-online/open-microwave/flow_bc/seed0 ' <<<"$out" || { echo "FAIL: the archived base flow_bc is not run"; echo "$out" | head; fail=1; }
# online2: arrange-boxes, OTQL from its own config, the others from open-microwave's with the
# task and its demos swapped, each from the base of the same seed on arrange-boxes.
: >"$tmp/repo/datasets/arrange-boxes-demos.h5"
out=$("$me" --seeds "1" --dry-run online2 2>&1); rc=$?
[ $rc = 0 ] || { echo "FAIL: online2 dry run exit $rc"; echo "$out" | tail -5; fail=1; }
base=agent.base_checkpoint=runs/manip-online/arrange-boxes/flow_bc/seed1/checkpoints/step_3000.pt
for want in "runs/manip-online/arrange-boxes/flow_bc/seed1 configs/manip/arrange-boxes_flow_bc.yaml 1 task=arrange-boxes seed=1" \
            "runs/manip-online/arrange-boxes/otql/seed1 configs/manip/arrange-boxes_otql_online.yaml 1 task=arrange-boxes seed=1 $base" \
            "runs/manip-online/arrange-boxes/qc/seed1 configs/manip/open-microwave_qc_online.yaml 1 task=arrange-boxes seed=1 $base dataset.path=datasets/arrange-boxes-demos.h5"; do
  grep -qF -- "$want" <<<"$out" || { echo "FAIL: online2 lacks '$want'"; echo "$out" | head; fail=1; }
done
[ "$(grep -c '^runs/manip-online/arrange-boxes/' <<<"$out")" = 5 ] || { echo "FAIL: online2: 5 runs expected"; fail=1; }

# report's dry run names every sweep the report archives (the list the loop uses)
expect 0 "would archive runs/{manip-offline,manip-online,manip-nfe,manip-target-n,manip-reward}" -- "$me" --dry-run report
# report: the online archive aggregated and drawn (against environment steps).
cp "$src/scripts/"{aggregate,archive_results,plot.py,family_table.py} "$tmp/repo/scripts/"
rm -rf "$tmp/repo/docs/results" && mkdir -p "$tmp/repo/docs/results/manip-online/open-microwave"
cp -r "$src/docs/results/gantry/manip-online/open-microwave/"{flow_bc,qc} "$tmp/repo/docs/results/manip-online/open-microwave/"
expect 0 "== report" -- "$me" report
[ -s "$tmp/repo/docs/plots/manip-online/open-microwave.png" ] || { echo "FAIL: report did not draw docs/plots/manip-online/open-microwave.png"; fail=1; }
[ -f "$tmp/repo/runs/manip-online/aggregate.csv" ] || { echo "FAIL: report did not aggregate manip-online"; fail=1; }
[ $fail = 0 ] && echo "manip_experiments: ok"
exit $fail
