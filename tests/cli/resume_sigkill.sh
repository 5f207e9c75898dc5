#!/usr/bin/env bash
# A run killed with SIGKILL and resumed (`otql train --resume`) ends with the same metrics as
# the uninterrupted run of the same seed: eval.csv and metrics.csv equal row for row (timing
# columns aside), same counters in summary.json. The kill lands wherever the run happens to
# be after its second (or a later) checkpoint (mid-step, mid-collection or mid-write).
set -u
. "$(dirname "$0")/expect.sh"  # wait_for_checkpoint
otql=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$otql" collect task=pointmaze-medium-task3 episodes=4 episode_steps=200 path="$tmp/data.h5" --out "$tmp/collect" \
  >/dev/null 2>&1 || { echo "FAIL: collect"; exit 1; }
args=(task=pointmaze-medium-task3 agent.name=otql "agent.flow.hidden=[16]" "agent.critic.hidden=[16]"
      runner.mode=offline_to_online dataset.path="$tmp/data.h5" runner.steps=200 runner.batch=16 runner.horizon=4
      runner.eval_every=50 runner.eval_episodes=2 runner.checkpoint_every=25 runner.log_every=25
      runner.online.env_steps=3000 runner.online.warmup_steps=0 runner.online.num_envs=2)
"$otql" train "${args[@]}" --out "$tmp/full" >/dev/null 2>&1 || { echo "FAIL: uninterrupted run"; exit 1; }

"$otql" train "${args[@]}" --out "$tmp/killed" >/dev/null 2>&1 &
pid=$!
# The second checkpoint (step 50) or a later one, then kill at once.
wait_for_checkpoint "$tmp/killed" 50
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
if [ -f "$tmp/killed/summary.json" ]; then echo "FAIL: the run finished before it could be killed"; exit 1; fi
echo "killed at $(cat "$tmp/killed/checkpoints/last")"
"$otql" train --resume --out "$tmp/killed" >"$tmp/resume.log" 2>&1 || { echo "FAIL: resume"; tail -5 "$tmp/resume.log"; exit 1; }
grep -q "resumed from" "$tmp/resume.log" || { echo "FAIL: did not resume"; exit 1; }

# Drop the columns that measure time, by header name.
untimed() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) skip[i] = ($i ~ /wall_time_s|steps_per_s|ms_per_chunk/) }
           { row = ""; for (i = 1; i <= NF; i++) if (!skip[i]) row = row $i ","; print row }' "$1"
}
fail=0
for f in eval.csv metrics.csv; do
  if ! diff <(untimed "$tmp/full/$f") <(untimed "$tmp/killed/$f") >"$tmp/diff"; then
    echo "FAIL: $f differs after resume:"; head -10 "$tmp/diff"; fail=1
  else
    echo "ok: $f identical ($(wc -l <"$tmp/full/$f") lines)"
  fi
done
for key in '"steps"' '"env_steps"' '"episodes"'; do
  a=$(grep -m1 "$key" "$tmp/full/summary.json"); b=$(grep -m1 "$key" "$tmp/killed/summary.json")
  [ "$a" = "$b" ] || { echo "FAIL: summary $key: $a vs $b"; fail=1; }
done
exit $fail
