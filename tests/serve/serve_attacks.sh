#!/usr/bin/env bash
# The policy server under a hostile or careless client (loopback only, bounded): status codes by
# cause, broken policy files, clipping, bounded memory and threads under floods and a
# non-reading client, no silent waits (sim-client vs a plain server, plaintext vs TLS), the
# loopback rule, the request log's rotation, and hot swaps under load with no failed request.
# Python parts need python3-grpcio and python3-torch (skipped without them).
set -u
otql=$1
src=$2
py=/usr/bin/python3
tmp=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]+"${pids[@]}"}"; do kill -9 "$p" 2>/dev/null; done; rm -rf "$tmp"; }
trap cleanup EXIT
fail=0
. "$(dirname "$0")/../cli/expect.sh"
start_server() {  # start_server NAME args...: background `otql serve`; sets port and pid
  local name=$1
  shift
  start_otql_server "$tmp/$name.log" "$tmp/$name.port" "$@"
  pid=$server_pid
  pids+=("$pid")
}
has_py() { "$py" -c 'import grpc, torch' >/dev/null 2>&1; }

"$otql" collect task=pointmaze-medium-task1 episodes=4 episode_steps=100 path="$tmp/data.h5" --out "$tmp/collect" \
  >/dev/null 2>&1 || { echo "FAIL: collect"; exit 1; }
"$otql" train task=pointmaze-medium-task1 dataset.path="$tmp/data.h5" runner.steps=20 runner.batch=16 runner.horizon=4 \
  runner.eval_every=1000 runner.eval_episodes=1 runner.checkpoint_every=10 "agent.flow.hidden=[32,32]" \
  agent.name=flow_bc agent.flow.nfe=2 --out "$tmp/run" >"$tmp/train.log" 2>&1 || { echo "FAIL: train"; exit 1; }
"$otql" export --run "$tmp/run" --out "$tmp/policy.pt" >/dev/null 2>&1 || { echo "FAIL: export"; exit 1; }

# The loopback rule: beyond 127.0.0.1 with neither token nor TLS is refused (exit 2) unless --insecure.
expect 2 "--insecure" -- "$otql" serve --policy "$tmp/policy.pt" --listen 0.0.0.0:0
# sim-client against nothing, and --rounds 2 against a plain server: named at once (exit 2).
start=$(date +%s)
expect 2 "nothing listens at 127.0.0.1:1" -- "$otql" sim-client --server 127.0.0.1:1 --round-episodes 1
start_server plain --policy "$tmp/policy.pt" --episodes "$tmp/eps"
expect 2 "serves a fixed policy" -- "$otql" sim-client --server "127.0.0.1:$port" --rounds 2 --round-episodes 1
# TLS server, plaintext client: a mismatch named within seconds, not a silent wait.
if openssl req -x509 -newkey rsa:2048 -nodes -keyout "$tmp/key.pem" -out "$tmp/cert.pem" -days 1 -subj /CN=localhost \
     >/dev/null 2>&1; then
  start_server tls --policy "$tmp/policy.pt" --tls-cert "$tmp/cert.pem" --tls-key "$tmp/key.pem"
  expect 2 "TLS / plaintext mismatch" -- "$otql" sim-client --server "127.0.0.1:$port" --round-episodes 1
else
  echo "skipped: TLS mismatch (openssl could not make a certificate)"
fi
echo "ok: the no-silent-wait checks took $(( $(date +%s) - start )) s"

# Broken policy files: refused at load with exit 2 naming the file (the probe), or (broken on
# some inputs only) INTERNAL on those requests and no retry by sim-client.
if has_py; then
  "$py" "$src/tests/serve/broken_policies.py" "$tmp/broken" 2 2 4 pointmaze-medium-task1 >/dev/null
  expect 2 "not finite" -- "$otql" serve --policy "$tmp/broken/nan.pt"
  expect 2 "not [1, 4, 2]" -- "$otql" serve --policy "$tmp/broken/short.pt"
  expect 2 "not floats" -- "$otql" serve --policy "$tmp/broken/int.pt"
  start_server huge --policy "$tmp/broken/huge.pt" --episodes "$tmp/eps_huge"
  expect 0 "round 1" -- "$otql" sim-client --server "127.0.0.1:$port" --round-episodes 1
  grep -q "clipped" "$tmp/huge.log" && echo "ok: 1e6 actions were clipped and counted" ||
    { echo "FAIL: no clipping logged"; fail=1; }
  start_server naned --policy "$tmp/broken/nan_on.pt"
  "$py" - "127.0.0.1:$port" "$src" <<'PY' || { echo "FAIL: a policy broken on some inputs"; fail=1; }
import sys
sys.path.insert(0, sys.argv[2] + "/clients/python")
import grpc
from otql_client import load_stubs
pb, pbg = load_stubs()
stub = pbg.PolicyStub(grpc.insecure_channel(sys.argv[1]))
ok = stub.Act(pb.ActRequest(state=[0.0, 0.0]), timeout=10)
try:
    stub.Act(pb.ActRequest(state=[1000.0, 0.0]), timeout=10)
    sys.exit("FAIL: a NaN output was answered OK")
except grpc.RpcError as e:
    assert e.code() == grpc.StatusCode.INTERNAL and "not finite" in e.details(), (e.code(), e.details())
    print("ok: NaN on some inputs -> INTERNAL:", e.details()[:60])
PY
  start_server raised --policy "$tmp/broken/raise_on.pt"
  "$py" - "127.0.0.1:$port" "$src" <<'PY' || { echo "FAIL: a policy that raises"; fail=1; }
import sys
sys.path.insert(0, sys.argv[2] + "/clients/python")
import grpc
from otql_client import load_stubs
pb, pbg = load_stubs()
stub = pbg.PolicyStub(grpc.insecure_channel(sys.argv[1]))
try:
    stub.Act(pb.ActRequest(state=[1000.0, 0.0]), timeout=10)
    sys.exit("FAIL: an exception was answered OK")
except grpc.RpcError as e:
    assert e.code() == grpc.StatusCode.INTERNAL and "breaks on large states" in e.details(), (e.code(), e.details())
print("ok: an exception -> INTERNAL, not UNAVAILABLE")
PY
else
  echo "skipped: broken policies (no python3-torch / python3-grpcio)"
fi

# Floods, a non-reading client, garbage episodes (tests/serve/attacks.py) against one server
# with a small stream cap; then the request log, capped at 1 MiB, must have rotated.
if has_py; then
  start_server tokened --policy "$tmp/policy.pt" --token s3cret
  token_port=$port
  start_server attacked --policy "$tmp/policy.pt" --episodes "$tmp/eps_attacked" serve.max_streams=16 \
    serve.request_log="$tmp/requests.csv" serve.request_log_max_mb=1
  TOKEN_ADDR="127.0.0.1:$token_port" MAX_STREAMS=16 "$py" "$src/tests/serve/attacks.py" "127.0.0.1:$port" "$pid" || fail=1
  "$otql" bench serve --server "127.0.0.1:$port" --clients 4 --requests 5000 >/dev/null 2>&1
  sz=$(stat -c %s "$tmp/requests.csv" 2>/dev/null || echo 0)
  [ -f "$tmp/requests.csv.1" ] && [ "$sz" -le $((1 << 20)) ] &&
    echo "ok: the request log rotated at 1 MiB (requests.csv.1 kept, requests.csv $sz bytes)" ||
    { echo "FAIL: the request log did not rotate ($sz bytes)"; fail=1; }
fi

# Hot swap in plain `otql serve --watch`: a new checkpoint in the run is served, under load,
# with no failed request; SIGHUP reloads too.
start_server watched --run "$tmp/run" --watch
"$otql" bench serve --server "127.0.0.1:$port" --clients 4 --requests 3000 --json "$tmp/swap.json" >"$tmp/swap.out" 2>&1 &
bench=$!
sleep 1
"$otql" train --resume --out "$tmp/run" runner.steps=40 >/dev/null 2>&1  # writes step_30, step_40
sleep 2.5
kill -HUP "$pid"
wait $bench
grep -q "policy version [1-9]" "$tmp/watched.log" && echo "ok: --watch served the new checkpoint" ||
  { echo "FAIL: no hot swap logged"; tail -5 "$tmp/watched.log"; fail=1; }
grep -q "SIGHUP: policy version" "$tmp/watched.log" && echo "ok: SIGHUP reloaded" || { echo "FAIL: SIGHUP"; fail=1; }
"$py" -c 'import json,sys; r=json.load(open(sys.argv[1]))["rows"]; e=sum(x["errors"] for x in r); print("requests during the swaps:", sum(x["ok"] for x in r), "ok,", e, "errors"); sys.exit(e != 0)' \
  "$tmp/swap.json" || { echo "FAIL: requests failed during a hot swap"; fail=1; }
[ "$fail" = 0 ] && echo "serve_attacks: ok"
exit $fail
