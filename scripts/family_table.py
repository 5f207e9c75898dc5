#!/usr/bin/python3
"""Per-family tables in the paper's Table 1 format from scripts/aggregate's CSV.

  scripts/aggregate runs/manip-offline --csv runs/manip-offline/aggregate.csv
  scripts/family_table.py runs/manip-offline/aggregate.csv [--paper docs/paper-offline.csv] [--md FILE]

One table per task family (cube-double, scene, puzzle-3x3, ...: the task name without its
"-taskK" suffix): a row per task and an "average" row, one column per agent grouped under the
inference-NFE groups of the paper, named in each column header (>= 10: flow_bc, dsrl, qc, ewfm; 1: fql; 2: otql), each
cell the headline of scripts/aggregate (mean over seeds of the last-3-evaluation success) with
its std and seed count; "—" where an agent has no finished run on a task. The average is over
the tasks every agent of that column finished ("n/5" says how many of the family's tasks);
where the agents' task sets differ, a second average over the tasks every agent shown finished
(so that a task run by some agents only does not make their averages incomparable).
The paper's own family means (docs/paper-offline.csv: OGBench's environments, 1M steps) go
in a separate, labelled row. Variants (sweep --vary) are left out. Written atomically.
"""
import argparse
import csv
import math
import os
import re
import sys

GROUPS = [(">= 10", ["flow_bc", "dsrl", "qc", "ewfm"]), ("1", ["fql"]), ("2", ["otql"])]


def read_rows(path):
    try:
        with open(path) as f:
            return list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"family_table: {path}: {e.strerror}")


def read_paper(path):
    out = {}
    if not path:
        return out
    try:
        with open(path) as f:
            lines = [l for l in f if not l.startswith("#")]
    except OSError as e:
        sys.exit(f"family_table: {path}: {e.strerror}")
    for r in csv.DictReader(lines):
        try:
            out[(r["family"], r["agent"])] = float(r["success"])
        except (KeyError, ValueError, TypeError):
            sys.exit(f"family_table: {path}: a row without family, agent and a numeric success: {r}")
    return out


def family_of(task):
    m = re.match(r"^(.*)-task(\d+)$", task)
    return (m.group(1), int(m.group(2))) if m else (task, 0)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", nargs="+")
    ap.add_argument("--paper", default=os.path.join(os.path.dirname(__file__), "..", "docs", "paper-offline.csv"))
    ap.add_argument("--md")
    args = ap.parse_args()
    cells = {}  # (family, task, agent) -> (mean, std, seeds)
    for path in args.csv:
        for r in read_rows(path):
            if r.get("variant") or not r.get("task") or not r.get("agent"):
                continue
            try:
                seeds, mean, std = int(r["seeds"]), float(r["last3_success"]), float(r["last3_std"])
            except (KeyError, ValueError):
                sys.exit(f"family_table: {path}: not scripts/aggregate's CSV (row {r})")
            if seeds == 0 or math.isnan(mean):
                continue
            fam, _ = family_of(r["task"])
            cells[(fam, r["task"], r["agent"])] = (mean, std, seeds)
    if not cells:
        sys.exit("family_table: no finished runs in " + ", ".join(args.csv))
    paper = read_paper(args.paper)
    agents = [a for _, g in GROUPS for a in g]
    out = []
    for fam in sorted({k[0] for k in cells}):
        tasks = sorted({k[1] for k in cells if k[0] == fam}, key=lambda t: family_of(t)[1])
        out.append(f"**{fam}** (success, mean of the last 3 evaluations over seeds; ± std, seeds)\n\n")
        nfe = {a: h for h, g in GROUPS for a in g}
        out.append("| task (inference NFE →) | " + " | ".join(f"{a} (NFE {nfe[a]})" for a in agents) + " |\n")
        out.append("|---|" + "---:|" * len(agents) + "\n")
        for t in tasks:
            row = []
            for a in agents:
                c = cells.get((fam, t, a))
                row.append((f"{c[0]:.2f} ± " + ("n/a" if c[2] == 1 else f"{c[1]:.2f}") + f" ({c[2]})") if c else "—")
            out.append(f"| {t} | " + " | ".join(row) + " |\n")
        avg = []
        for a in agents:
            vals = [cells[(fam, t, a)][0] for t in tasks if (fam, t, a) in cells]
            avg.append(f"{sum(vals) / len(vals):.2f} ({len(vals)}/5)" if vals else "—")
        out.append("| average (tasks run) | " + " | ".join(avg) + " |\n")
        shown = [a for a in agents if any((fam, t, a) in cells for t in tasks)]
        common = [t for t in tasks if all((fam, t, a) in cells for a in shown)]
        if common and len(common) < max(sum((fam, t, a) in cells for t in tasks) for a in shown):
            row = [f"{sum(cells[(fam, t, a)][0] for t in common) / len(common):.2f}" if a in shown else "—" for a in agents]
            k = len(common)
            out.append(f"| average (the {k} task{'s' if k > 1 else ''} every agent shown ran) | " + " | ".join(row) + " |\n")
        if any((fam, a) in paper for a in agents):
            ref = [f"{paper[(fam, a)]:.2f}" if (fam, a) in paper else "—" for a in agents]
            out.append("| paper, 1M steps, OGBench (5-task mean) | " + " | ".join(ref) + " |\n")
        out.append("\n")
    text = "".join(out)
    if args.md:
        tmp = f"{args.md}.tmp.{os.getpid()}"
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, args.md)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
