#!/usr/bin/python3
"""Learning curves per task with seed bands (mean ± std of eval success over seeds), PNG.

  scripts/plot.py runs/pointmaze [--out plots] [--x step|env_steps] [--metric success_rate]

Reads every eval.csv under the roots: the sweep layout <task>/<agent>[/<variant>]/seed<k>, or
any `otql train --out DIR` folder (task and agent then come from its summary.json or
config.yaml); one figure per task, one curve per agent (and variant), a marker at every
evaluation. Uses Debian's python3-matplotlib.
"""
import argparse
import csv
import json
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_eval(path, x, metric):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if rows and (x not in rows[0] or metric not in rows[0]):
        sys.exit(f"plot.py: {path}: no column '{x}' or '{metric}'")
    return [(float(r[x]), float(r[metric])) for r in rows]


def task_agent(run):
    """(task, agent) of a run folder outside the sweep layout, from summary.json or config.yaml."""
    try:
        with open(os.path.join(run, "summary.json")) as f:
            s = json.load(f)
        return s["task"], s["agent"]
    except (OSError, ValueError, KeyError, TypeError):
        pass
    task = agent = None
    try:
        section = ""
        with open(os.path.join(run, "config.yaml")) as f:
            for line in f:
                if re.match(r"^\w", line):
                    section = line.split(":")[0]
                m = re.match(r"^task:\s*(\S+)", line)
                if m:
                    task = m.group(1)
                m = re.match(r"^\s+name:\s*(\S+)", line)
                if m and section == "agent":
                    agent = m.group(1)
    except OSError:
        pass
    return task or "task", agent or os.path.basename(os.path.abspath(run))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("roots", nargs="+")
    ap.add_argument("--out", default="plots")
    ap.add_argument("--x", default="step", choices=["step", "env_steps"])
    ap.add_argument("--metric", default="success_rate")
    args = ap.parse_args()

    curves = {}  # task -> label -> [seed curves]
    for root in args.roots:
        for dirpath, dirnames, filenames in os.walk(root):
            dirnames[:] = [d for d in dirnames if d != "checkpoints" and not d.startswith(".")]
            if "eval.csv" not in filenames:
                continue
            rel = os.path.relpath(dirpath, root).split(os.sep)
            if len(rel) >= 3 and rel[-1].startswith("seed"):
                task, label = rel[0], "/".join(rel[1:-1])
            else:  # a plain run folder: one curve per (task, agent)
                task, label = task_agent(dirpath)
            curve = read_eval(os.path.join(dirpath, "eval.csv"), args.x, args.metric)
            if curve:
                curves.setdefault(task, {}).setdefault(label, []).append(curve)
    if not curves:
        sys.exit("plot.py: no eval.csv found under " + ", ".join(args.roots))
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
            ax.plot(xs, m, marker="o", markersize=3, label=f"{label} ({len(seeds)} seed{'s' if len(seeds) > 1 else ''})")
            ax.fill_between(xs, [a - b for a, b in zip(m, sd)], [a + b for a, b in zip(m, sd)], alpha=0.2)
        ax.set_title(task)
        ax.set_xlabel("gradient steps" if args.x == "step" else "environment steps")
        ax.set_ylabel(args.metric.replace("_", " "))
        ax.set_ylim(-0.05, 1.05) if args.metric == "success_rate" else None
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = os.path.join(args.out, f"{task}.png")
        tmp = path + ".tmp.png"
        fig.savefig(tmp, dpi=120)
        os.replace(tmp, path)
        plt.close(fig)
        print(path)


if __name__ == "__main__":
    main()
