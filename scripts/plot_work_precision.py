#!/usr/bin/env python3
"""Work-precision diagram of the default coupled case from the table that `cargo bench --bench
work_precision` prints (saved in docs/figures/work_precision.md): error of p_mid and u_mid of the
periodic last beat against the reference, against the wall time of the whole run (to the periodic
state and the recorded beat). Fixed grids as one line per n, error-controlled runs and the
`--accuracy` settings as markers.
usage: plot_work_precision.py [docs/figures/work_precision.md] [docs/figures/work_precision.png]"""

import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

src = sys.argv[1] if len(sys.argv) > 1 else "docs/figures/work_precision.md"
out = sys.argv[2] if len(sys.argv) > 2 else "docs/figures/work_precision.png"
fixed, controlled, accuracy = {}, [], []
with open(src) as f:
    lines = f.readlines()
for line in lines:
    cells = [c.strip() for c in line.strip().strip("|").split("|")]
    if len(cells) < 9 or not re.match(r"[0-9.]+e-?[0-9]+", cells[1]):
        continue
    label, p, u, wall = cells[0], float(cells[1]), float(cells[3]), float(cells[7])
    if label.startswith("--accuracy"):
        accuracy.append((label.split(" (")[0], wall, p, u))
    elif "rtol" in label:
        controlled.append((label, wall, p, u))
    else:
        n = int(re.search(r"n = (\d+)", label).group(1))
        fixed.setdefault(n, []).append((wall, p, u))

fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharex=True)
for ax, k, name in [(axes[0], 1, "p_mid"), (axes[1], 2, "u_mid")]:
    for n, rows in sorted(fixed.items()):
        rows.sort()
        ax.loglog([r[0] for r in rows], [r[k] for r in rows], "o-", label=f"fixed, n = {n} (dt = H)")
    if controlled:
        ax.loglog(
            [r[1] for r in controlled],
            [r[k + 1] for r in controlled],
            "s",
            mfc="none",
            color="k",
            label="error-controlled (rtol), H = 0.5-1 ms",
        )
    for lab, wall, p, u in accuracy:
        ax.loglog([wall], [p if k == 1 else u], "*", ms=13, color="crimson")
        ax.annotate(
            lab.replace("--accuracy ", ""),
            (wall, p if k == 1 else u),
            textcoords="offset points",
            xytext=(6, -10),
            fontsize=8,
            color="crimson",
        )
    ax.set_xlabel("wall time of the run to its periodic state and one beat (s)")
    ax.set_ylabel(f"max |{name} - reference| / peak-to-peak")
    ax.set_title(f"{name}: periodic last beat")
    ax.grid(True, which="both", alpha=0.3)
axes[0].plot([], [], "*", color="crimson", ms=13, label="cosim run --accuracy TOL")
axes[0].legend(fontsize=7)
fig.suptitle("Work-precision, Circulation0D + Artery1D (default parameters); reference n = 1600, dt = 2.5e-5 s")
fig.tight_layout()
fig.savefig(out, dpi=110)
print(f"wrote {out}")
