"""Reference results of each FMU alone, shipped in its documentation/ (as Reference-FMUs and the
FMI cross-check convention do): docs/reference/<id>.csv and <id>.png, made with fmpy from the built
FMUs in target/fmu. tests/python/test_fmu_docs.py re-runs them and fails when the committed CSV is
not current.

Usage: .venv/bin/python scripts/reference_results.py [--check]  (--check: compare, write nothing)
"""

import os
import pathlib
import sys

import numpy as np
from units import MMHG  # scripts/units.py, next to this script

ROOT = pathlib.Path(__file__).resolve().parents[1]
FMU_DIR = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "fmu"
OUT = ROOT / "docs" / "reference"

# what each reference run is: start values, stop time, output step, recorded outputs
CASES = {
    "Circulation0D": ({"coupled": False}, 8.0, 1e-2, ["p_ao", "p_lv", "V_lv", "p_u", "Q_d"]),
    "Windkessel": ({}, 8.0, 1e-2, ["p_u", "Q_d", "P_c", "Q_p"]),
    "Artery1D": ({"n_cells": 100}, 0.8, 2e-3, ["Q_u", "p_d", "p_mid", "u_mid", "R_mid"]),
    # the default network (Boileau's aortic bifurcation), two periods from rest with the file's inflow
    "Network1D": ({}, 2.2, 1e-3, ["aorta.P_mid", "aorta.Q_mid", "aorta.P_out", "iliac_1.P_mid", "iliac_1.Q_mid"]),
}


def artery_input():
    """One beat of a prescribed inlet pressure (80 + 40 sin^2(pi t/0.3) mmHg in systole, 80 mmHg
    after) and a closed outlet (Q_d = 0): the pulse travels, reflects and rings in the segment."""
    t = np.linspace(0.0, 0.8, 801)
    pulse = np.where(t < 0.3, np.sin(np.pi * t / 0.3) ** 2, 0.0)
    sig = np.zeros(len(t), dtype=[("time", float), ("p_u", float), ("Q_d", float), ("Q_in", float)])
    sig["time"] = t
    sig["p_u"] = (80.0 + 40.0 * pulse) * MMHG
    return sig


def simulate(ident):
    from fmpy import simulate_fmu

    start, stop, step, outputs = CASES[ident]
    extra = {"input": artery_input()} if ident == "Artery1D" else {}
    r = simulate_fmu(str(FMU_DIR / f"{ident}.fmu"), start_values=start, stop_time=stop, output_interval=step, output=outputs, **extra)
    return r, outputs


def write_csv(path, r, outputs):
    cols = ["time", *outputs]
    lines = [",".join(f'"{c}"' for c in cols)]
    for row in r:
        lines.append(",".join(repr(float(row[c])) for c in cols))
    path.write_text("\n".join(lines) + "\n")


def read_csv(path):
    rows = path.read_text().splitlines()
    names = [c.strip('"') for c in rows[0].split(",")]
    data = np.array([[float(x) for x in ln.split(",")] for ln in rows[1:]])
    return names, data


def plot(path, ident, r, outputs):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(outputs), 1, figsize=(7, 1.6 * len(outputs)), sharex=True)
    for ax, name in zip(axes, outputs, strict=True):
        ax.plot(r["time"], r[name], lw=1)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(f"{ident}: reference result (SI units)")
    fig.tight_layout()
    fig.savefig(path, dpi=80, metadata={"Software": None})
    plt.close(fig)


def main(argv):
    check = "--check" in argv
    OUT.mkdir(parents=True, exist_ok=True)
    bad = []
    for ident in CASES:
        r, outputs = simulate(ident)
        csv = OUT / f"{ident}.csv"
        if check:
            names, data = read_csv(csv)
            fresh = np.array([[float(row[c]) for c in names] for row in r])
            if names != ["time", *outputs] or fresh.shape != data.shape or not np.allclose(fresh, data, rtol=1e-9, atol=0):
                bad.append(ident)
            continue
        write_csv(csv, r, outputs)
        plot(OUT / f"{ident}.png", ident, r, outputs)
        print(f"wrote {csv} and {ident}.png ({len(r)} rows)")
    if bad:
        sys.exit(f"reference results out of date: {bad} (run scripts/reference_results.py)")


if __name__ == "__main__":
    main(sys.argv[1:])
