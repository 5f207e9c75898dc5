#!/usr/bin/env bash
# Preemption and run upkeep: SIGTERM mid-run writes a checkpoint and exits 143 (SIGINT: 130);
# `--resume` then ends exactly as the uninterrupted run, with log.txt appended (one line per
# attempt). `--resume runner.steps=N` extends a finished run to what a run of N steps gives.
# runner.keep_checkpoints / keep_best_checkpoint prune and keep; runner.eval_every=0 evaluates never.
set -u
. "$(dirname "$0")/expect.sh"  # wait_for_checkpoint
otql=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() { local what=$1; shift; if "$@"; then echo "ok: $what"; else echo "FAIL: $what"; fail=1; fi; }
"$otql" collect task=pointmaze-medium-task3 episodes=4 episode_steps=200 path="$tmp/data.h5" --out "$tmp/collect" \
  >/dev/null 2>&1 || { echo "FAIL: collect"; exit 1; }
args=(task=pointmaze-medium-task3 agent.name=otql "agent.flow.hidden=[16]" "agent.critic.hidden=[16]"
      runner.mode=offline_to_online dataset.path="$tmp/data.h5" runner.batch=16 runner.horizon=4
      runner.eval_every=50 runner.eval_episodes=2 runner.checkpoint_every=25 runner.log_every=25
      runner.online.env_steps=3000 runner.online.warmup_steps=0 runner.online.num_envs=2)
untimed() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) skip[i] = ($i ~ /wall_time_s|steps_per_s|ms_per_chunk/) }
           { row = ""; for (i = 1; i <= NF; i++) if (!skip[i]) row = row $i ","; print row }' "$1"
}
same_logs() {  # same_logs DIR_A DIR_B
  for f in eval.csv metrics.csv; do diff <(untimed "$1/$f") <(untimed "$2/$f") >/dev/null || return 1; done
}
"$otql" train "${args[@]}" runner.steps=200 --out "$tmp/full" >/dev/null 2>&1 || { echo "FAIL: uninterrupted run"; exit 1; }

# signalled NAME SIG STEP: a 200-step run into $tmp/NAME gets SIG once past checkpoint STEP; rc=its exit.
signalled() {
  "$otql" train "${args[@]}" runner.steps=200 --out "$tmp/$1" >/dev/null 2>&1 &
  local pid=$!
  wait_for_checkpoint "$tmp/$1" "$3"
  kill "-$2" "$pid"
  wait "$pid"
  rc=$?
}
# SIGTERM once the run is past its second checkpoint.
signalled term TERM 50
check "SIGTERM: exit 143" test "$rc" = 143
check "... not finished" test ! -f "$tmp/term/summary.json"
check "... the stop is logged with its checkpoint" grep -qE "SIGTERM at step [0-9]+ .*checkpoint step_[0-9]+\.pt written" "$tmp/term/log.txt"
stop=$(sed -n 's/.*SIGTERM at step \([0-9]*\).*/\1/p' "$tmp/term/log.txt")
check "... checkpoints/last names the stop step ($stop)" grep -qx "step_$stop.pt" "$tmp/term/checkpoints/last"
"$otql" train --resume --out "$tmp/term" >/dev/null 2>&1
check "resume after SIGTERM finishes" test -f "$tmp/term/summary.json"
check "... with the uninterrupted run's eval.csv and metrics.csv" same_logs "$tmp/full" "$tmp/term"
check "log.txt keeps the first attempt" grep -q "new run directory" "$tmp/term/log.txt"
check "... and appends the second" grep -q "resuming run directory: .* (attempt 2)" "$tmp/term/log.txt"

# SIGINT (Ctrl-C): the same path, exit 130.
signalled int INT 1
check "SIGINT: exit 130" test "$rc" = 130

# Extending a finished (offline) run: 200 -> 300 steps equals a 300-step run.
"$otql" train "${args[@]}" runner.mode=offline runner.steps=300 --out "$tmp/long" >/dev/null 2>&1 || { echo "FAIL: 300-step run"; exit 1; }
"$otql" train "${args[@]}" runner.mode=offline runner.steps=200 --out "$tmp/short" >/dev/null 2>&1 || { echo "FAIL: 200-step run"; exit 1; }
"$otql" train --resume --out "$tmp/short" runner.steps=300 >"$tmp/ext.log" 2>&1
check "--resume runner.steps=300 extends a finished run" grep -q '"steps": 300' "$tmp/short/summary.json"
check "... keeping the first summary" test -f "$tmp/short/summary.before-extension.json"
check "... and ends as the 300-step run" same_logs "$tmp/long" "$tmp/short"
"$otql" train --resume --out "$tmp/full" runner.batch=8 >"$tmp/bad.log" 2>&1
rc=$?
check "--resume with another override: exit 2 naming it" bash -c "[ $rc = 2 ] && grep -q 'runner.batch=8' '$tmp/bad.log'"
"$otql" train --resume --out "$tmp/full" runner.steps=100 >"$tmp/bad.log" 2>&1
check "--resume cannot lower a budget" test $? = 2

# Checkpoint upkeep and no evaluation.
"$otql" train "${args[@]}" runner.steps=200 runner.mode=offline runner.keep_checkpoints=2 runner.keep_best_checkpoint=true \
  --out "$tmp/keep" >/dev/null 2>&1 || { echo "FAIL: keep run"; exit 1; }
n=$(ls "$tmp/keep/checkpoints" | grep -c '^step_.*\.pt$')
check "keep_checkpoints=2 keeps 2 step checkpoints (found $n)" test "$n" = 2
check "... the newest: step_200.pt" test -f "$tmp/keep/checkpoints/step_200.pt"
check "keep_best_checkpoint writes best.pt" test -f "$tmp/keep/checkpoints/best.pt"
"$otql" eval --run "$tmp/keep" --checkpoint best.pt --episodes 1 >/dev/null 2>&1
check "... which otql eval loads" test $? = 0
"$otql" train "${args[@]}" runner.steps=50 runner.mode=offline runner.eval_every=0 --out "$tmp/noeval" >/dev/null 2>&1
check "eval_every=0 trains" test -f "$tmp/noeval/summary.json"
check "... without an evaluation" bash -c "[ ! -s '$tmp/noeval/eval.csv' ] || [ \$(wc -l < '$tmp/noeval/eval.csv') -le 1 ]"
[ "$fail" = 0 ] && echo "stop_signal: ok"
exit "$fail"
