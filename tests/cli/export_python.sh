#!/usr/bin/env bash
# `otql export` end to end: tiny point-maze runs of every agent are exported and loaded by
# Debian's /usr/bin/python3 with torch (python/otql_policy_check.py): forward() on the embedded
# examples must give the C++ agent's actions (max |diff| <= 1e-5), act(obs, seed) its act();
# the checker must fail on actions perturbed by 2e-5; the refusals exit with their codes.
# Skipped (77) where python3-torch is missing.
set -u
otql=$1
src=$2
py=/usr/bin/python3
if ! "$py" -c 'import torch' >/dev/null 2>&1; then
  echo "SKIP: $py cannot import torch (python3-torch is not installed)"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
. "$(dirname "$0")/expect.sh"  # expect CODE PATTERN -- command...

"$otql" collect task=pointmaze-medium-task1 episodes=2 episode_steps=100 path="$tmp/data.h5" --out "$tmp/collect" \
  >/dev/null 2>&1 || { echo "FAIL: collect"; exit 1; }
common=(task=pointmaze-medium-task1 dataset.path="$tmp/data.h5" runner.steps=3 runner.batch=16 runner.horizon=4
        runner.eval_every=100 runner.eval_episodes=1 runner.checkpoint_every=3 runner.log_every=3
        "agent.flow.hidden=[16,16]")
declare -A extra=(
  [otql]="agent.critic.hidden=[16] agent.num_samples=4 agent.flow.nfe=3"
  [flow_bc]="agent.flow.layer_norm=true agent.flow.nfe=4"
  [fql]="agent.critic.hidden=[16] agent.actor_hidden=[16] agent.flow.nfe=3"
  [qc]="agent.critic.hidden=[16] agent.num_samples=3 agent.flow.nfe=2 agent.flow.activation=silu"
  [ewfm]="agent.critic.hidden=[16] agent.flow.nfe=2 agent.flow.time_features=raw"
  [dsrl]="agent.critic.hidden=[16] agent.noise_critic.hidden=[16] agent.actor_hidden=[16] agent.flow.nfe=2"
)
files=()
for agent in otql flow_bc fql qc ewfm dsrl; do
  # shellcheck disable=SC2206
  args=("${common[@]}" agent.name=$agent ${extra[$agent]})
  if ! "$otql" train "${args[@]}" --out "$tmp/$agent" >"$tmp/$agent.log" 2>&1; then
    echo "FAIL: train $agent"; tail -5 "$tmp/$agent.log"; fail=1; continue
  fi
  expect 0 "forward" -- "$otql" export --run "$tmp/$agent" --out "$tmp/$agent.pt"
  files+=("$tmp/$agent.pt")
done
"$py" "$src/python/otql_policy_check.py" "${files[@]}" || { echo "FAIL: python check"; fail=1; }
# The check can fail: actions off by 2e-5 must not pass.
if "$py" "$src/python/otql_policy_check.py" --perturb 2e-5 "$tmp/otql.pt" >/dev/null 2>&1; then
  echo "FAIL: the python check passed actions perturbed by 2e-5"; fail=1
else
  echo "ok: the python check refuses actions perturbed by 2e-5"
fi

# A named checkpoint, an existing --out, and the refusals with their documented codes.
expect 0 "step_3.pt" -- "$otql" export --run "$tmp/otql" --checkpoint step_3.pt --out "$tmp/otql.pt" --overwrite
expect 2 "exists (add --overwrite" -- "$otql" export --run "$tmp/otql" --out "$tmp/otql.pt"
expect 2 "Directory does not exist" -- "$otql" export --run "$tmp/nowhere" --out "$tmp/x.pt"
mkdir "$tmp/empty"
expect 2 "not a run directory (no config.yaml)" -- "$otql" export --run "$tmp/empty" --out "$tmp/x.pt"
expect 2 "step_9.pt: checkpoint not found" -- "$otql" export --run "$tmp/otql" --checkpoint step_9.pt --out "$tmp/x.pt"
cp -r "$tmp/flow_bc" "$tmp/damaged"
printf 'X' | dd of="$tmp/damaged/checkpoints/step_3.pt" bs=1 seek=100 conv=notrunc 2>/dev/null
expect 2 "damaged checkpoint" -- "$otql" export --run "$tmp/damaged" --out "$tmp/x.pt"
rm -f "$tmp/damaged/checkpoints/last"
expect 2 "no checkpoint (checkpoints/last is missing" -- "$otql" export --run "$tmp/damaged" --out "$tmp/x.pt"
cp -r "$tmp/flow_bc" "$tmp/pixels"
sed -i 's/^obs_mode: state/obs_mode: pixels/' "$tmp/pixels/config.yaml"
expect 2 "obs_mode: pixels: otql export writes state-observation policies only" -- \
  "$otql" export --run "$tmp/pixels" --out "$tmp/x.pt"
"$otql" train "${common[@]}" agent.name=flow_bc agent.flow.architecture=action_head agent.flow.head.d_model=8 \
  agent.flow.head.heads=2 agent.flow.head.layers=2 runner.steps=1 runner.checkpoint_every=1 --out "$tmp/head" \
  >"$tmp/head.log" 2>&1 || { echo "FAIL: train action_head"; tail -5 "$tmp/head.log"; fail=1; }
expect 2 "agent.flow.architecture: action_head: otql export writes MLP flows only" -- \
  "$otql" export --run "$tmp/head" --out "$tmp/x.pt"
mkdir "$tmp/dir.pt"
expect 2 "is a directory" -- "$otql" export --run "$tmp/fql" --out "$tmp/dir.pt" --overwrite
expect 4 "cannot write" -- "$otql" export --run "$tmp/fql" --out "$tmp/no/such/dir/x.pt"
if [ -e "$tmp/x.pt" ]; then echo "FAIL: a refused export wrote $tmp/x.pt"; fail=1; fi
exit $fail
