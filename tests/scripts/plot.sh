#!/usr/bin/env bash
# scripts/plot.py on any folder of runs: a plain `otql train --out DIR` folder (one evaluation, no
# sweep layout) and the folder above a sweep give <task>.png, every curve with a marker at each
# evaluation and seeds counted; scripts/plot_moons.py gives axes with ticks and a legend. With
# the otql binary as $2, also plot.py on a real tiny `otql train --out DIR` run.
#   bash tests/scripts/plot.sh SOURCE_DIR [OTQL_BINARY]
set -euo pipefail
src=$(cd "$1" && pwd)
otql=${2:-}
py=/usr/bin/python3
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

run() {  # run DIR SEED TASK AGENT success...: a train run folder with config.yaml and eval.csv only
  local d=$1 seed=$2 task=$3 agent=$4; shift 4
  mkdir -p "$d"
  printf 'seed: %s\ntask: %s\ndataset:\n  path: x.h5\nagent:\n  name: %s\n  flow:\n    name: nope\n' \
    "$seed" "$task" "$agent" >"$d/config.yaml"
  printf 'step,env_steps,episodes,wall_time_s,success_rate,mean_return,mean_length,nfe_per_action,ms_per_chunk,unstable\n' >"$d/eval.csv"
  local k=0
  for s in "$@"; do k=$((k + 1000)); printf '%d,0,0,1,%s,-1,1,2,0.1,0\n' "$k" "$s" >>"$d/eval.csv"; done
}
# plot.py in-process: the figures it saves are checked (a marker on every curve; the legend labels).
check_plot() {  # check_plot OUT ROOTS...; prints "<png> | label; label" per figure
  "$py" - "$src/scripts/plot.py" "$@" <<'P'
import runpy, sys
import matplotlib
matplotlib.use("Agg")
from matplotlib.figure import Figure
script, out, roots = sys.argv[1], sys.argv[2], sys.argv[3:]
saved = Figure.savefig
report = []
def savefig(fig, path, *a, **k):
    for ax in fig.axes:
        lines = [l for l in ax.get_lines() if not l.get_label().startswith("_")]
        assert lines, "no curve"
        for l in lines:
            assert l.get_marker() not in (None, "", " ", "None") and l.get_markersize() >= 3, (l.get_label(), l.get_marker())
        report.append(" ; ".join(t.get_text() for t in ax.get_legend().get_texts()))
    return saved(fig, path, *a, **k)
Figure.savefig = savefig
sys.argv = [script, *roots, "--out", out]
runpy.run_path(script, run_name="__main__")
print("LABELS", " || ".join(report))
P
}
png() { [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "$1 is not a PNG"; }

# A plain run folder (what `otql train --out DIR` writes), one evaluation: plot.py DIR.
run "$tmp/plain" 0 pointmaze-medium-task1 flow_bc 0.25
out=$(check_plot "$tmp/p1" "$tmp/plain") || fail "plot.py on a plain run folder: $out"
echo "$out"
grep -qx "$tmp/p1/pointmaze-medium-task1.png" <<<"$out" || fail "no pointmaze-medium-task1.png named"
png "$tmp/p1/pointmaze-medium-task1.png"
grep -q "LABELS flow_bc (1 seed)" <<<"$out" || fail "label of the plain run"

# The folder above a sweep: tasks and agents from the layout below it, seeds counted, variants kept.
run "$tmp/all/sw/t1/a/seed0" 0 t1 a 0.1 0.2
run "$tmp/all/sw/t1/a/seed1" 1 t1 a 0.3 0.4
run "$tmp/all/sw/t1/a/lr=1/seed0" 0 t1 a 0.5 0.6
run "$tmp/all/runA" 0 t1 b 0.1 0.1
run "$tmp/all/runB" 0 t1 b 0.2 0.2   # the same seed again: 1 seed, 2 runs
mkdir -p "$tmp/all/collect-x"; echo '{"path": "x.h5", "transitions": 40}' >"$tmp/all/collect-x/summary.json"
out=$(check_plot "$tmp/p2" "$tmp/all") || fail "plot.py above a sweep: $out"
echo "$out"
[ "$(ls "$tmp/p2")" = t1.png ] || fail "one figure t1.png expected, got: $(ls "$tmp/p2")"
png "$tmp/p2/t1.png"
grep -q "LABELS a (2 seeds) ; a/lr=1 (1 seed) ; b (1 seed, 2 runs)" <<<"$out" || fail "labels above a sweep"

# --x env_steps: an offline run beside online ones (an online run's base policy) has no
# environment steps; it is left out rather than cutting every curve at 0.
run "$tmp/env/t2/base/seed0" 0 t2 base 0.1
run "$tmp/env/t2/on/seed0" 0 t2 on 0.3 0.5
sed -i 's/^\([0-9]*\),0,/\1,\1,/' "$tmp/env/t2/on/seed0/eval.csv"   # env_steps = step
out=$(check_plot "$tmp/p5" --x env_steps "$tmp/env" 2>"$tmp/err5") || fail "plot.py --x env_steps: $out"
grep -q "LABELS on (1 seed)$" <<<"$out" || fail "--x env_steps: the offline run is not left out: $out"
grep -q "no environment steps, left out" "$tmp/err5" || fail "--x env_steps: no note for the offline run"

# Nothing to plot: exit 1 with a message.
mkdir -p "$tmp/empty"
if "$py" "$src/scripts/plot.py" "$tmp/empty" --out "$tmp/p3" 2>"$tmp/err"; then fail "plot.py on an empty folder exited 0"; fi
grep -q "no eval.csv found" "$tmp/err" || fail "no message for an empty folder"

# The moons figure: ticks on the axes, a legend on the figure.
"$py" - "$tmp/samples.h5" <<'P'
import sys
import h5py
import numpy as np
rng = np.random.default_rng(0)
with h5py.File(sys.argv[1], "w") as f:
    f["circles"] = np.array([[1.2, 0, 0.8], [-1.2, 0, 0.8]])
    f["theta"] = np.array([0.5])
    for e in ("inside", "outside"):
        for m in ("icfm", "otcfm", "ewfm", "wcot"):
            for n in (1, 2):
                f[f"{e}/{m}/nfe{n}"] = rng.normal(size=(50, 2))
        f[f"{e}/reference_tilted"] = rng.normal(size=(50, 2))
P
"$py" - "$src/scripts/plot_moons.py" "$tmp/samples.h5" "$tmp/moons" <<'P'
import runpy, sys
import matplotlib
matplotlib.use("Agg")
from matplotlib.figure import Figure
saved = Figure.savefig
def savefig(fig, path, *a, **k):
    assert fig.legends and fig.legends[0].get_texts(), "moons figure without a legend"
    for ax in fig.axes:
        assert len(ax.get_xticks()) >= 3 and len(ax.get_yticks()) >= 3, "moons axes without ticks"
    bottom = [ax for ax in fig.axes if ax.get_subplotspec().is_last_row()]
    assert all(t.get_text() for t in bottom[0].get_xticklabels()), "no tick labels on the bottom row"
    return saved(fig, path, *a, **k)
Figure.savefig = savefig
script, *args = sys.argv[1:]
sys.argv = [script, *args]
runpy.run_path(script, run_name="__main__")
P
for e in inside outside; do png "$tmp/moons/moons_$e.png"; done

if [ -z "$otql" ]; then echo "plot: ok (no otql binary given: no real run)"; exit 0; fi
# A real `otql train --out DIR` run: two gradient steps, one evaluation of one episode.
"$otql" collect --config "$src/configs/pointmaze/collect_medium.yaml" --out "$tmp/collect" \
  episodes=2 episode_steps=20 path="$tmp/m.h5" >/dev/null 2>&1 || fail "collect"
"$otql" train --config "$src/configs/pointmaze/medium_flow_bc.yaml" --out "$tmp/train" dataset.path="$tmp/m.h5" \
  runner.steps=2 runner.eval_every=2 runner.eval_episodes=1 runner.checkpoint_every=2 runner.log_every=1 \
  runner.batch=8 threads=1 >/dev/null 2>&1 || fail "train"
out=$(check_plot "$tmp/p4" "$tmp/train") || fail "plot.py on a real train folder: $out"
echo "$out"
png "$tmp/p4/pointmaze-medium-task1.png"
grep -q "LABELS flow_bc (1 seed)" <<<"$out" || fail "label of the real run"
# --csv metrics: any metrics.csv column, one figure per task and column.
/usr/bin/python3 "$src/scripts/plot.py" "$tmp/train" --csv metrics --metric steps_per_s --out "$tmp/p5" >/dev/null 2>&1 ||
  fail "plot.py --csv metrics"
png "$tmp/p5/pointmaze-medium-task1-steps_per_s.png"
/usr/bin/python3 "$src/scripts/plot.py" "$tmp/train" --csv metrics --metric no_such_column --out "$tmp/p6" >/dev/null 2>&1 &&
  fail "plot.py --csv metrics accepted a column metrics.csv does not have"
echo "plot: ok"
