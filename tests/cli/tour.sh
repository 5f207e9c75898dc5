#!/usr/bin/env bash
# The README's tour, run as written except for its sizes: the code block after "<!-- tour -->"
# is extracted, its budgets shrunk (fewer episodes and steps), `build/otql` replaced by the
# binary under test and T by a temporary folder; then every file the tour promises is checked.
set -u
otql=$1
src=$2
tmp=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null; rm -rf "$tmp"' EXIT
awk '/<!-- tour -->/ { on = 1; next } on && /^```bash/ { inblock = 1; next } inblock && /^```/ { exit } inblock { print }' \
  "$src/README.md" > "$tmp/tour.sh"
[ -s "$tmp/tour.sh" ] || { echo "FAIL: no tour block in README.md"; exit 1; }
small="runner.eval_episodes=2 runner.batch=16 runner.checkpoint_every=10 runner.log_every=10"
sed -i -e "s|^T=runs/tour|T=$tmp/t|" \
       -e "s|build/otql|$otql|g" \
       -e "s|collect_medium.yaml path=|collect_medium.yaml episodes=4 episode_steps=200 path=|" \
       -e "s|runner.steps=3000 runner.eval_every=1000|runner.steps=20 runner.eval_every=10 $small|" \
       -e "s|runner.steps=1000 runner.eval_every=500|runner.steps=20 runner.eval_every=10 $small|" \
       -e "s|--episodes 20|--episodes 2|" \
       -e "s|--round-episodes 3|--round-episodes 1|" "$tmp/tour.sh"
# Every budget of the README was replaced (a tour line changed without this test: fail).
for pat in "runner.steps=3000" "runner.steps=1000" "--episodes 20" "--round-episodes 3"; do
  grep -qF -- "$pat" "$tmp/tour.sh" && { echo "FAIL: the tour's '$pat' was not shrunk"; exit 1; }
done
cd "$src" || exit 1
start=$(date +%s)
if ! timeout 600 bash -e "$tmp/tour.sh" > "$tmp/out.txt" 2>&1; then
  echo "FAIL: the tour stopped:"; tail -20 "$tmp/out.txt"; exit 1
fi
fail=0
for f in t/medium.h5 t/otql/summary.json t/eval.json t/policy.pt t/robot.json \
         t/sweeps/tour/pointmaze-medium-task1/otql/seed1/summary.json \
         t/sweeps/tour/pointmaze-medium-task1/flow_bc/seed0/summary.json t/plots/pointmaze-medium-task1.png; do
  [ -s "$tmp/$f" ] || { echo "FAIL: the tour wrote no $f"; fail=1; }
done
grep -q "otql" "$tmp/out.txt" || fail=1
grep -qE "^\| pointmaze-medium-task1 \|" "$tmp/out.txt" || { echo "FAIL: no aggregate table row"; fail=1; }
[ "$fail" = 0 ] && echo "tour: ok ($(( $(date +%s) - start )) s)"
exit $fail
