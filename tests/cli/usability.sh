#!/usr/bin/env bash
# What a new user meets: --json of collect, train and eval (with their settings), progress with an ETA, a finished
# run's --resume, eval --checkpoint by name, the missing-dataset hint, the default thread count
# following the affinity mask, and the OpenMP wait default (kept when the user sets one).
set -u
otql=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() {  # check DESCRIPTION COMMAND... (succeeds or FAIL)
  local what=$1
  shift
  if "$@"; then echo "ok: $what"; else echo "FAIL: $what"; fail=1; fi
}
has() { grep -qF -- "$2" "$1"; }

"$otql" collect task=pointmaze-medium-task1 episodes=2 episode_steps=50 path="$tmp/d.h5" --out "$tmp/c" \
  --json "$tmp/c.json" >"$tmp/c.log" 2>&1
check "collect --json writes the summary" has "$tmp/c.json" '"transitions": 100'
check "collect --json names the machine" has "$tmp/c.json" '"usable_cores"'
check "collect --json has its settings (the resolved config)" has "$tmp/c.json" '"episode_steps": 50'

"$otql" train task=pointmaze-medium-task1 dataset.path="$tmp/d.h5" runner.steps=20 runner.batch=8 runner.log_every=10 \
  runner.eval_every=20 runner.eval_episodes=1 runner.checkpoint_every=10 --out "$tmp/t" --json "$tmp/t.json" \
  >"$tmp/t.log" 2>&1
check "train --json writes the summary" has "$tmp/t.json" '"steps": 20'
check "train --json has its settings (the resolved config)" has "$tmp/t.json" '"runner.batch": 8'
check "train logs step/total, % and an ETA" grep -qE "step 10: .* 10/20 \(50%\), ETA [0-9]+m[0-9]{2}s" "$tmp/t.log"
check "the machine line names the OpenMP wait default" has "$tmp/t.log" "GOMP_SPINCOUNT=100 (otql's default)"

out=$("$otql" train --resume --out "$tmp/t" 2>&1)
rc=$?
check "resuming a finished run says so (exit 0)" test "$rc" = 0
check "... naming the run" grep -qF "$tmp/t is finished" <<<"$out"

check "eval --checkpoint takes a name in checkpoints/" "$otql" eval --run "$tmp/t" --checkpoint step_10.pt --episodes 1
out=$("$otql" eval --run "$tmp/t" --checkpoint step_99.pt --episodes 1 2>&1)
check "... and a missing one is an error" test $? -ne 0

# Inference-time NFE (the NFE ablation of issue 12): eval --nfe, and scripts/nfe_eval.sh's CSV.
"$otql" eval --run "$tmp/t" --nfe 1 --episodes 1 --json "$tmp/e1.json" >/dev/null 2>&1
"$otql" eval --run "$tmp/t" --nfe 4 --episodes 1 --json "$tmp/e4.json" >/dev/null 2>&1
check "eval --nfe sets the Euler steps (4x the NFE per action)" /usr/bin/python3 -c '
import json, sys
a, b = (json.load(open(f))["rows"][0] for f in sys.argv[1:])
assert a["nfe"] == 1 and b["nfe"] == 4 and abs(b["nfe_per_action"] - 4 * a["nfe_per_action"]) < 1e-9, (a, b)' \
  "$tmp/e1.json" "$tmp/e4.json"
check "eval --json names the checkpoint, its step and the seed" /usr/bin/python3 -c '
import json, sys
a = json.load(open(sys.argv[1]))["rows"][0]
assert a["checkpoint"].endswith("checkpoints/step_20.pt") and a["step"] == 20 and isinstance(a["seed"], int), a' \
  "$tmp/e1.json"
out=$("$otql" eval --run "$tmp/t" --nfe 0 --episodes 1 2>&1)
check "eval --nfe 0 is refused (exit 2)" test $? = 2
src=$(cd "$(dirname "$0")/../.." && pwd)
OTQL=$otql "$src/scripts/nfe_eval.sh" --out "$tmp/nfe.csv" --nfes "1 2" --episodes 1 "$tmp/t" >"$tmp/nfe.log" 2>&1
check "nfe_eval.sh writes one row per NFE" test "$(grep -c "^$tmp/t,pointmaze-medium-task1,otql,[12],1," "$tmp/nfe.csv")" = 2
OTQL=$otql "$src/scripts/nfe_eval.sh" --out "$tmp/bad.csv" --nfes "1 x" "$tmp/t" >/dev/null 2>&1
check "nfe_eval.sh refuses a bad NFE (exit 2)" test $? = 2
# Best-of-N counts and a named checkpoint (the candidate-count study of issue 12), resumable by cell.
OTQL=$otql "$src/scripts/nfe_eval.sh" --out "$tmp/n.csv" --nfes 1 --num-samples "1 3" --checkpoint step_10.pt \
  --episodes 1 "$tmp/t" >"$tmp/n.log" 2>&1
cp "$tmp/n.csv" "$tmp/n-first.csv"
check "nfe_eval.sh --num-samples writes one row per N" \
  test "$(grep -cE "^$tmp/t,pointmaze-medium-task1,otql,1,1,.*,[13],[-0-9.e]+,step_10.pt$" "$tmp/n.csv")" = 2
OTQL=/nonexistent "$src/scripts/nfe_eval.sh" --out "$tmp/n.csv" --nfes 1 --num-samples "1 3" --checkpoint step_10.pt \
  --episodes 1 "$tmp/t" >"$tmp/n2.log" 2>&1
check "... and a second sweep keeps the finished cells (no otql needed)" test "$(grep -c "^kept " "$tmp/n2.log")" = 2
check "... writing the same table" cmp -s "$tmp/n.csv" "$tmp/n-first.csv"
check "candidates_table.py tabulates N by NFE" grep -qE "^\| $tmp/t \| [01]\.[0-9]{2} \| [01]\.[0-9]{2} \|$" \
  <(/usr/bin/python3 "$src/scripts/candidates_table.py" "$tmp/n.csv")
/usr/bin/python3 "$src/scripts/candidates_table.py" "$tmp/none.csv" >/dev/null 2>&1
check "... and refuses a missing CSV (exit 2)" test $? = 2
OTQL=$otql "$src/scripts/nfe_eval.sh" --out "$tmp/bad.csv" --checkpoint step_99.pt "$tmp/t" >/dev/null 2>&1
check "nfe_eval.sh refuses a missing checkpoint (exit 2)" test $? = 2

out=$("$otql" train --config configs/pointmaze/medium_otql.yaml dataset.path="$tmp/none.h5" --out "$tmp/m" 2>&1)
rc=$?
check "a missing dataset is bad input (exit 2)" test "$rc" = 2
check "... with the collect command that makes it" grep -qF "make it with \`otql collect --config" <<<"$out"
check "... and no run directory" test ! -e "$tmp/m"
out=$("$otql" train task=pointmaze-medium-task1 dataset.path=datasets/nowhere-navigate.h5 --out "$tmp/m" 2>&1)
check "... a file no collect config writes gets the generic hint" grep -qF "configs/pointmaze/collect_*.yaml" <<<"$out"

if command -v taskset >/dev/null; then
  cpu=$(taskset -pc $$ | sed 's/.*: //; s/[,-].*//')
  taskset -c "$cpu" "$otql" train task=pointmaze-medium-task1 dataset.path="$tmp/d.h5" runner.steps=2 runner.batch=8 \
    runner.eval_every=2 runner.eval_episodes=1 --out "$tmp/p" >"$tmp/p.log" 2>&1
  check "threads: 0 follows the affinity mask (1 CPU -> 1 thread)" grep -qE "machine: .*, 1 threads" "$tmp/p.log"
fi
GOMP_SPINCOUNT=5000 "$otql" train task=pointmaze-medium-task1 dataset.path="$tmp/d.h5" runner.steps=2 runner.batch=8 \
  runner.eval_every=2 runner.eval_episodes=1 --out "$tmp/g" >"$tmp/g.log" 2>&1
check "a GOMP_SPINCOUNT the user sets is kept" grep -qF "GOMP_SPINCOUNT=5000)" "$tmp/g.log"
OMP_WAIT_POLICY=ACTIVE "$otql" train task=pointmaze-medium-task1 dataset.path="$tmp/d.h5" runner.steps=2 runner.batch=8 \
  runner.eval_every=2 runner.eval_episodes=1 --out "$tmp/w" >"$tmp/w.log" 2>&1
check "an OMP_WAIT_POLICY the user sets is kept (no otql default added)" grep -qF "(OMP_WAIT_POLICY=ACTIVE)" "$tmp/w.log"

# Another maze's data: refused before the run directory exists (exit 2, naming both tasks); with
# dataset.any_task=true it trains, warning that no state is a success.
# refused WHAT NAME PATTERN TRAIN-ARGS...: `otql train ARGS --out $tmp/NAME` exits 2 with PATTERN
# in its output and leaves no run directory.
refused() {
  local what=$1 name=$2 pattern=$3
  shift 3
  "$otql" train "$@" runner.steps=2 runner.batch=8 --out "$tmp/$name" >"$tmp/$name.log" 2>&1
  local rc=$?
  check "$what: exit 2" test "$rc" = 2
  check "... naming it ($pattern)" grep -qE -- "$pattern" "$tmp/$name.log"
  check "... before the run directory exists" test ! -e "$tmp/$name"
}
refused "another maze's dataset" wrong \
  "collected for pointmaze-medium-task1 \(pointmaze-medium\), the run's task is pointmaze-large-task1" \
  task=pointmaze-large-task1 dataset.path="$tmp/d.h5"
"$otql" train task=pointmaze-large-task1 dataset.path="$tmp/d.h5" dataset.any_task=true runner.steps=2 runner.batch=8 \
  runner.eval_every=2 runner.eval_episodes=1 --out "$tmp/any" >"$tmp/any.log" 2>&1
check "dataset.any_task=true trains on it" test -f "$tmp/any/summary.json"
check "... warning that no state passes the success test" grep -qF "no state in it passes pointmaze-large-task1's success test" "$tmp/any.log"

# Bad dataset contents (a NaN observation) stop the run before its directory exists.
cp "$tmp/d.h5" "$tmp/nan.h5"
/usr/bin/python3 -c "import h5py, numpy as np, sys; f = h5py.File(sys.argv[1], 'r+'); f['observations'][5, 0] = np.nan" "$tmp/nan.h5"
refused "a NaN in the dataset" nanrun "nan.h5.*observations" task=pointmaze-medium-task1 dataset.path="$tmp/nan.h5"

"$otql" eval --run "$tmp/t" --episodes 1 --json "$tmp/e.json" >/dev/null 2>&1
check "eval --json has its settings (the options)" has "$tmp/e.json" '"--episodes": 1'

# Did you mean: a mistyped subcommand, option or config key names the closest one (exit 2).
for c in "trian|did you mean 'train'?" "eval --run $tmp/t --episods 2|did you mean --episodes?" \
         "bench updat|did you mean 'update'?" "train runner.stesp=4|did you mean runner.steps?"; do
  out=$("$otql" ${c%%|*} 2>&1)
  check "otql ${c%%|*}: exit 2" test $? = 2
  check "... and '${c#*|}'" grep -qF -- "${c#*|}" <<<"$out"
done

[ "$fail" = 0 ] && echo "usability: ok"
exit "$fail"
