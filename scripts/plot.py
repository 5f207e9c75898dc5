#!/usr/bin/python3
"""Learning curves per task with seed bands (mean ± std of eval success over seeds), PNG.

  scripts/plot.py runs/pointmaze [--out plots] [--x step|env_steps] [--metric success_rate]
                  [--csv eval|metrics]

Reads every eval.csv (--csv metrics: metrics.csv, the training losses and rates logged every
runner.log_every steps, any of its columns as --metric) under the roots, at any depth: sweep folders (<task>/<agent>[/<variant>]/
seed<k>, the root being the sweep, a folder above it or one run) and plain `otql train --out
DIR` folders alike; runs are grouped as scripts/aggregate groups them (task and agent from
summary.json, else config.yaml, so unfinished runs are drawn too). One figure per task
(<out>/<task>.png), one curve per agent (and variant), a marker at every evaluation, so a run
with a single evaluation shows as a point. Uses Debian's python3-matplotlib.
"""
import argparse
import csv
import importlib.machinery
import importlib.util
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402


def read_eval(path, x, metric):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if rows and (x not in rows[0] or metric not in rows[0]):
        sys.exit(f"plot.py: {path}: no column '{x}' or '{metric}'")
    return [(float(r[x]), float(r[metric])) for r in rows]


def load_aggregate():
    """scripts/aggregate as a module: plots group runs exactly as its table does."""
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "aggregate")
    loader = importlib.machinery.SourceFileLoader("otql_aggregate", path)
    module = importlib.util.module_from_spec(importlib.util.spec_from_loader(loader.name, loader))
    loader.exec_module(module)
    return module


def read_summary(run):
    try:
        with open(os.path.join(run, "summary.json")) as f:
            s = json.load(f)
        return s if isinstance(s, dict) else {}
    except (OSError, ValueError):
        return {}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("roots", nargs="+")
    ap.add_argument("--out", default="plots")
    ap.add_argument("--x", default="step", choices=["step", "env_steps"])
    ap.add_argument("--metric", default=None, help="a column of the CSV (default: success_rate of eval.csv)")
    ap.add_argument("--csv", default="eval", choices=["eval", "metrics"], help="eval.csv (default) or metrics.csv")
    args = ap.parse_args()
    if args.metric is None:
        if args.csv == "metrics":
            sys.exit("plot.py: --csv metrics needs --metric COLUMN (a column of metrics.csv, e.g. critic_loss)")
        args.metric = "success_rate"
    csv_name = args.csv + ".csv"

    aggregate = load_aggregate()
    curves, seen, seeds_of = {}, set(), {}  # task -> label -> [run curves]; (task, label) -> seeds
    for root in args.roots:
        if not os.path.isdir(root):
            sys.exit(f"plot.py: {root}: not a directory")
        for dirpath, dirnames, filenames in os.walk(root):
            dirnames[:] = sorted(d for d in dirnames if d != "checkpoints" and not d.startswith("."))
            if csv_name not in filenames or os.path.realpath(dirpath) in seen:
                continue
            seen.add(os.path.realpath(dirpath))
            task, agent, variant, seed = aggregate.run_identity(dirpath, root, read_summary(dirpath))
            label = agent + (f"/{variant}" if variant else "")
            curve = read_eval(os.path.join(dirpath, csv_name), args.x, args.metric)
            if curve and args.x == "env_steps" and curve[-1][0] == 0:
                # An offline run (an online run's base policy) has no environment steps: on this
                # axis it is a point at 0, and cutting every curve at its end would erase them all.
                print(f"plot.py: {dirpath}: no environment steps, left out of the env_steps plot", file=sys.stderr)
                continue
            if curve:
                curves.setdefault(task, {}).setdefault(label, []).append(curve)
                seeds_of.setdefault((task, label), set()).add(seed if seed is not None else dirpath)
    if not curves:
        sys.exit(f"plot.py: no {csv_name} found under " + ", ".join(args.roots))
    os.makedirs(args.out, exist_ok=True)
    for task, by_label in sorted(curves.items()):
        fig, ax = plt.subplots(figsize=(6, 4))
        # Equal steps: every curve of a task is cut at the step the shortest one reached, so
        # that no agent is shown further along than another.
        x_end = min(c[-1][0] for seeds in by_label.values() for c in seeds)
        if any(c[-1][0] > x_end for seeds in by_label.values() for c in seeds):
            print(f"plot.py: {task}: curves cut at {args.x} {x_end:g} (the shortest run)", file=sys.stderr)
        for label, seeds in sorted(by_label.items()):
            seeds = [[p for p in c if p[0] <= x_end] for c in seeds]
            n = min(len(c) for c in seeds)  # seeds evaluated at the same steps; cut to the shortest
            xs = [seeds[0][i][0] for i in range(n)]
            ys = [[c[i][1] for c in seeds] for i in range(n)]
            m = [sum(v) / len(v) for v in ys]
            sd = [(sum((y - mu) ** 2 for y in v) / max(len(v) - 1, 1)) ** 0.5 for v, mu in zip(ys, m)]
            k = len(seeds_of[(task, label)])
            runs = f", {len(seeds)} runs" if len(seeds) > k else ""
            ax.plot(xs, m, marker="o", markersize=5, label=f"{label} ({k} seed{'s' if k > 1 else ''}{runs})")
            ax.fill_between(xs, [a - b for a, b in zip(m, sd)], [a + b for a, b in zip(m, sd)], alpha=0.2)
        ax.set_title(task)
        ax.set_xlabel("gradient steps" if args.x == "step" else "environment steps")
        ax.set_ylabel(args.metric.replace("_", " "))
        ax.set_ylim(-0.05, 1.05) if args.metric == "success_rate" else None
        xs_all = {p[0] for seeds in by_label.values() for c in seeds for p in c if p[0] <= x_end}
        if len(xs_all) == 1:  # one evaluation: a point in the middle, not at an axis of zero width
            x0 = xs_all.pop()
            ax.set_xlim(x0 - max(abs(x0) / 2, 1), x0 + max(abs(x0) / 2, 1))
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = os.path.join(args.out, f"{task}.png" if args.csv == "eval" else f"{task}-{args.metric}.png")
        tmp = path + ".tmp.png"
        fig.savefig(tmp, dpi=120)
        os.replace(tmp, path)
        plt.close(fig)
        print(path)


if __name__ == "__main__":
    main()
