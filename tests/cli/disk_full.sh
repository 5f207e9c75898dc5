#!/usr/bin/env bash
# Disk full (tmpfs mounts of a chosen size; skipped where mounting is not allowed): a run stops
# with exit 4 and a message naming the file, keeps its last complete checkpoint (checkpoints/last
# names it, and the run resumes from it elsewhere), and leaves no temporary files; a disk that is
# full from the start leaves no half-written run.
set -u
otql=$1
work=$(mktemp -d)
mnt=$work/mnt
mkdir -p "$mnt"
if ! mount -t tmpfs -o size=64k tmpfs "$mnt" 2>/dev/null; then
  echo "skipped: cannot mount a tmpfs here (needs root)"
  rm -rf "$work"
  exit 77
fi
umount "$mnt"
trap 'umount "$mnt" 2>/dev/null; rm -rf "$work"' EXIT
fail=0
check() { if eval "$1"; then echo "ok: $2"; else echo "FAIL: $2"; fail=1; fi; }
args=(train dataset.path="$work/tiny.h5" runner.horizon=1 runner.batch=4 runner.steps=4 runner.checkpoint_every=2
      runner.eval_every=100 runner.log_every=1 threads=1)
"$otql" collect task=pointmaze-medium-task1 episodes=2 episode_steps=20 path="$work/tiny.h5" --out "$work/c" >/dev/null 2>&1
"$otql" "${args[@]}" --out "$work/ref" >/dev/null 2>&1
size=$(stat -c %s "$work/ref/checkpoints/step_2.pt")
# Room for the first checkpoint, not for the second.
mount -t tmpfs -o size=$(( size + size / 2 + 65536 )) tmpfs "$mnt"
out=$("$otql" "${args[@]}" --out "$mnt/run" 2>&1); rc=$?
check '[ "$rc" = 4 ]' "full disk mid-run exits 4 (got $rc)"
check 'grep -q "step_4.pt: write failed: No space left on device" <<<"$out"' "the message names the file and the cause"
check '[ "$(cat "$mnt/run/checkpoints/last")" = step_2.pt ]' "checkpoints/last still names the last complete checkpoint"
check '[ -z "$(find "$mnt/run" -name "*.tmp.*")" ] && [ ! -e "$mnt/run/checkpoints/step_4.pt.crc32" ]' "no temporary or orphan files"
check 'grep -q "^2," "$mnt/run/metrics.csv"' "metrics rows before the failure are in metrics.csv"
cp -r "$mnt/run" "$work/moved" && rm -f "$work/moved/.otql.lock"
check '"$otql" train --resume --out "$work/moved" >/dev/null 2>&1' "the run resumes from the kept checkpoint on a disk with room"
# Timing columns found by name (a new metric moves their positions).
untimed() { awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) skip[i] = ($i ~ /wall_time_s|steps_per_s/) }
  { o = ""; for (i = 1; i <= NF; i++) if (!skip[i]) o = o $i ","; print o }' "$1"; }
check 'cmp -s <(untimed "$work/ref/metrics.csv") <(untimed "$work/moved/metrics.csv")' "…and ends as the uninterrupted run (timing columns aside)"
umount "$mnt"
mount -t tmpfs -o size=4k tmpfs "$mnt"
out=$("$otql" "${args[@]}" --out "$mnt/run2" 2>&1); rc=$?
check '[ "$rc" = 4 ]' "a disk full from the start exits 4 (got $rc)"
check '[ ! -e "$mnt/run2/config.yaml" ] && [ -z "$(find "$mnt" -name "*.tmp.*")" ]' "…leaving no half-written files"
exit $fail
