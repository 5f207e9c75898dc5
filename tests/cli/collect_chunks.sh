#!/bin/bash
# Resumable collection (collect.chunk_episodes): chunk c comes from seed·1000003 + c, parts found
# under <path>.parts/ are kept (a killed run continues), and the joined file holds the chunks in order.
set -u
otql=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
py=/usr/bin/python3
run() { "$otql" collect task=pointmaze-medium-task1 episode_steps=50 "$@" --out "$tmp/log" --overwrite > "$tmp/out.txt" 2>&1 || { cat "$tmp/out.txt"; exit 1; }; }
# The chunked file: 4 episodes in chunks of 2 from seed 3.
run episodes=4 chunk_episodes=2 seed=3 path="$tmp/a.h5"
[ -d "$tmp/a.h5.parts" ] && { echo "FAIL: the parts were not removed after joining"; exit 1; }
# Chunk 1 alone: 2 episodes from 3·1000003 + 1.
run episodes=2 seed=$((3 * 1000003 + 1)) path="$tmp/c1.h5"
# A kept part: chunk 0 replaced by other data (another noise), which a rerun must not regenerate.
mkdir -p "$tmp/b.h5.parts"
run episodes=2 noise=0.1 seed=3000009 path="$tmp/b.h5.parts/part_00000.h5"
run episodes=4 chunk_episodes=2 seed=3 path="$tmp/b.h5"
grep -q "chunk 1/2: .*part_00000.h5 is there, kept" "$tmp/out.txt" || { echo "FAIL: the existing part was not kept"; cat "$tmp/out.txt"; exit 1; }
$py - "$tmp" <<'PY' || exit 1
import sys, h5py, numpy as np
t = sys.argv[1]
a, c1, b = (h5py.File(f"{t}/{n}.h5", "r") for n in ("a", "c1", "b"))
kept = h5py.File(f"{t}/b.h5", "r")
assert a["observations"].shape == (200, 2), a["observations"].shape
assert np.array_equal(a["observations"][100:], c1["observations"][:]), "chunk 1 is not seed*1000003+1's data"
assert np.array_equal(a["observations"][100:], b["observations"][100:]), "chunk 1 differs between the runs"
assert not np.array_equal(a["observations"][:100], b["observations"][:100]), "chunk 0 was regenerated, not kept"
assert a["timeouts"][99] and a["timeouts"][199] and a["episode_ends"][49], "episode ends lost in the join"
print("ok: chunked collection, resume keeps parts, chunk seeds")
PY
