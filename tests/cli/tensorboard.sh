#!/usr/bin/env bash
# TensorBoard event files (runner.tensorboard): a tiny run's <run>/tb/events.out.tfevents.* read
# back by an independent reader (TFRecord framing, masked CRC32C and the protobuf wire format,
# written here in a few lines of Python without TensorFlow or protobuf), whose scalars must equal
# metrics.csv's and eval.csv's; a resume adds a second file; runner.tensorboard=false writes none.
set -u
otql=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$otql" collect task=pointmaze-medium-task1 episodes=2 episode_steps=100 path="$tmp/d.h5" --out "$tmp/c" >/dev/null 2>&1 ||
  { echo "FAIL: collect"; exit 1; }
args=(task=pointmaze-medium-task1 dataset.path="$tmp/d.h5" "agent.flow.hidden=[16]" "agent.critic.hidden=[16]"
      runner.batch=16 runner.log_every=10 runner.eval_every=20 runner.eval_episodes=2 runner.checkpoint_every=20)
"$otql" train "${args[@]}" runner.steps=40 --out "$tmp/r" >/dev/null 2>&1 || { echo "FAIL: train"; exit 1; }
"$otql" train --resume --out "$tmp/r" runner.steps=60 >/dev/null 2>&1 || { echo "FAIL: extend"; exit 1; }
"$otql" train "${args[@]}" runner.steps=20 runner.tensorboard=false --out "$tmp/off" >/dev/null 2>&1 || { echo "FAIL: off"; exit 1; }
[ -e "$tmp/off/tb" ] && { echo "FAIL: runner.tensorboard=false wrote $tmp/off/tb"; exit 1; }
/usr/bin/python3 - "$tmp/r" <<'PY'
import csv, glob, struct, sys
run = sys.argv[1]

def crc32c(data):
    c = 0xFFFFFFFF
    for b in data:
        c ^= b
        for _ in range(8):
            c = (c >> 1) ^ 0x82F63B78 if c & 1 else c >> 1
    return c ^ 0xFFFFFFFF

def masked(data):
    c = crc32c(data)
    return (((c >> 15) | (c << 17)) + 0xA282EAD8) & 0xFFFFFFFF

def varint(b, i):
    v = s = 0
    while True:
        x = b[i]; i += 1
        v |= (x & 0x7F) << s; s += 7
        if not x & 0x80:
            return v, i

def fields(b):  # protobuf wire format: (field number, wire type, value)
    i = 0
    while i < len(b):
        key, i = varint(b, i)
        f, w = key >> 3, key & 7
        if w == 0: v, i = varint(b, i)
        elif w == 1: v = b[i:i + 8]; i += 8
        elif w == 2:
            n, i = varint(b, i); v = b[i:i + n]; i += n
        elif w == 5: v = b[i:i + 4]; i += 4
        else: raise ValueError(f"wire type {w}")
        yield f, w, v

files = sorted(glob.glob(f"{run}/tb/events.out.tfevents.*"))
assert len(files) == 2, f"{len(files)} event files, expected 2 (the start and the resume)"
scalars = {}
for path in files:
    data = open(path, "rb").read()
    i, first = 0, True
    while i < len(data):
        (n,) = struct.unpack("<Q", data[i:i + 8])
        assert struct.unpack("<I", data[i + 8:i + 12])[0] == masked(data[i:i + 8]), f"{path}: length CRC"
        rec = data[i + 12:i + 12 + n]
        assert struct.unpack("<I", data[i + 12 + n:i + 16 + n])[0] == masked(rec), f"{path}: data CRC"
        i += 16 + n
        ev = list(fields(rec))
        if first:
            assert any(f == 3 and v == b"brain.Event:2" for f, _, v in ev), "first event is not file_version"
            first = False
            continue
        step = next((v for f, _, v in ev if f == 2), 0)
        for f, _, summ in ev:
            if f != 5: continue
            for g, _, val in fields(summ):
                kv = dict((h, v) for h, _, v in fields(val))
                # proto3 leaves a value of 0 out of the message: absent means 0.0, as TensorBoard reads it
                scalars[(kv[1].decode(), step)] = struct.unpack("<f", kv.get(2, bytes(4)))[0]
assert i == len(data), "trailing bytes"
m = list(csv.DictReader(open(f"{run}/metrics.csv")))
e = list(csv.DictReader(open(f"{run}/eval.csv")))
assert [int(r["step"]) for r in m] == [10, 20, 30, 40, 50, 60], [r["step"] for r in m]
n = 0
for r in m:
    for k, v in r.items():
        if k in ("step", "wall_time_s"): continue
        got = scalars[(f"train/{k}", int(r["step"]))]
        assert abs(got - float(v)) <= 1e-5 * max(1.0, abs(float(v))), (k, r["step"], got, v)
        n += 1
for r in e:
    for k in ("success_rate", "mean_return", "mean_length"):
        got = scalars[(f"eval/{k}", int(r["step"]))]
        assert abs(got - float(r[k])) <= 1e-5 * max(1.0, abs(float(r[k]))), (k, r["step"], got, r[k])
        n += 1
print(f"ok: {len(files)} event files, {len(scalars)} scalars read back, {n} equal to metrics.csv / eval.csv")
PY
