#!/usr/bin/python3
"""A strip of rendered frames of one successful and one failed episode (PNG), from pixel datasets.

  scripts/frames_strip.py OUT.png DATASET.h5 [DATASET.h5 ...] [--frames 8] [--camera front] [--scale 4]

Searches the datasets' episodes in order (episode_ends) for the first one that reaches a success
(terminals) and the first one that does not, and draws --frames evenly spaced frames of each
(the first and the last included), one row per episode, titled with the file, the episode and
its length. Works on any dataset with frames: `otql collect ... obs_mode=pixels`, the rollouts
`runner.rounds.save_rollouts` writes, the episodes `otql serve` stores. Exit 1 when no success
or no failure is found (the message says which), 2 for bad arguments or files.
Uses Debian's python3-h5py and python3-matplotlib.
"""
import argparse
import os
import sys

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def episodes(path, camera):
    """(file, index, frames [T, S, S, 3], success) of every episode of one dataset."""
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        sys.exit(f"frames_strip.py: {path}: not an HDF5 dataset ({e})")
    with f:
        for key in ("episode_ends", "terminals", f"images/{camera}"):
            if key not in f:
                sys.exit(f"frames_strip.py: {path}: no '{key}' (a pixel dataset with rewards is needed)")
        ends = np.asarray(f["episode_ends"][:]).astype(bool)
        terminals = np.asarray(f["terminals"][:]).astype(bool)
        images = f[f"images/{camera}"]
        start = 0
        for k, end in enumerate(np.flatnonzero(ends)):
            yield path, k, np.asarray(images[start:end + 1]), bool(terminals[start:end + 1].any())
            start = end + 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("datasets", nargs="+")
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--camera", default="front")
    ap.add_argument("--scale", type=float, default=1.2, help="inches per frame")
    a = ap.parse_args()
    if a.frames < 2:
        sys.exit("frames_strip.py: --frames: at least 2")
    for p in a.datasets:
        if not os.path.isfile(p):
            sys.exit(f"frames_strip.py: {p}: no such file")
    found = {}
    for p in a.datasets:
        for ep in episodes(p, a.camera):
            found.setdefault(ep[3], ep)
        if len(found) == 2:
            break
    missing = [name for ok, name in ((True, "successful"), (False, "failed")) if ok not in found]
    if missing:
        print(f"frames_strip.py: no {' and no '.join(missing)} episode in {', '.join(a.datasets)}", file=sys.stderr)
        return 1
    fig, axes = plt.subplots(2, a.frames, figsize=(a.scale * a.frames, a.scale * 2 + 0.6), squeeze=False)
    for row, ok in enumerate((True, False)):
        path, k, frames, _ = found[ok]
        T = len(frames)
        picks = np.unique(np.linspace(0, T - 1, a.frames).round().astype(int))
        for col in range(a.frames):
            ax = axes[row][col]
            ax.axis("off")
            if col < len(picks):
                ax.imshow(frames[picks[col]], interpolation="nearest")
                ax.set_title(f"t={picks[col]}", fontsize=7)
        axes[row][0].text(-0.1, 0.5, "success" if ok else "failure", transform=axes[row][0].transAxes, rotation=90,
                          va="center", ha="right", fontsize=9)
        fig.text(0.5, 1 - (row * 0.5) - 0.01, f"{os.path.basename(path)}, episode {k}, {T} steps, "
                 f"{'success' if ok else 'no success'}", ha="center", va="top", fontsize=8)
    fig.tight_layout(rect=(0.02, 0, 1, 0.95), h_pad=2.0)
    out_dir = os.path.dirname(os.path.abspath(a.out))
    os.makedirs(out_dir, exist_ok=True)
    tmp = a.out + ".tmp.png"
    fig.savefig(tmp, dpi=100)
    os.replace(tmp, a.out)
    for ok in (True, False):
        path, k, frames, _ = found[ok]
        print(f"{'success' if ok else 'failure'}: {path} episode {k} ({len(frames)} steps)")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
