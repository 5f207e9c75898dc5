#!/usr/bin/python3
"""Mean ± std over seeds of point-maze runs: pointmaze_table.py [RUNS_DIR]

Reads RUNS_DIR/<maze>-<agent>-s<seed>/summary.json (written by `otql train`, e.g. through
scripts/run_pointmaze.sh) and prints final and best success, steps/s and wall time.
"""
import glob
import json
import os
import re
import statistics
import sys
from collections import defaultdict


def ms(v):
    return f"{statistics.mean(v):.2f} ± {statistics.stdev(v) if len(v) > 1 else 0.0:.2f}"


def main(root):
    groups = defaultdict(list)
    for path in sorted(glob.glob(os.path.join(root, "*-s[0-9]*", "summary.json"))):
        m = re.match(r"(.+)-(flow_bc|otql)-s(\d+)$", os.path.basename(os.path.dirname(path)))
        if m:
            groups[(m.group(1), m.group(2))].append(json.load(open(path)))
    print("| task | agent | seeds | final success | best success | NFE/action | grad steps/s | wall s |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for (maze, agent), runs in sorted(groups.items()):
        final = [r["final"]["success_rate"] for r in runs]
        best = [r["best"]["success_rate"] for r in runs]
        sps = [r["gradient_steps_per_s"] for r in runs]
        wall = [r["wall_time_s"] for r in runs]
        nfe = runs[0]["final"]["nfe_per_action"]
        print(f"| {runs[0]['task']} | {agent} | {len(runs)} | {ms(final)} | {ms(best)} | {nfe:g} | "
              f"{statistics.mean(sps):.1f} | {statistics.mean(wall):.0f} |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "runs")
