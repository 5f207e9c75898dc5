#!/usr/bin/python3
"""Markdown table of `scripts/nfe_eval.sh` CSVs: one row per run, one column per (N, NFE).

    scripts/candidates_table.py runs/manip-candidates/nfe10.csv runs/manip-candidates/nfe2.csv

Cells are success rates of the evaluation (its episodes in the header); an empty num_samples
(the run's own N) is read from the run's config.yaml. Exit 2 on a missing or malformed CSV.
"""
import csv
import os
import re
import sys


def own_samples(run):
    try:
        text = open(os.path.join(run, "config.yaml")).read()
    except OSError:
        return "own"
    m = re.search(r"^\s*num_samples:\s*(\d+)", text, re.M)
    return m.group(1) if m else "own"


def main(paths):
    if not paths:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    cells, runs, cols, episodes = {}, [], [], set()
    for path in paths:
        try:
            rows = list(csv.DictReader(open(path)))
        except OSError as e:
            print(f"candidates_table.py: {path}: {e.strerror}", file=sys.stderr)
            return 2
        for r in rows:
            try:
                run, nfe, success = r["run"], int(r["nfe"]), float(r["success_rate"])
                n = int(r.get("num_samples") or own_samples(run))
                episodes.add(r["episodes"])
            except (KeyError, ValueError) as e:
                print(f"candidates_table.py: {path}: a row lacks run/nfe/success_rate/num_samples ({e})",
                      file=sys.stderr)
                return 2
            if run not in runs:
                runs.append(run)
            if (n, nfe) not in cols:
                cols.append((n, nfe))
            cells[(run, n, nfe)] = success
    cols.sort(key=lambda c: (-c[1], c[0]))
    print(f"| run (success, {'/'.join(sorted(episodes))} episodes) | "
          + " | ".join(f"N {n}, NFE {k}" for n, k in cols) + " |")
    print("|---|" + "---:|" * len(cols))
    for run in runs:
        print(f"| {run} | " + " | ".join(
            f"{cells[(run, n, k)]:.2f}" if (run, n, k) in cells else "—" for n, k in cols) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
