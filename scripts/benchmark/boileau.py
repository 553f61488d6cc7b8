#!/usr/bin/env python3
"""The Boileau et al. 2015 benchmark (../shared/benchmarks/boileau2015/, docs/benchmark.md).

    boileau.py CASE --out DIR [--refine F] [--dt DT] [--tol TOL] [--alpha A] [--no-plot]

CASE: single_pulse, cca, uta, aortic_bifurcation. Builds the network file of the case from
cases.json (tube law, inflow from the supplement's Fourier series, Windkessel outlets, junction),
runs `network` (src/bin/network.rs) to the periodic state, and writes, on the reference time base of
the benchmark (t_ref = 0, 0.001, ... < T):
  cca, uta: DIR/mid.csv, header t_ref,P,Q,dr,dP (SI; dP = P(0) - P(L));
  aortic_bifurcation: DIR/aorta_mid.csv, DIR/junction.csv, DIR/iliac_mid.csv, header t_ref,P,Q,dr;
  single_pulse: DIR/crest.csv (the crest checks of the paper's Eq. 15) and DIR/profiles.csv.
Also DIR/summary.json (grid, dt, periods, wall time, the error measures of the paper's Eqs. 10-13
against the references that exist: 3D and FVM for the CCA) and DIR/*.png (waveforms beside the
references). The UTA and bifurcation references are kept back from this repository: their curves
are written for an independent check, with no error measure.
"""

import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
from units import MMHG

BENCH = os.environ.get("BOILEAU_DIR", os.path.join(ROOT, "..", "shared", "benchmarks", "boileau2015"))

# The default grids (cells a vessel) and time steps: the coarsest that meet the case's targets,
# measured in docs/benchmark.md (the CCA's grid convergence: halving both moves its errors by less
# than 0.02 percentage points).
GRIDS = {
    "cca": {"dx": 0.126 / 32, "dt": 5e-4},
    "uta": {"dx": 0.24137 / 24, "dt": 5e-4},
    "aortic_bifurcation": {"dx": 0.086 / 12, "dt": 5e-4},
    "single_pulse": {"dx": 1e-3, "dt": 1e-4},
}


def read_json(path):
    with open(path) as f:
        return json.load(f)


def write_json(obj, path):
    with open(path, "w") as f:
        json.dump(obj, f, indent=1)


def parse_fourier(path):
    """The supplement's inflow formula SCALE*(MEAN + sum a sin(2k PI t/T + phi)) [ml/s], T = ..."""
    with open(path) as f:
        text = f.read()
    m = re.match(r"\s*([0-9.eE+-]+)\*\((.*)\)\s*\[ml/s\],\s*T\s*=\s*([0-9.]+)", text.strip().replace("\n", " "))
    if not m:
        raise SystemExit(f"boileau: cannot read the inflow formula in {path}")
    scale, body, period = float(m.group(1)), m.group(2), float(m.group(3))
    num = r"[0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?"
    mean = float(re.match(rf"\s*({num})", body).group(1))
    harmonics = []
    for sign, amp, k2, phase in re.findall(rf"([+-])\s*({num})\*sin\((\d+)\*PI\*t/T([+-]{num})?\)", body):
        a = float(amp) * (-1.0 if sign == "-" else 1.0)
        harmonics.append([int(k2) / 2.0, a, float(phase or 0.0)])
    return {"fourier": {"period": period, "mean": mean, "harmonics": harmonics, "scale": scale * 1e-6}}, period


def n_cells(length, dx, refine):
    return max(4, round(length / dx * refine))


def build(case, refine, dt, alpha, mu_override=None, uta_inflow="carried"):
    cases = read_json(os.path.join(BENCH, "cases.json"))
    c = cases[case]
    g = GRIDS[case]
    dt = dt or g["dt"] / refine
    if case == "single_pulse":
        mu = c["mu_Pa_s"]["inviscid"] if mu_override is None else mu_override
        r0, rho = c["r0_m"], c["rho_kg_m3"]
        k = 4.0 / 3.0 * c["E_Pa"] * c["h_m"] / r0**2
        c0 = math.sqrt(k * r0 / (2 * rho))
        zc = rho * c0 / (math.pi * r0**2)
        vessel = {
            "name": "vessel",
            "L": c["L_m"],
            "r_d": r0,
            "E": c["E_Pa"],
            "h": c["h_m"],
            "n_cells": n_cells(c["L_m"], g["dx"], refine),
            # non-reflecting outlet: the characteristic impedance rho c0/A0 (reflection 0 for
            # small waves)
            "windkessel": {"R1": zc, "C": 0.0, "R2": 0.0, "p_out": 0.0},
        }
        spec = {
            "rho": rho,
            "mu": mu,
            "zeta": c["zeta"],
            "alpha": alpha,
            "p_dia": c["Pd_Pa"],
            "dt": dt,
            "inflow": {"gaussian": {"peak": 1e-6, "t0": 0.05, "rate": 1e4}},
            "vessels": [vessel],
        }
        return spec, None, c
    inflow, period = parse_fourier(os.path.join(BENCH, case, "inflow_formula.txt"))
    if case == "uta" and uta_inflow == "carried":
        # the flow the 3D solution and the six codes carried: the series scaled by
        # pi 0.0126^2 1e6/500 (102.83 ml/s against the formula's 103.085; README of the benchmark)
        inflow["fourier"]["scale"] *= math.pi * 0.0126**2 * 1e6 / 500.0
    vessels = []
    base = {v["name"]: v for v in c["vessels"]}
    for v in c["vessels"]:
        if "same_as" in v:
            v = dict(base[v["same_as"]], name=v["name"])
        out = {
            "name": v["name"],
            "L": v["L_m"],
            "r_d": v["rd_m"],
            "E": v["E_Pa"],
            "h": v["h_m"],
            "n_cells": n_cells(v["L_m"], g["dx"], refine),
        }
        if "daughters" in v:
            out["daughters"] = v["daughters"]
        if "windkessel" in v:
            w = v["windkessel"]
            out["windkessel"] = {"R1": w["R1_Pa_s_m3"], "C": w["C_m3_Pa"], "R2": w["R2_Pa_s_m3"], "p_out": w["Pout_Pa"]}
        vessels.append(out)
    spec = {
        "rho": c["rho_kg_m3"],
        "mu": c["mu_Pa_s"],
        "zeta": c["zeta"],
        "alpha": alpha,
        "p_dia": c["Pd_Pa"],
        "dt": dt,
        "inflow": inflow,
        "vessels": vessels,
    }
    return spec, period, c


def network_binary():
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    exe = os.path.join(target, "release", "network")
    if os.environ.get("BOILEAU_NO_BUILD") != "1":
        subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "network"], cwd=ROOT, check=True)
    return exe


def run_network(spec, out_dir, args_extra):
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, "network.json")
    write_json(spec, path)
    csv_path = os.path.join(out_dir, "run.csv")
    p = subprocess.run([network_binary(), path, "--out", csv_path, *args_extra], capture_output=True, text=True, check=False)
    if p.returncode != 0:
        raise SystemExit(f"boileau: network failed: {p.stderr.strip()}")
    summary = json.loads(p.stdout)
    data = np.genfromtxt(csv_path, delimiter=",", names=True, deletechars="")
    return data, summary


def on_reference_base(data, period, phi):
    """The last period's values at t = t_start + phi + t_ref (periodic wrap), t_ref = 0, 1 ms, ..."""
    t = data["t"]
    t0 = t[0]
    t_ref = np.arange(0.0, period - 1e-9, 1e-3)
    tt = t0 + np.mod(phi + t_ref, period)
    return t_ref, lambda col: np.interp(tt, t, data[col])


def read_ref(path):
    d = np.genfromtxt(path, delimiter=",", names=True)
    return d["time_s"], d["value"]


def measures(x, ref, kind):
    """The paper's Eqs. 10-13 (per cent): RMS, MAX, SYS, DIAS."""
    if kind == "P":
        e = (x - ref) / ref
        dias = (x.min() - ref.min()) / ref.min()
    else:
        e = (x - ref) / ref.max()
        dias = (x.min() - ref.min()) / ref.max()
    return {
        "RMS": 100 * math.sqrt(np.mean(e**2)),
        "MAX": 100 * np.max(np.abs(e)),
        "SYS": 100 * (x.max() - ref.max()) / ref.max(),
        "DIAS": 100 * dias,
    }


def published():
    with open(os.path.join(BENCH, "published_errors.csv")) as f:
        return list(csv.DictReader(f))


def write_sites(out_dir, name, t_ref, cols):
    with open(os.path.join(out_dir, f"{name}.csv"), "w") as f:
        keys = list(cols)
        f.write(",".join(["t_ref", *keys]) + "\n")
        f.writelines(",".join([f"{t:.3f}"] + [f"{cols[k][i]:.10e}" for k in keys]) + "\n" for i, t in enumerate(t_ref))


def plot(out_dir, name, t_ref, cols, refs, title):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    units = {"P": ("mmHg", 1 / MMHG), "Q": ("ml/s", 1e6), "dr": ("mm", 1e3), "dP": ("mmHg", 1 / MMHG)}
    keys = list(cols)
    fig, axes = plt.subplots(1, len(keys), figsize=(4 * len(keys), 3.2))
    for ax, k in zip(np.atleast_1d(axes), keys):
        u, s = units[k]
        ax.plot(t_ref, cols[k] * s, "k-", lw=1.5, label="this code")
        for lab, style in (("3D", "r--"), ("FVM", "b:")):
            if (k, lab) in refs:
                tr, vr = refs[(k, lab)]
                ax.plot(tr, vr * s, style, lw=1.2, label=lab)
        ax.set_xlabel("t_ref (s)")
        ax.set_ylabel(f"{k} ({u})")
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[0].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, f"{name}.png"), dpi=110)
    plt.close(fig)


def single_pulse(args):
    cases = read_json(os.path.join(BENCH, "cases.json"))
    c = cases["single_pulse"]
    results = {}
    times = [0.1 + 0.2 * k for k in range(8)]
    for label, mu in (("inviscid", 0.0), ("viscous", c["mu_Pa_s"]["viscous"])):
        spec, _, _ = build("single_pulse", args.refine, args.dt, args.alpha, mu_override=mu)
        d = os.path.join(args.out, label)
        prof = os.path.join(d, "profiles.csv")
        os.makedirs(d, exist_ok=True)
        _, summary = run_network(
            spec, d, ["--stop", "1.5", "--every", "100", "--profiles", ",".join(f"{t:.1f}" for t in times), "--profiles-out", prof]
        )
        pr = np.genfromtxt(prof, delimiter=",", names=True, deletechars="")
        results[label] = (pr, summary)
    x = results["inviscid"][0]["x"]
    r0, rho = c["r0_m"], c["rho_kg_m3"]
    k = 4.0 / 3.0 * c["E_Pa"] * c["h_m"] / r0**2
    c0 = math.sqrt(k * r0 / (2 * rho))
    a0 = math.pi * r0**2
    mu = c["mu_Pa_s"]["viscous"]
    rows = []
    for t in times:
        col = f"P_t{t:.1f}"
        pi_, pv = results["inviscid"][0][col], results["viscous"][0][col]
        i, j = int(np.argmax(pi_)), int(np.argmax(pv))
        xc = x[i]
        expected = math.exp(-(c["zeta"] + 2) * math.pi * mu * xc / (rho * c0 * a0))
        rows.append(
            {"t": t, "x_crest": xc, "crest_inviscid": pi_[i], "crest_viscous": pv[j], "ratio": pv[j] / pi_[i], "ratio_eq15": expected}
        )
    first = rows[0]["crest_inviscid"]
    worst_change = max(abs(r["crest_inviscid"] / first - 1) for r in rows) * 100
    worst_ratio = max(abs(r["ratio"] / r["ratio_eq15"] - 1) for r in rows) * 100
    with open(os.path.join(args.out, "crest.csv"), "w") as f:
        f.write("t,x_crest,crest_inviscid,crest_viscous,ratio,ratio_eq15\n")
        keys = ("t", "x_crest", "crest_inviscid", "crest_viscous", "ratio", "ratio_eq15")
        f.writelines(",".join(f"{r[k]:.8e}" for k in keys) + "\n" for r in rows)
    summary = {
        "case": "single_pulse",
        "c0": c0,
        "n_cells": results["inviscid"][1]["n_cells"],
        "dt": results["inviscid"][1]["dt"],
        "wall_s": results["inviscid"][1]["wall_s"] + results["viscous"][1]["wall_s"],
        "crest_change_inviscid_percent": worst_change,
        "crest_ratio_error_percent": worst_ratio,
        "targets": {"crest_change_inviscid_percent <= 0.9": bool(worst_change <= 0.9)},
    }
    write_json(summary, os.path.join(args.out, "summary.json"))
    print(
        f"single_pulse: c0 = {c0:.3f} m/s; inviscid crest changes by at most {worst_change:.3f} % (target 0.9 %);"
        f" viscous/inviscid crest ratio within {worst_ratio:.3f} % of Eq. 15"
    )
    if not args.no_plot:
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt

            fig, ax = plt.subplots(figsize=(8, 3.2))
            for t in times:
                ax.plot(x, results["inviscid"][0][f"P_t{t:.1f}"], "k-", lw=1)
                ax.plot(x, results["viscous"][0][f"P_t{t:.1f}"], "r--", lw=1)
            ax.set_xlabel("x (m)")
            ax.set_ylabel("P (Pa)")
            ax.set_title("single pulse: inviscid (black), viscous (red), t = 0.1, 0.3, ..., 1.5 s", fontsize=10)
            fig.tight_layout()
            fig.savefig(os.path.join(args.out, "single_pulse.png"), dpi=110)
            plt.close(fig)
        except ImportError:
            pass
    return summary


def periodic_case(args):
    case = args.case
    spec, period, c = build(case, args.refine, args.dt, args.alpha, uta_inflow=args.uta_inflow)
    data, summary = run_network(spec, args.out, ["--until-periodic", str(args.tol), "--max-periods", str(args.max_periods)])
    phi = c["reference_t0_inflow_phase_s"]
    t_ref, at = on_reference_base(data, period, phi)
    out = {
        "case": case,
        "n_cells": summary["n_cells"],
        "dt": summary["dt"],
        "periods": summary["periods"],
        "estimated_distance_to_periodic": summary["estimated_distance_to_periodic"],
        "periodic": summary["periodic"],
        "wall_s": summary["wall_s"],
        "wall_s_per_period": summary["wall_s"] / summary["periods"],
        "max_junction_mass_defect": summary["max_junction_mass_defect"],
        "max_junction_pressure_defect": summary["max_junction_pressure_defect"],
        "alpha": args.alpha,
    }
    rd = {v["name"]: v["r_d"] for v in spec["vessels"]}
    if case in ("cca", "uta"):
        v = spec["vessels"][0]["name"]
        cols = {"P": at(f"{v}.P_mid"), "Q": at(f"{v}.Q_mid"), "dr": at(f"{v}.r_mid") - rd[v], "dP": at(f"{v}.P_in") - at(f"{v}.P_out")}
        write_sites(args.out, "mid", t_ref, cols)
        refs = {}
        names = {"P": "P_Pa", "Q": "Q_m3s", "dr": "dr_m", "dP": "dP_Pa"}
        for k, fn in names.items():
            for lab, pre in (("3D", "ref3D_mid_"), ("FVM", "FVM_mid_")):
                p = os.path.join(BENCH, case, pre + fn + ".csv")
                if os.path.exists(p):
                    refs[(k, lab)] = read_ref(p)
        errors = {}
        for (k, lab), (tr, vr) in refs.items():
            if len(tr) != len(t_ref):
                raise SystemExit(f"boileau: reference {k} {lab} has {len(tr)} samples, expected {len(t_ref)}")
            errors.setdefault(lab, {})[k] = measures(cols[k], vr, k)
        out["errors_percent"] = errors
        if not args.no_plot:
            plot(args.out, "mid", t_ref, cols, refs, f"{case} mid-length (n = {summary['n_cells']}, dt = {summary['dt']} s)")
        report(case, out)
    else:
        aorta, iliac = "aorta", "iliac_1"
        sites = {
            "aorta_mid": {"P": at(f"{aorta}.P_mid"), "Q": at(f"{aorta}.Q_mid"), "dr": at(f"{aorta}.r_mid") - rd[aorta]},
            "junction": {"P": at(f"{aorta}.P_out"), "Q": at(f"{aorta}.Q_out"), "dr": at(f"{aorta}.r_out") - rd[aorta]},
            "iliac_mid": {"P": at(f"{iliac}.P_mid"), "Q": at(f"{iliac}.Q_mid"), "dr": at(f"{iliac}.r_mid") - rd[iliac]},
        }
        for name, cols in sites.items():
            write_sites(args.out, name, t_ref, cols)
            if not args.no_plot:
                plot(args.out, name, t_ref, cols, {}, f"aortic bifurcation, {name} (n = {summary['n_cells']}, dt = {summary['dt']} s)")
        print(
            f"{case}: {summary['periods']} periods, periodic to an estimated {summary['estimated_distance_to_periodic']:.1e};"
            f" junction mass defect {summary['max_junction_mass_defect']:.1e} m^3/s, pressure defect"
            f" {summary['max_junction_pressure_defect']:.1e} Pa; {out['wall_s_per_period'] * 1e3:.1f} ms a period"
        )
    write_json(out, os.path.join(args.out, "summary.json"))
    return out


def report(case, out):
    pub = [r for r in published() if r["case"] == case]
    codes = ["DCG", "LCG", "FEM", "FVM", "McC", "STM"]
    print(
        f"{case}: n = {out['n_cells']}, dt = {out['dt']} s, {out['periods']} periods (periodic to an estimated"
        f" {out['estimated_distance_to_periodic']:.1e}), {out['wall_s_per_period'] * 1e3:.1f} ms a period"
    )
    for lab, errs in out.get("errors_percent", {}).items():
        print(f"  against {lab} (per cent):")
        for k in ("P", "Q", "dr", "dP"):
            if k not in errs:
                continue
            e = errs[k]
            line = f"    {k:3s} RMS {e['RMS']:6.2f}  MAX {e['MAX']:6.2f}  SYS {e['SYS']:6.2f}  DIAS {e['DIAS']:6.2f}"
            if lab == "3D":
                rms = [float(r[c]) for r in pub if r["metric"] == "RMS" and r["quantity"] == k for c in codes]
                if rms:
                    line += f"   (six codes RMS {min(rms):.2f} - {max(rms):.2f})"
            print(line)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("case", choices=["single_pulse", "cca", "uta", "aortic_bifurcation"])
    ap.add_argument("--out", required=True)
    ap.add_argument("--refine", type=float, default=1.0, help="grid and time step refined by this factor")
    ap.add_argument("--dt", type=float, default=None, help="time step (s), instead of the default over --refine")
    ap.add_argument("--tol", type=float, default=1e-5, help="periodic state: estimated distance (relative)")
    ap.add_argument("--max-periods", type=int, default=60)
    ap.add_argument("--alpha", type=float, default=1.0, help="momentum-flux coefficient (docs/benchmark.md)")
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument(
        "--uta-inflow",
        choices=["carried", "formula"],
        default="carried",
        help="UTA: the flow the 3D solution and the codes carried (102.83 ml/s, default) or the supplement's formula (103.085 ml/s)",
    )
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    if args.case == "single_pulse":
        single_pulse(args)
    else:
        periodic_case(args)


if __name__ == "__main__":
    main()
