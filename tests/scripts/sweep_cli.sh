#!/usr/bin/env bash
# scripts/sweep.sh's command line: --help (exit 0, a usage text), bad arguments (exit 2, usage on
# stderr), --root, the {task}/{maze}/{agent} placeholders, and datasets: a dataset.path from --set
# or --vary is the one checked and collected (never datasets/), a config's own (through its bases)
# otherwise, and a missing one that cannot be collected stops the sweep naming the file. All of
# that with --dry-run; with the otql binary as $2, also one real sweep of two tiny runs that
# collects its dataset into the --set path, skips finished runs on a rerun, and exits 1 for a
# failed run.
#   bash tests/scripts/sweep_cli.sh SOURCE_DIR [OTQL_BINARY]
set -euo pipefail
src=$(cd "$1" && pwd)
otql=${2:-}
sweep=$src/scripts/sweep.sh
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
name=sweep-cli-test-$$
fail() { echo "FAIL: $*"; exit 1; }
expect_rc() {  # expect_rc RC cmd...: run, keep stdout/stderr in $tmp/out, $tmp/err
  local want=$1 rc=0; shift
  "$@" >"$tmp/out" 2>"$tmp/err" || rc=$?
  [ "$rc" = "$want" ] || { cat "$tmp/out" "$tmp/err"; fail "exit $rc, not $want: $*"; }
}
has() { grep -qF -- "$2" "$tmp/$1" || { cat "$tmp/$1"; fail "$1 lacks '$2'"; }; }
lacks() { ! grep -qF -- "$2" "$tmp/$1" || { cat "$tmp/$1"; fail "$1 has '$2'"; }; }

# --help: exit 0, the usage on stdout, every option named, no raw script lines.
for h in --help -h; do
  expect_rc 0 "$sweep" $h
  has out "usage: scripts/sweep.sh --name NAME"
  for opt in --agents --tasks --seeds --jobs --threads --set --vary --configs --root --archive --no-archive --collect-set --slurm --dry-run \
             "{task}" "{maze}" "{agent}" "dataset.path" "Exit status"; do has out "$opt"; done
  ! grep -q '^#' "$tmp/out" || fail "--help prints comment lines of the script"
  lacks out 'set -euo'
  [ ! -s "$tmp/err" ] || fail "--help wrote to stderr"
done

# Bad arguments: exit 2, the reason and the usage on stderr, nothing on stdout.
expect_rc 2 "$sweep" --bogus
has err "unknown argument '--bogus'"; has err "usage: scripts/sweep.sh"; [ ! -s "$tmp/out" ] || fail "stdout not empty"
expect_rc 2 "$sweep" --agents flow_bc --tasks pointmaze-medium-task1
has err "--name, --agents and --tasks are required"; has err "usage:"
expect_rc 2 "$sweep" --name x --agents flow_bc --tasks pointmaze-medium-task1 --root
has err "option --root needs a value"
expect_rc 2 "$sweep" --name x --agents flow_bc --tasks pointmaze-medium-task1 --jobs 0 --root "$tmp/r" --dry-run
has err "--jobs and --threads take a positive integer"
expect_rc 2 "$sweep" --name x --agents nosuch --tasks pointmaze-medium-task1 --root "$tmp/r" --dry-run
has err "no config configs/pointmaze/medium_nosuch.yaml"

# --root: the sweep folder goes under it, not under the repository's runs/.
: >"$tmp/have.h5"
expect_rc 0 "$sweep" --name "$name" --agents "flow_bc otql" --tasks pointmaze-medium-task1 --seeds "0 1" \
  --root "$tmp/r" --set "dataset.path=$tmp/have.h5" --dry-run
[ -f "$tmp/r/$name/jobs.txt" ] || fail "no $tmp/r/$name/jobs.txt"
[ ! -e "$src/runs/$name" ] || { rm -rf "${src:?}/runs/$name"; fail "--root ignored: wrote runs/$name"; }
[ "$(wc -l <"$tmp/r/$name/jobs.txt")" = 4 ] || fail "4 jobs expected"
# The sweep worked from a private list (two sweeps into one folder never read each other's
# half-written list) and removed it.
[ -z "$(ls -A "$tmp/r/$name" | grep '^\.jobs\.' || true)" ] || fail "a private job list was left behind"
has out "$tmp/r/$name/pointmaze-medium-task1/otql/seed1 configs/pointmaze/medium_otql.yaml"
has out "dataset $tmp/have.h5: present"

# --archive: a run archived by scripts/archive_results counts as finished (an earlier session's
# runs/ is gone); --no-archive runs it again; a task whose every run is archived needs no dataset.
mkdir -p "$tmp/arch/$name/pointmaze-medium-task1/otql/seed1"
echo '{}' >"$tmp/arch/$name/pointmaze-medium-task1/otql/seed1/summary.json"
expect_rc 0 "$sweep" --name "$name" --agents "flow_bc otql" --tasks pointmaze-medium-task1 --seeds "0 1" \
  --root "$tmp/r" --archive "$tmp/arch" --set "dataset.path=$tmp/have.h5" --dry-run
has out "archived  $tmp/r/$name/pointmaze-medium-task1/otql/seed1 ($tmp/arch/$name/pointmaze-medium-task1/otql/seed1)"
has out "3 runs"; has out "1 already in $tmp/arch"
lacks out "$tmp/r/$name/pointmaze-medium-task1/otql/seed1 configs/"
expect_rc 0 "$sweep" --name "$name" --agents "flow_bc otql" --tasks pointmaze-medium-task1 --seeds "0 1" \
  --root "$tmp/r" --archive "$tmp/arch" --no-archive --set "dataset.path=$tmp/have.h5" --dry-run
has out "4 runs"; lacks out "archived"
expect_rc 0 "$sweep" --name "$name" --agents otql --tasks pointmaze-medium-task1 --seeds 1 \
  --root "$tmp/r" --archive "$tmp/arch" --set "dataset.path=$tmp/absent.h5" --dry-run
has out "0 runs"; lacks out "absent.h5"

# Placeholders: {task} is the whole task name, {maze} keeps its meaning.
expect_rc 0 "$sweep" --name p --agents "flow_bc otql" --tasks "cube-double-task1 scene-task1" --seeds 0 --root "$tmp/r" \
  --configs "$src/configs/manip/{task}_{agent}.yaml" --set "dataset.path=$tmp/have.h5" --dry-run
has out "$tmp/r/p/cube-double-task1/flow_bc/seed0 $src/configs/manip/cube-double-task1_flow_bc.yaml 1 task=cube-double-task1 seed=0"
has out "$tmp/r/p/scene-task1/otql/seed0 $src/configs/manip/scene-task1_otql.yaml"
expect_rc 0 "$sweep" --name q --agents otql --tasks cube-double-task1 --seeds 0 --root "$tmp/r" \
  --configs "$src/configs/manip/{maze}-task1_{agent}.yaml" --set "dataset.path=$tmp/have.h5" --dry-run
has out "configs/manip/cube-double-task1_otql.yaml"

# --set dataset.path: that file is checked and would be collected into, datasets/ is not named.
expect_rc 0 "$sweep" --name d --agents flow_bc --tasks pointmaze-large-task2 --seeds 0 --root "$tmp/r" \
  --set "dataset.path=$tmp/new/l.h5 runner.steps=2" --collect-set "episodes=2" --dry-run
has out "task=pointmaze-large-task2 seed=0 dataset.path=$tmp/new/l.h5 runner.steps=2"
has out "dataset $tmp/new/l.h5: missing, would collect:"
has out "collect --config configs/pointmaze/collect_large.yaml --out $tmp/r/collect-l --overwrite path=$tmp/new/l.h5 episodes=2"
lacks out "datasets/"
[ ! -e "$tmp/new" ] || fail "--dry-run collected"
# {task} in a --set dataset.path: the file checked is the one each run reads.
: >"$tmp/have-scene-task1.h5"
expect_rc 0 "$sweep" --name t --agents otql --tasks scene-task1 --seeds 0 --root "$tmp/r" \
  --configs "$src/configs/manip/{task}_{agent}.yaml" --set "dataset.path=$tmp/have-{task}.h5" --dry-run
has out "dataset $tmp/have-scene-task1.h5: present"; has out "seed=0 dataset.path=$tmp/have-scene-task1.h5"
# --vary dataset.path: one dataset per variant.
expect_rc 0 "$sweep" --name v --agents flow_bc --tasks pointmaze-medium-task1 --seeds 0 --root "$tmp/r" \
  --vary "dataset.path=$tmp/have.h5,$tmp/v2.h5" --dry-run
has out "dataset $tmp/have.h5: present"; has out "dataset $tmp/v2.h5: missing, would collect:"; lacks out "datasets/"
# Without an override, the config's dataset.path, found through its bases.
mkdir -p "$tmp/cfg/sub"
printf 'base: [sub/b.yaml]   # dataset from the base\nrunner:\n  steps: 2\n' >"$tmp/cfg/flow_bc.yaml"
printf 'base: %s/configs/pointmaze/medium_flow_bc.yaml\ndataset:\n  path: %s/fromcfg.h5  # here\n' "$src" "$tmp" \
  >"$tmp/cfg/sub/b.yaml"
expect_rc 0 "$sweep" --name c --agents flow_bc --tasks pointmaze-medium-task1 --seeds 0 --root "$tmp/r" \
  --configs "$tmp/cfg/{agent}.yaml" --dry-run
has out "dataset $tmp/fromcfg.h5: missing, would collect:"; lacks out "datasets/"
# A missing dataset that is not a point maze's stops the sweep, naming the file and the command.
expect_rc 2 "$sweep" --name m --agents flow_bc --tasks cube-double-task1 --seeds 0 --root "$tmp/r" \
  --configs "$src/configs/manip/{task}_{agent}.yaml" --set "dataset.path=$tmp/none/c.h5" --dry-run
has err "dataset $tmp/none/c.h5"; has err "does not exist"
has err "collect --config configs/manip/collect_cube-double_play.yaml path=$tmp/none/c.h5"

# Relative paths are the caller's: --root and a --set dataset.path given from another directory
# come out absolute under that directory (the runs execute in the repository root).
mkdir -p "$tmp/caller"
( cd "$tmp/caller" && "$sweep" --name rel --agents flow_bc --tasks pointmaze-medium-task1 --seeds 0 --root runs \
    --set "dataset.path=data/m.h5 runner.steps=2" --dry-run ) >"$tmp/out" 2>"$tmp/err" || { cat "$tmp/err"; fail "relative dry run"; }
has out "$tmp/caller/runs/rel/pointmaze-medium-task1/flow_bc/seed0"
has out "dataset.path=$tmp/caller/data/m.h5"

# Slurm options: the #SBATCH lines, and an sbatch that refuses the script (a fake one on PATH):
# exit 2 with sbatch's own message and what to check.
mkdir -p "$tmp/fakebin"
printf '#!/bin/sh\necho "sbatch: error: invalid partition specified: nope" >&2\nexit 1\n' >"$tmp/fakebin/sbatch"
chmod +x "$tmp/fakebin/sbatch"
mkdir -p "$tmp/sl" && : >"$tmp/sl/m.h5"
expect_rc 2 env PATH="$tmp/fakebin:$PATH" "$sweep" --name sl --agents flow_bc --tasks pointmaze-medium-task1 --seeds "0 1" \
  --root "$tmp/r" --set "dataset.path=$tmp/sl/m.h5" --slurm --partition nope --time 02:00:00 --mem 8G --account lab \
  --qos low --array-limit 1 --requeue --grace 300 --sbatch-args "--constraint=zen4 --nice=10"
has err "sbatch refused $tmp/r/sl/sweep.sbatch: sbatch: error: invalid partition specified: nope"
cp "$tmp/r/sl/sweep.sbatch" "$tmp/sbatch.txt"
for line in "--array=0-1%1" "--partition=nope" "--time=02:00:00" "--mem=8G" "--account=lab" "--qos=low" "--requeue" \
            "--signal=B:TERM@300" "--constraint=zen4" "--nice=10"; do has sbatch.txt "#SBATCH $line"; done
expect_rc 2 "$sweep" --name sl --agents flow_bc --tasks pointmaze-medium-task1 --array-limit 0
has err "--array-limit takes a positive integer"

if [ -z "$otql" ]; then echo "sweep_cli: ok (dry runs only; no otql binary given)"; exit 0; fi
export OTQL=$otql
before=$(ls -la --time-style=full-iso "$src/datasets/" 2>/dev/null || true)
tiny="runner.steps=2 runner.eval_every=2 runner.eval_episodes=1 runner.checkpoint_every=2 runner.log_every=1 runner.batch=8"
expect_rc 0 "$sweep" --name real --agents flow_bc --tasks pointmaze-medium-task1 --seeds "0 1" --jobs 1 --threads 1 \
  --root "$tmp/r" --set "dataset.path=$tmp/data/m.h5 $tiny" --collect-set "episodes=2 episode_steps=20"
has out "dataset $tmp/data/m.h5: missing, collecting:"
[ -f "$tmp/data/m.h5" ] || fail "the dataset was not collected into the --set path"
[ -f "$tmp/r/collect-m/summary.json" ] || fail "no collect run folder under --root"
for s in 0 1; do
  run=$tmp/r/real/pointmaze-medium-task1/flow_bc/seed$s
  [ -f "$run/summary.json" ] || { cat "$run/run.log" || true; fail "seed $s did not finish"; }
  grep -qF "path: $tmp/data/m.h5" "$run/config.yaml" || fail "seed $s did not train on $tmp/data/m.h5"
done
[ "$before" = "$(ls -la --time-style=full-iso "$src/datasets/" 2>/dev/null || true)" ] || fail "datasets/ changed"
expect_rc 0 "$sweep" --name real --agents flow_bc --tasks pointmaze-medium-task1 --seeds "0 1" --jobs 1 --threads 1 \
  --root "$tmp/r" --set "dataset.path=$tmp/data/m.h5 $tiny"
has out "dataset $tmp/data/m.h5: present"; has out "skip  $tmp/r/real/pointmaze-medium-task1/flow_bc/seed1 (finished)"
expect_rc 1 "$sweep" --name bad --agents flow_bc --tasks pointmaze-medium-task1 --seeds 0 --jobs 1 --threads 1 \
  --root "$tmp/r" --set "dataset.path=$tmp/data/m.h5 runner.batch=0"
has out "FAILED $tmp/r/bad/pointmaze-medium-task1/flow_bc/seed0"
echo "sweep_cli: ok"
