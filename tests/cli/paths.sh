#!/usr/bin/env bash
# Paths survive a change of directory: a path in a config file is relative to that file's folder,
# one on the command line to the current directory; the run's config.yaml stores them absolute,
# so --resume and eval work from anywhere; a missing dataset's message names where it looked.
set -u
otql=$1
src=$2
. "$(dirname "$0")/expect.sh"
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/proj/configs" "$tmp/proj/data" "$tmp/a" "$tmp/b"
# A collect config whose output path is relative to the config: written below proj/, not below
# the directory the command runs in.
printf 'base: %s/configs/pointmaze/collect_medium.yaml\nepisodes: 4\nepisode_steps: 200\npath: ../data/medium.h5\n' \
  "$src" > "$tmp/proj/configs/collect.yaml"
cd "$tmp/a" || exit 1
expect 0 "" -- "$otql" collect --config ../proj/configs/collect.yaml --out "$tmp/proj/collect"
[ -s "$tmp/proj/data/medium.h5" ] || { echo "FAIL: collect did not write proj/data/medium.h5"; fail=1; }
[ ! -e "$tmp/a/../data" ] || { echo "FAIL: collect wrote relative to the current directory"; fail=1; }
# A train config with a dataset relative to it, run from another directory.
printf 'base: %s/configs/pointmaze/medium_otql.yaml\ndataset:\n  path: ../data/medium.h5\nrunner:\n  steps: 20\n  eval_every: 10\n  eval_episodes: 2\n  batch: 16\n  checkpoint_every: 10\n' \
  "$src" > "$tmp/proj/configs/train.yaml"
expect 0 "" -- "$otql" train --config ../proj/configs/train.yaml --out run threads=1
grep -qx "  path: $tmp/proj/data/medium.h5" "$tmp/a/run/config.yaml" ||
  { echo "FAIL: config.yaml does not store the dataset path absolute:"; grep path: "$tmp/a/run/config.yaml"; fail=1; }
# --resume (extending the finished run) and eval from a third directory.
cd "$tmp/b" || exit 1
expect 0 "resumed from" -- "$otql" train --resume --out ../a/run runner.steps=30
expect 0 "success" -- "$otql" eval --run ../a/run --episodes 2
# A command-line path is the caller's: relative to the current directory (here b/, no data).
expect 2 "$tmp/b/data/medium.h5: dataset.path: no such file" -- \
  "$otql" train --config ../proj/configs/train.yaml dataset.path=data/medium.h5 --out run2
[ ! -e "$tmp/b/run2" ] || { echo "FAIL: a refused run left its directory"; fail=1; }
# A file path that does not exist names the absolute file otql looked for.
printf 'base: train.yaml\ndataset:\n  path: nowhere.h5\n' > "$tmp/proj/configs/missing.yaml"
expect 2 "$tmp/proj/configs/nowhere.h5: dataset.path: no such file" -- \
  "$otql" train --config ../proj/configs/missing.yaml --out run3
exit $fail
