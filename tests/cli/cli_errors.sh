#!/usr/bin/env bash
# CLI contract: bad input → one clear message naming file/line/key, exit code 2, nothing run.
set -u
otql=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
. "$(dirname "$0")/expect.sh"  # expect CODE PATTERN -- command...
printf 'train:\n  steps: 5\n  stpes: 6\n' >"$tmp/unknown.yaml"
printf 'train:\n  steps: lots\n' >"$tmp/type.yaml"
expect 2 "$tmp/unknown.yaml:3: train.stpes: unknown key" -- "$otql" toy moons --config "$tmp/unknown.yaml" --out "$tmp/r1"
expect 2 "$tmp/type.yaml:2: train.steps: expected an integer, got 'lots'" -- "$otql" toy moons --config "$tmp/type.yaml" --out "$tmp/r2"
expect 2 "train.steps: value 0 must be >= 1" -- "$otql" toy moons train.steps=0 --out "$tmp/r3"
expect 2 "bench.oops: unknown key" -- "$otql" bench sinkhorn sizes=[4] --out "$tmp/r4" bench.oops=1
expect 2 "--nonsense" -- "$otql" toy moons --nonsense
expect 0 "LibTorch" -- "$otql" --version
expect 2 "File does not exist" -- "$otql" toy moons --config "$tmp/missing.yaml"
expect 2 "agent.name: 'td3' is not one of: flow_bc, otql" -- "$otql" train agent.name=td3 --out "$tmp/r5"
expect 2 "unknown task 'pointmaze-nowhere-task1'" -- "$otql" train task=pointmaze-nowhere-task1 dataset.path=x.h5 --out "$tmp/r6"
printf 'not hdf5\n' >"$tmp/bad.h5"
expect 2 "$tmp/bad.h5: not an HDF5 file" -- "$otql" train task=pointmaze-medium-task1 dataset.path="$tmp/bad.h5" --out "$tmp/r7"
# Files an agent reads are checked with the config, before a run directory exists.
expect 2 "agent.base_checkpoint: cannot open '$tmp/none.pt' for reading" -- "$otql" train agent.name=otql \
  agent.base_checkpoint="$tmp/none.pt" task=pointmaze-medium-task1 dataset.path="$tmp/bad.h5" --out "$tmp/r8"
expect 2 "agent.flow.head.backbone: cannot open '$tmp/none.pt' for reading" -- "$otql" train agent.name=flow_bc \
  agent.flow.architecture=action_head agent.flow.head.backbone="$tmp/none.pt" --out "$tmp/r9"
# Network shapes, the dataset's header and the agent's constructor are checked before a run
# directory exists too.
expect 2 "agent.flow.hidden: value 0 must be >= 1" -- "$otql" train agent.flow.hidden=[0] --out "$tmp/r10"
expect 2 "obs_mode: pixels needs a manipulation task" -- "$otql" train obs_mode=pixels dataset.path=x.h5 --out "$tmp/r11"
"$otql" collect task=pointmaze-medium-task1 episodes=1 episode_steps=3 path="$tmp/tiny.h5" --out "$tmp/c1" >/dev/null 2>&1
expect 2 "$tmp/tiny.h5: dataset 'observations' has 3 rows; training needs at least 5" -- "$otql" train \
  dataset.path="$tmp/tiny.h5" runner.horizon=5 --out "$tmp/r12"
"$otql" train agent.name=flow_bc agent.flow.hidden=[8] dataset.path="$tmp/tiny.h5" runner.horizon=1 runner.steps=2 \
  runner.eval_every=100 runner.checkpoint_every=2 --out "$tmp/small" >/dev/null 2>&1
expect 2 "agent: agent.base_checkpoint" -- "$otql" train agent.name=otql agent.base_checkpoint="$tmp/small/checkpoints/step_2.pt" \
  dataset.path="$tmp/tiny.h5" runner.horizon=1 --out "$tmp/r13"
# An --out that cannot be a directory: exit 4 (I/O) with the reason, not a raw filesystem error.
: >"$tmp/plainfile"
expect 4 "cannot create the run directory" -- "$otql" toy moons train.steps=1 --out "$tmp/plainfile/run"
# A batch the machine cannot hold: exit 2 naming runner.batch and the memory, before any allocation.
expect 2 "runner.batch: 1000000000 rows" -- "$otql" train dataset.path="$tmp/tiny.h5" runner.batch=1000000000 --out "$tmp/r14"
# A filesystem error (a symlink loop given as the checkpoint): exit 2 naming the path.
ln -s "$tmp/loop" "$tmp/loop"
expect 2 "otql: file error: $tmp/loop: Too many levels of symbolic links" -- "$otql" eval --run "$tmp/small" \
  --checkpoint "$tmp/loop" --episodes 1
# Numerics: an entropic plan that cannot converge stops the run with exit 3.
expect 3 "entropic OT did not converge" -- "$otql" train agent.coupling.eps=1e-12 dataset.path="$tmp/tiny.h5" \
  runner.horizon=1 runner.steps=3 runner.batch=2 --out "$tmp/n1"
# Nothing was started for the rejected runs: no run directory was created.
for r in r1 r2 r3 r4 r5 r6 r7 r8 r9 r10 r11 r12 r13 r14; do
  if [ -e "$tmp/$r" ]; then echo "FAIL: run directory $r created for a rejected config"; fail=1; fi
done
expect 0 "Usage" -- "$otql" toy moons --help
exit $fail
