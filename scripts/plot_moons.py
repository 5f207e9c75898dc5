#!/usr/bin/python3
"""Plots `otql toy moons` samples (samples.h5) like the OTQL paper's Fig. 2.

One PNG per energy setting: rows are methods (plus the exact tilted reference), columns are the
NFE values evaluated; circles mark the energy regions. Uses Debian's python3-matplotlib/-h5py.
"""
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

METHODS = [("icfm", "I-CFM"), ("otcfm", "OT-CFM"), ("ewfm", "EWFM"), ("wcot", "wCOT-CFM")]


def main(path, out_dir):
    with h5py.File(path, "r") as f:
        circles = f["circles"][:]
        theta = float(f["theta"][0])
        for energy in [k for k in ("inside", "outside") if k in f]:
            g = f[energy]
            nfes = sorted(int(k[3:]) for k in g["wcot"].keys())
            fig, axes = plt.subplots(len(METHODS) + 1, len(nfes), figsize=(2.6 * len(nfes), 2.6 * (len(METHODS) + 1)),
                                     squeeze=False)
            for r, (key, name) in enumerate(METHODS + [("reference_tilted", "tilted target")]):
                for c, nfe in enumerate(nfes):
                    ax = axes[r][c]
                    x = g[key][:] if key == "reference_tilted" else g[key][f"nfe{nfe}"][:]
                    ax.scatter(x[:, 0], x[:, 1], s=1.5, alpha=0.5, color="C0" if r < len(METHODS) else "C3")
                    for cx, cy, cr in circles:
                        ax.add_patch(plt.Circle((cx, cy), cr, fill=False, color="k", lw=0.8, ls="--"))
                    ax.set_xlim(-3.2, 3.2)
                    ax.set_ylim(-3.2, 3.2)
                    ax.set_aspect("equal")
                    ax.set_xticks([])
                    ax.set_yticks([])
                    if r == 0:
                        ax.set_title(f"NFE {nfe}" if key != "reference_tilted" else "")
                    if c == 0:
                        ax.set_ylabel(name)
            high = "inside" if energy == "inside" else "outside"
            fig.suptitle(f"tilted two moons, θ = {theta:.2f} rad, E = 1 {high} the circles")
            fig.tight_layout()
            out = f"{out_dir}/moons_{energy}.png"
            fig.savefig(out, dpi=110)
            plt.close(fig)
            print(f"wrote {out}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: plot_moons.py SAMPLES.h5 OUT_DIR")
    main(sys.argv[1], sys.argv[2])
