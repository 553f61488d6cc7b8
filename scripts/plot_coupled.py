"""Plots a coupled run written by `cosim run --out FILE.csv`: u, p, R, S at mid-length over the last
two beats (the paper's Fig. 3 layout) and the aortic, ventricular and segment-end pressures.

Usage: python scripts/plot_coupled.py results/coupled.csv results/coupled.png [--period 0.8]
"""

import argparse
import csv

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from units import MMHG


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--period", type=float, default=0.8)
    a = ap.parse_args()
    with open(a.csv) as f:
        header = next(csv.reader(f))
    data = np.loadtxt(a.csv, delimiter=",", skiprows=1, ndmin=2)
    col = {name: data[:, i] for i, name in enumerate(header)}
    t = col["time"]
    keep = t >= t[-1] - 2 * a.period - 1e-9
    tt = t[keep] - t[keep][0]

    def find(suffix):
        for name in header:
            if name.endswith("." + suffix):
                return col[name][keep]
        return None

    panels = [("u_mid", "u (cm/s)", 100.0), ("p_mid", "p (mmHg)", 1 / MMHG), ("R_mid", "R (cm)", 100.0), ("S_mid", "S (cm)", 100.0)]
    fig, ax = plt.subplots(5, 1, figsize=(7, 11), sharex=True)
    for axis, (name, label, scale) in zip(ax, panels):
        y = find(name)
        if y is not None:
            axis.plot(tt, y * scale, "k-")
        axis.set_ylabel(label)
        axis.grid(alpha=0.3)
    for name, style in (("p_ao", "r-"), ("p_lv", "b-"), ("p_u", "k--"), ("p_d", "g:")):
        y = find(name)
        if y is not None:
            ax[4].plot(tt, y / MMHG, style, label=name)
    ax[4].set_ylabel("pressure (mmHg)")
    ax[4].legend(fontsize=8, ncol=4)
    ax[4].grid(alpha=0.3)
    ax[4].set_xlabel("time in the last two beats (s)")
    fig.suptitle(f"Coupled run {a.csv}: mid-length of the segment (paper Fig. 3 layout)")
    fig.tight_layout()
    fig.savefig(a.png, dpi=120)
    print(f"wrote {a.png}")


if __name__ == "__main__":
    main()
