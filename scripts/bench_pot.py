#!/usr/bin/python3
"""Times POT's ot.sinkhorn on the problems `otql bench sinkhorn` wrote, in the same run.

Input: an HDF5 file with groups p0, p1, ... each holding `cost` [B,n,m] and `eps_abs` [B]
(the absolute ε of each problem), and root attributes `tol`, `max_iter`, `repeats`.
Output: CSV rows `problem,pot_time_ms,pot_iters,pot_marginal_err` where the time is the median
over repeats of solving all B problems one after the other (POT has no batched solver for
distinct cost matrices) and the error is the L1 error of the worse marginal of POT's plan,
the same measure otql reports. Uses Debian's python3-pot and python3-h5py.
"""
import csv
import sys
import time
import warnings

import h5py
import numpy as np
import ot


def attr(f, name):
    v = f.attrs[name]
    return v.decode() if isinstance(v, bytes) else v


def main(problems_path, out_path):
    rows = []
    with h5py.File(problems_path, "r") as f:
        for key in sorted(f.keys(), key=lambda k: int(k[1:])):
            g = f[key]
            cost = np.asarray(g["cost"], dtype=np.float64)
            eps = [float(x) for x in g["eps_abs"][:]]
            tol = float(attr(f, "tol"))
            max_iter = int(attr(f, "max_iter"))
            repeats = int(attr(f, "repeats"))
            B, n, m = cost.shape
            a = np.full(n, 1.0 / n)
            b = np.full(m, 1.0 / m)
            times, iters, errs = [], 0, 0.0
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                for r in range(repeats + 1):  # first run is a warm-up
                    t0 = time.perf_counter()
                    plans = []
                    logs = []
                    for k in range(B):
                        P, log = ot.sinkhorn(a, b, cost[k], eps[k], numItermax=max_iter, stopThr=tol, log=True)
                        plans.append(P)
                        logs.append(log)
                    dt = time.perf_counter() - t0
                    if r > 0:
                        times.append(dt)
            iters = max(int(l["niter"]) + 1 for l in logs)
            errs = max(max(np.abs(P.sum(1) - a).sum(), np.abs(P.sum(0) - b).sum()) for P in plans)
            rows.append((int(key[1:]), 1e3 * float(np.median(times)), iters, float(errs)))
    with open(out_path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["problem", "pot_time_ms", "pot_iters", "pot_marginal_err"])
        w.writerows(rows)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: bench_pot.py PROBLEMS.h5 OUT.csv")
    main(sys.argv[1], sys.argv[2])
