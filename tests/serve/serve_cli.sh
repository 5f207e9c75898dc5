#!/usr/bin/env bash
# `otql serve` end to end with the real binary: refusals before any work (exit 2), a token file,
# the Python client against the exported module (python_client_check.py; skipped without
# python3-grpcio / torch), the sim-client robot stand-in, `otql bench serve` with zero errors,
# SIGKILL during SendEpisode (every acknowledged episode is on disk and reads back), SIGTERM
# (clean exit 0), a full disk under the episode store (1 MiB tmpfs; skipped where mounting is refused).
set -u
otql=$1
src=$2
py=/usr/bin/python3
tmp=$(mktemp -d)
server_pid=
cleanup() {
  [ -n "$server_pid" ] && kill -9 "$server_pid" 2>/dev/null
  umount "$tmp/full" 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT
fail=0
. "$(dirname "$0")/../cli/expect.sh"  # expect CODE PATTERN -- command...
start_server() {  # start_server LOG args...: background `otql serve`, waits for its port file
  local log=$1
  shift
  start_otql_server "$log" "$tmp/port" "$@"
}

"$otql" collect task=pointmaze-medium-task1 episodes=4 episode_steps=100 path="$tmp/data.h5" --out "$tmp/collect" \
  >/dev/null 2>&1 || { echo "FAIL: collect"; exit 1; }
"$otql" train task=pointmaze-medium-task1 dataset.path="$tmp/data.h5" runner.steps=20 runner.batch=16 runner.horizon=4 \
  runner.eval_every=1000 runner.eval_episodes=1 runner.checkpoint_every=20 "agent.flow.hidden=[32,32]" \
  agent.name=flow_bc agent.flow.nfe=4 --out "$tmp/run" >"$tmp/train.log" 2>&1 || { echo "FAIL: train"; tail "$tmp/train.log"; exit 1; }
"$otql" export --run "$tmp/run" --out "$tmp/policy.pt" >/dev/null 2>&1 || { echo "FAIL: export"; exit 1; }

# Bad input: exit 2 before anything is loaded or bound.
expect 2 "give --run DIR" -- "$otql" serve
expect 2 "give --run DIR" -- "$otql" serve --run "$tmp/run" --policy "$tmp/policy.pt"
expect 2 "not a run directory" -- "$otql" serve --run "$tmp"
expect 2 "give both or neither" -- "$otql" serve --policy "$tmp/policy.pt" --tls-cert "$tmp/policy.pt"
expect 2 "serve.tls_key" -- "$otql" serve --policy "$tmp/policy.pt" --tls-cert "$tmp/policy.pt" --tls-key "$tmp/nokey.pem"
expect 2 "serve.batch_window_ms" -- "$otql" serve --policy "$tmp/policy.pt" serve.batch_window_ms=-1
expect 2 "not a TorchScript file" -- "$otql" serve --policy "$tmp/data.h5"
printf '' >"$tmp/empty_token"
expect 2 "one non-empty line" -- "$otql" serve --policy "$tmp/policy.pt" --token-file "$tmp/empty_token"
expect 2 "cannot listen" -- "$otql" serve --policy "$tmp/policy.pt" --listen 256.1.1.1:1 --insecure

# --run: the run's policy exported in memory, episodes into RUN/episodes; a token from a file.
echo "tok-$$" >"$tmp/token"
start_server "$tmp/serve1.log" --run "$tmp/run" --token-file "$tmp/token" serve.request_log="$tmp/requests.csv"
if "$py" -c 'import grpc, google.protobuf, numpy, torch' 2>/dev/null; then
  "$py" "$src/tests/serve/python_client_check.py" "127.0.0.1:$port" "tok-$$" "$tmp/policy.pt" || { echo "FAIL: python client"; fail=1; }
else
  echo "skipped: the Python client check ($py lacks grpc, protobuf, numpy or torch)"
fi
expect 1 "gRPC 16" -- "$otql" sim-client --server "127.0.0.1:$port" --round-episodes 1
out=$("$otql" sim-client --server "127.0.0.1:$port" --token-file "$tmp/token" --round-episodes 2 --seed 3 --json "$tmp/sim.json" 2>&1)
rc=$?
if [ $rc -ne 0 ] || ! grep -q "round 1: 2 episodes" <<<"$out"; then echo "FAIL: sim-client: $out"; fail=1; else echo "ok: sim-client 2 episodes"; fi
n=$(ls "$tmp/run/episodes" | grep -c '^ep_[0-9]*\.h5$')
[ "$n" -ge 2 ] && echo "ok: $n episodes in the run's store" || { echo "FAIL: $n episodes stored"; fail=1; }
out=$("$otql" bench serve --server "127.0.0.1:$port" --token "tok-$$" --clients 1 4 --requests 100 --json "$tmp/bench.json" 2>&1)
if [ $? -ne 0 ] || ! grep -q '"errors": 0' "$tmp/bench.json" || grep -q '"errors": [1-9]' "$tmp/bench.json"; then
  echo "FAIL: bench serve: $out"; fail=1
else
  echo "ok: bench serve, zero errors"; echo "$out"
fi
[ "$(wc -l <"$tmp/requests.csv")" -gt 400 ] && echo "ok: request log" || { echo "FAIL: request log"; fail=1; }
kill -TERM "$server_pid"
wait "$server_pid"
rc=$?
server_pid=
[ $rc -eq 0 ] && grep -q "SIGTERM received" "$tmp/serve1.log" && echo "ok: SIGTERM: clean exit 0" || { echo "FAIL: SIGTERM exit $rc"; fail=1; }

# SIGKILL while episodes arrive: every acknowledged one is stored whole.
if "$py" -c 'import grpc, google.protobuf, numpy, h5py' 2>/dev/null; then
  start_server "$tmp/serve2.log" --policy "$tmp/policy.pt" --episodes "$tmp/store"
  cat >"$tmp/sender.py" <<PYEOF
import sys, numpy as np
sys.path.insert(0, "$src/clients/python")
from otql_client import OtqlClient, OtqlError
c = OtqlClient("127.0.0.1:$port", timeout=5)
d = c.spec()["state_dim"]; a = c.spec()["action_dim"]
with open("$tmp/acked", "w") as f:
    for i in range(100000):
        T = 200 + i % 50
        try:
            ack = c.send_episode(np.full((T, d), i, np.float32), np.zeros((T, a)), np.zeros(d), successes=[0] * T)
        except OtqlError:
            break
        f.write(f"{ack['episode_id']} {T}\n"); f.flush()
PYEOF
  "$py" "$tmp/sender.py" &
  sender=$!
  for _ in $(seq 1 300); do [ "$(wc -l 2>/dev/null <"$tmp/acked" || echo 0)" -ge 15 ] && break; sleep 0.1; done
  kill -9 "$server_pid"
  wait "$server_pid" 2>/dev/null
  server_pid=
  wait "$sender"
  acked=$(wc -l <"$tmp/acked")
  "$py" - "$tmp/store" "$tmp/acked" <<'PYEOF'
import sys, h5py, numpy as np
store, acked = sys.argv[1:3]
bad = 0
rows = [tuple(map(int, l.split())) for l in open(acked)]
for i, T in rows:
    with h5py.File(f"{store}/ep_{i}.h5", "r") as f:
        o = f["observations"][:]
        if o.shape[0] != T or not np.all(o == i) or not f["episode_ends"][-1]:
            bad += 1
print(f"{len(rows)} acknowledged episodes checked, {bad} bad")
sys.exit(1 if bad or not rows else 0)
PYEOF
  [ $? -eq 0 ] && echo "ok: SIGKILL after $acked acknowledged episodes: all stored whole" || { echo "FAIL: SIGKILL"; fail=1; }
  start_server "$tmp/serve3.log" --policy "$tmp/policy.pt" --episodes "$tmp/store"
  ls "$tmp/store" | grep -q part && { echo "FAIL: .part left after restart"; fail=1; } || echo "ok: no .part file after the restart"
  kill -TERM "$server_pid"; wait "$server_pid"; server_pid=
else
  echo "skipped: SIGKILL check ($py lacks grpc, protobuf, numpy or h5py)"
fi

# A full disk under the episode store: RESOURCE_EXHAUSTED naming it, nothing half-written.
mkdir -p "$tmp/full"
if mount -t tmpfs -o size=1m tmpfs "$tmp/full" 2>/dev/null && "$py" -c 'import grpc' 2>/dev/null; then
  start_server "$tmp/serve4.log" --policy "$tmp/policy.pt" --episodes "$tmp/full/eps"
  "$py" - "127.0.0.1:$port" "$src" <<'PYEOF'
import sys, numpy as np
sys.path.insert(0, sys.argv[2] + "/clients/python")
from otql_client import OtqlClient, OtqlError
c = OtqlClient(sys.argv[1]); s = c.spec(); d, a = s["state_dim"], s["action_dim"]
c.send_episode(np.zeros((5, d)), np.zeros((5, a)), np.zeros(d))
try:
    c.send_episode(np.ones((20000, d)), np.zeros((20000, a)), np.zeros(d))
    print("FAIL: a 20000-step episode fit in 1 MiB"); sys.exit(1)
except OtqlError as e:
    print(f"refused: {e}")
    sys.exit(0 if e.code.name == "RESOURCE_EXHAUSTED" and "not stored" in str(e) else 1)
PYEOF
  [ $? -eq 0 ] && echo "ok: disk full refused" || { echo "FAIL: disk full"; fail=1; }
  files=$(ls "$tmp/full/eps" | tr '\n' ' ')
  [ "$files" = "ep_0.h5 " ] && echo "ok: only the stored episode is there ($files)" || { echo "FAIL: files after disk full: $files"; fail=1; }
  kill -TERM "$server_pid"; wait "$server_pid"; server_pid=
  umount "$tmp/full"
else
  echo "skipped: disk full check (cannot mount a tmpfs here, or no python3-grpcio)"
fi
[ $fail -eq 0 ] && echo "serve_cli: all passed" || echo "serve_cli: FAILED"
exit $fail
