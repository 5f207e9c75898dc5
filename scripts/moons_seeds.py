#!/usr/bin/python3
"""Mean ± std over seeds of `otql toy moons` results: moons_seeds.py RUN_DIR [RUN_DIR ...]

Reads each run's results.csv and prints a Markdown table per (energy, method, NFE).
"""
import csv
import statistics
import sys
from collections import defaultdict

METRICS = ["frac_low", "exact_tilted_frac", "frac_abs_err", "sw_tilted", "gap_to_nfe_max"]


def main(dirs):
    rows = defaultdict(lambda: defaultdict(list))
    for d in dirs:
        with open(f"{d}/results.csv") as fh:
            for r in csv.DictReader(fh):
                key = (r["energy"], r["method"], int(r["nfe"]))
                for m in METRICS:
                    rows[key][m].append(float(r[m]))
    print(f"{len(dirs)} seeds: " + ", ".join(dirs) + "\n")
    print("| energy | method | NFE | " + " | ".join(METRICS) + " |")
    print("|---|---|---:|" + "---:|" * len(METRICS))
    for key in sorted(rows, key=lambda k: (k[0], ["icfm", "otcfm", "ewfm", "wcot"].index(k[1]), k[2])):
        cells = []
        for m in METRICS:
            v = rows[key][m]
            sd = statistics.stdev(v) if len(v) > 1 else 0.0
            cells.append(f"{statistics.mean(v):.3f} ± {sd:.3f}")
        print(f"| {key[0]} | {key[1]} | {key[2]} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit("usage: moons_seeds.py RUN_DIR [RUN_DIR ...]")
    main(sys.argv[1:])
