#!/usr/bin/env bash
# runner.mode: rounds with rounds.source: external, through the real binaries: `otql train` serves
# each round's policy and waits for the round's episodes, which `otql sim-client` (the robot
# stand-in) sends: demos from a dataset in round 1, then episodes of the served policy. Checks
# rounds.csv (one row per round, the served version = rounds before it), the version each
# episode file records, and a trainer SIGKILLed mid-round and resumed: the round continues from
# the stored episodes and the client carries on (it retries while the server is down).
set -u
otql=$1
py=/usr/bin/python3
tmp=$(mktemp -d)
pids=()
trap 'for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done; rm -rf "$tmp"' EXIT
fail=0
"$otql" collect task=pointmaze-medium-task1 episodes=6 episode_steps=100 path="$tmp/data.h5" --out "$tmp/collect" \
  >/dev/null 2>&1 || { echo "FAIL: collect"; exit 1; }
port=$("$py" -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
args=(task=pointmaze-medium-task1 runner.mode=rounds runner.rounds.source=external runner.steps=0
      runner.rounds.episodes_per_round=2 runner.rounds.total_episodes=8 runner.rounds.steps_per_round=30
      runner.batch=16 runner.horizon=4 runner.eval_every=100000 runner.eval_episodes=1 runner.checkpoint_every=100000
      runner.log_every=10 "agent.flow.hidden=[32,32]" agent.name=flow_bc agent.flow.nfe=2 serve.listen=127.0.0.1:$port)
"$otql" train "${args[@]}" --out "$tmp/run" >"$tmp/train1.log" 2>&1 &
trainer=$!
pids+=($trainer)
# The robot: 2 demos, then 3 rounds of 2 episodes of the served policy (the episodes are short:
# pointmaze-medium's own time limit, 1000 steps at H = 4).
"$otql" sim-client --server 127.0.0.1:$port --demos "$tmp/data.h5" --demo-episodes 2 --rounds 4 --round-episodes 2 \
  --seed 1 --json "$tmp/sim.json" >"$tmp/sim.log" 2>&1 &
client=$!
pids+=($client)
# Kill the trainer once round 3's first episode is stored (mid-round), then resume it.
for _ in $(seq 1 3000); do
  [ -f "$tmp/run/episodes/ep_4.h5" ] && break
  kill -0 $trainer 2>/dev/null || break
  sleep 0.1
done
if [ -f "$tmp/run/episodes/ep_4.h5" ] && kill -0 $trainer 2>/dev/null; then
  kill -9 $trainer; wait $trainer 2>/dev/null
  echo "ok: trainer SIGKILLed with $(ls "$tmp/run/episodes" | grep -c '\.h5$') episodes stored (mid-round 3)"
  "$otql" train --resume --out "$tmp/run" >"$tmp/train2.log" 2>&1 &
  trainer=$!
  pids+=($trainer)
else
  echo "FAIL: the run did not reach episode 4 while training"; tail -5 "$tmp/train1.log"; tail -5 "$tmp/sim.log"; fail=1
fi
wait $trainer; rc=$?
[ $rc -eq 0 ] && echo "ok: the resumed run finished" || { echo "FAIL: trainer exit $rc"; tail -20 "$tmp/train2.log"; fail=1; }
wait $client; rc=$?
[ $rc -eq 0 ] && echo "ok: the client finished" || { echo "FAIL: client exit $rc"; tail -20 "$tmp/sim.log"; fail=1; }
cat "$tmp/run/rounds.csv"
"$py" - "$tmp/run" <<'PYEOF' || fail=1
import csv, sys, glob
run = sys.argv[1]
rows = list(csv.DictReader(open(f"{run}/rounds.csv")))
ok = True
if [int(r["round"]) for r in rows] != [1, 2, 3, 4]:
    print(f"FAIL: rounds.csv rounds {[r['round'] for r in rows]}"); ok = False
if [int(r["served_version"]) for r in rows] != [0, 1, 2, 3]:
    print(f"FAIL: served versions {[r['served_version'] for r in rows]}"); ok = False
if int(rows[0]["demos"]) != 2 or any(int(r["demos"]) for r in rows[1:]):
    print("FAIL: demos column"); ok = False
try:
    import h5py
    for i in range(8):
        with h5py.File(f"{run}/episodes/ep_{i}.h5", "r") as f:
            v, demo = int(f.attrs["policy_version"].decode()), f.attrs["demo"].decode() == "1"
        want = i // 2
        if (i < 2) != demo or (not demo and v != want):
            print(f"FAIL: episode {i}: version {v} demo {demo}, want version {want}"); ok = False
    print("ok: every episode records the version that produced it")
except ImportError:
    print("skipped: per-episode versions (no h5py)")
print("ok: rounds.csv" if ok else "FAIL: rounds")
sys.exit(0 if ok else 1)
PYEOF
grep -q "resumed from" "$tmp/train2.log" 2>/dev/null && echo "ok: resumed from its checkpoint" || { echo "FAIL: no resume line"; fail=1; }
[ $fail -eq 0 ] && echo "serve_rounds: all passed" || echo "serve_rounds: FAILED"
exit $fail
