#!/bin/bash
# The walking expert's CLI paths: `otql export --agent-only` (a run directory with the agent
# alone), `otql oracle` (the navigate generator's success per task; JSON rows) and `otql collect`
# of antmaze navigate data with expert=, on the checked-in expert tests/assets/ant-expert; and
# their errors (exit 2, naming the option).
set -u
otql=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
py=/usr/bin/python3
fail() { echo "FAIL: $*"; cat "$tmp/out.txt" 2>/dev/null; exit 1; }
expert="$src/tests/assets/ant-expert"

# export --agent-only: a loadable run directory; not replaced without --overwrite.
"$otql" export --run "$expert" --agent-only --out "$tmp/e" > "$tmp/out.txt" 2>&1 || fail "export --agent-only"
[ -f "$tmp/e/config.yaml" ] && [ -f "$tmp/e/checkpoints/last" ] || fail "export --agent-only wrote no run directory"
"$otql" export --run "$expert" --agent-only --out "$tmp/e" > "$tmp/out.txt" 2>&1
[ $? -eq 2 ] && grep -q "exists" "$tmp/out.txt" || fail "an existing --out was not refused with exit 2"
"$otql" export --run "$expert" --agent-only --out "$tmp/e" --overwrite > "$tmp/out.txt" 2>&1 || fail "--overwrite"
mkdir -p "$tmp/notrun" && touch "$tmp/notrun/keep"
"$otql" export --run "$expert" --agent-only --out "$tmp/notrun" --overwrite > "$tmp/out.txt" 2>&1
[ $? -eq 2 ] && [ -f "$tmp/notrun/keep" ] || fail "--overwrite replaced a directory that is not a run"

# oracle: rows per task, JSON written; the exported copy acts as the original.
"$otql" oracle --expert "$tmp/e" --task antmaze-medium-task1 --episodes 2 --subgoal-trials 3 --json "$tmp/o.json" \
  > "$tmp/out.txt" 2>&1 || fail "oracle"
grep -q "antmaze-medium-task1" "$tmp/out.txt" || fail "oracle printed no row for the task"
$py - "$tmp/o.json" <<'PY' || exit 1
import json, sys
j = json.load(open(sys.argv[1]))
rows = j["rows"]
assert [r["task"] for r in rows] == ["antmaze-medium-task1", "subgoal-4m-100-steps"], rows
assert rows[0]["episodes"] == 2 and 0 <= rows[0]["successes"] <= 2, rows[0]
assert "machine" in j and j["settings"]["noise"] == 0, j.keys()
print("ok: oracle rows")
PY
"$otql" oracle --expert "$expert" --task pointmaze-large > "$tmp/out.txt" 2>&1
[ $? -eq 2 ] && grep -q -- "--task" "$tmp/out.txt" || fail "oracle on a point maze: not exit 2 naming --task"
"$otql" oracle --expert "$tmp/none" --task antmaze-large > "$tmp/out.txt" 2>&1
[ $? -eq 2 ] && grep -q -- "--expert" "$tmp/out.txt" || fail "oracle with a missing expert: not exit 2 naming --expert"
"$otql" oracle --expert "$expert" --task antmaze-huge > "$tmp/out.txt" 2>&1
[ $? -eq 2 ] || fail "oracle on an unknown maze: not exit 2"

# collect: antmaze navigate data with the expert; the layout of format 2.
"$otql" collect task=antmaze-medium-task1 episodes=2 episode_steps=20 expert="$expert" path="$tmp/d.h5" \
  --out "$tmp/log" --overwrite > "$tmp/out.txt" 2>&1 || fail "collect antmaze"
$py - "$tmp/d.h5" <<'PY' || exit 1
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
assert f["observations"].shape == (40, 29) and f["actions"].shape == (40, 8), (f["observations"].shape, f["actions"].shape)
assert f["qpos"].shape == (40, 15) and f["qvel"].shape == (40, 14)
assert f["timeouts"][19] == 1 and f["timeouts"][39] == 1 and f["timeouts"][:19].sum() == 0
assert np.abs(f["actions"][:]).max() <= 1.0
print("ok: antmaze navigate layout")
PY
"$otql" collect task=antmaze-medium-task1 episodes=2 episode_steps=20 expert="$tmp/none" path="$tmp/x.h5" \
  --out "$tmp/log2" > "$tmp/out.txt" 2>&1
[ $? -eq 2 ] && grep -q "expert" "$tmp/out.txt" && [ ! -e "$tmp/x.h5" ] || fail "collect with a missing expert: not exit 2 before any work"
echo "ok: walking expert CLI"
