#!/usr/bin/env bash
# Issue 16 end to end with the real binary, tiny: 16x16 frames, a few steps and episodes per
# stage of scripts/vla_protocol.sh (data -> pretrain -> SFT -> rounds -> OTQL -> tables), then the
# backbone's errors through the CLI (exit 2, naming vla.backbone and the file).
set -u
otql=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() {
  local what=$1
  shift
  if "$@"; then echo "ok: $what"; else echo "FAIL: $what"; fail=1; fi
}
cd "$src" || exit 1
if ! bash scripts/vla_protocol.sh --otql "$otql" --root "$tmp/vla" --tiny all >"$tmp/run.log" 2>&1; then
  tail -40 "$tmp/run.log"
  echo "FAIL: the tiny protocol did not finish"
  exit 1
fi
check "pretrain wrote the backbone" test -s "$tmp/vla/backbone.pt"
check "pretrain logged its loss" grep -q cfm_loss "$tmp/vla/pretrain/metrics.csv"
check "SFT evaluated" grep -q '"success_rate"' "$tmp/vla/sft-seed0/summary.json"
check "the rounds wrote their rollouts as a dataset" test -s "$tmp/vla/vla-open-microwave-rollouts30-seed0.h5"
check "the rounds collected 2 episodes" grep -q '"episodes": 2' "$tmp/vla/rounds-seed0/summary.json"
check "OTQL trained on demos + rollouts" grep -q "appended" "$tmp/vla/otql-seed0/log.txt"
check "OTQL evaluated at NFE 3" grep -qE '"nfe_per_action": 0\.(3|29)' "$tmp/vla/otql-seed0/summary.json"
check "the results table has the seed's row" grep -qE '^\| 0 \| [0-9.]+ \|' "$tmp/vla/results.md"
check "... and the CSV" test "$(wc -l <"$tmp/vla/results.csv")" = 2

# The frame strip (scripts/frames_strip.py): a failed rollout of the 4-step SFT policy, a demo.
/usr/bin/python3 scripts/frames_strip.py "$tmp/strip.png" "$tmp/vla/vla-open-microwave-rollouts30-seed0.h5" \
  "$tmp/vla/data/vla-open-microwave-demos10.h5" --frames 4 >"$tmp/strip.log" 2>&1
check "frames_strip.py drew one success and one failure" test $? = 0 -a -s "$tmp/strip.png"
check "... naming both" grep -q "^failure: .*rollouts30" "$tmp/strip.log"
/usr/bin/python3 scripts/frames_strip.py "$tmp/strip2.png" "$tmp/vla/data/vla-open-microwave-demos10.h5" >"$tmp/strip2.log" 2>&1
check "... and exits 1 when the data have no failure" test $? = 1
check "... saying so" grep -q "no failed episode" "$tmp/strip2.log"

# Issue 17 with a VLA policy: `otql serve --run` of the tiny OTQL run (agent backend: frames and
# an instruction), driven by sim-client, which renders the front camera and sends its frames;
# the stored episode keeps them.
py=/usr/bin/python3
"$otql" serve --run "$tmp/vla/otql-seed0" --listen 127.0.0.1:0 --port-file "$tmp/port" >"$tmp/serve.log" 2>&1 &
server=$!
for _ in $(seq 1 300); do [ -s "$tmp/port" ] && break; sleep 0.1; done
check "the VLA policy is served" test -s "$tmp/port"
check "... with the front camera and an instruction" grep -qF "+ front 16x16 + instruction" "$tmp/serve.log"
if [ -s "$tmp/port" ]; then
  timeout 300 "$otql" sim-client --server "127.0.0.1:$(cat "$tmp/port")" --rounds 1 --round-episodes 1 \
    --instruction "open the microwave door" --json "$tmp/sim.json" >"$tmp/sim.log" 2>&1
  check "sim-client drove open-microwave from pixels through the server" test $? = 0
  check "... one episode stored with its frames" "$py" -c "
import h5py, sys
f = h5py.File('$tmp/vla/otql-seed0/episodes/ep_0.h5', 'r')
n = f['observations'].shape[0]
ok = f['images/front'].shape == (n, 16, 16, 3) and f['next_images/front'].shape == (n, 16, 16, 3)
sys.exit(0 if ok and f['images/front'][:].std() > 0 else 1)"
fi
if [ -s "$tmp/port" ]; then
  "$py" tests/serve/python_vla_check.py "127.0.0.1:$(cat "$tmp/port")" >"$tmp/py.log" 2>&1
  check "the Python client sends frames and an instruction (tests/serve/python_vla_check.py)" test $? = 0
  grep FAIL "$tmp/py.log"
fi
kill -TERM $server 2>/dev/null; wait $server 2>/dev/null

# rounds.source: external with pixels: the trainer serves each round's VLA policy (a copy of
# the agent), the client sends 1 demo with frames, then 1 episode of the served policy.
port=$("$py" -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
head="agent.flow.head.d_model=16 agent.flow.head.heads=2 agent.flow.head.layers=2 agent.flow.head.token_dim=32"
# shellcheck disable=SC2086
"$otql" train --config configs/vla/otql.yaml obs_mode=pixels image_size=16 cameras=[front] threads=1 \
  dataset.path="$tmp/vla/data/vla-open-microwave-demos10.h5" dataset.extra_paths=[] vla.backbone="$tmp/vla/backbone.pt" \
  agent.base_checkpoint="$tmp/vla/sft-seed0/checkpoints/step_4.pt" $head agent.critic.hidden=[32] \
  runner.mode=rounds runner.rounds.source=external runner.steps=0 runner.rounds.episodes_per_round=1 \
  runner.rounds.total_episodes=2 runner.rounds.steps_per_round=2 runner.batch=8 runner.eval_every=100000 \
  runner.eval_episodes=1 runner.checkpoint_every=100000 serve.listen=127.0.0.1:$port --out "$tmp/robot" \
  >"$tmp/robot.log" 2>&1 &
trainer=$!
timeout 300 "$otql" sim-client --server 127.0.0.1:$port --demos "$tmp/vla/data/vla-open-microwave-demos10.h5" --demo-episodes 1 \
  --rounds 2 --round-episodes 1 >"$tmp/robot-sim.log" 2>&1
check "sim-client: a pixel demo round and a policy round" test $? = 0
( sleep 120; kill -9 $trainer 2>/dev/null ) >/dev/null 2>&1 &
watchdog=$!
wait $trainer
rc=$?
kill $watchdog 2>/dev/null
check "the pixel rounds run finished" test $rc = 0
[ $rc = 0 ] || tail -20 "$tmp/robot.log"
check "... with one row per round" test "$(wc -l <"$tmp/robot/rounds.csv" 2>/dev/null)" = 3

demos=$tmp/vla/data/vla-open-microwave-demos10.h5
sft="--config configs/vla/sft.yaml obs_mode=pixels image_size=16 dataset.path=$demos runner.steps=1"
# shellcheck disable=SC2086
out=$("$otql" train $sft vla.backbone="$tmp/none.pt" --out "$tmp/e1" 2>&1)
rc=$?
check "a missing backbone file is bad input (exit 2)" test "$rc" = 2
check "... naming the key and the file" grep -qF "vla.backbone" <<<"$out"
check "... and the file" grep -qF "$tmp/none.pt" <<<"$out"
# shellcheck disable=SC2086
out=$("$otql" train $sft vla.backbone="$tmp/vla/backbone.pt" image_size=32 --out "$tmp/e2" 2>&1)
rc=$?
check "an image size the backbone does not read is bad input (exit 2)" test "$rc" = 2
check "... naming vla.backbone, the file and both sizes" \
  grep -qF "vla.backbone: $tmp/vla/backbone.pt: reads images of 16x16; the run's image_size is 32" <<<"$out"
echo "not a backbone" >"$tmp/bad.pt"
# shellcheck disable=SC2086
out=$("$otql" train $sft vla.backbone="$tmp/bad.pt" --out "$tmp/e3" 2>&1)
rc=$?
check "a file that is no backbone is bad input (exit 2)" test "$rc" = 2
check "... saying so" grep -qF "neither a backbone" <<<"$out"
# shellcheck disable=SC2086
out=$("$otql" train $sft vla.backbone="$tmp/vla/backbone.pt" obs_mode=state --out "$tmp/e4" 2>&1)
check "a VLA run without pixels is bad input (exit 2)" test $? = 2
exit $fail
