"""Reproduces the numerical experiments of the paper (../shared/DESIGN.md section 7) with the project's FMUs
and the `cosim` master, writing PNG figures and a JSON of measured numbers per figure.

Usage:
  python scripts/paper/experiments.py [fig3 fig4 fig5 fig6 fig7 grid | all] [--small] [--out DIR]
         [--serial | --scheduler tcp://HOST:PORT | --workers N] [--store DIR] [--retry-failed]

Every figure's runs go through the sweep runner (scripts/sweep.py): a Dask LocalCluster with one
worker a core by default, an existing cluster with --scheduler, or one after the other in this
process with --serial (the same results). Finished runs are kept in the results store
(results/sweeps/paper by default, one JSON a run keyed by its content hash), so a re-run only runs
what is missing.

--small runs every experiment on a coarse grid and few beats (the test of the scripts); the
defaults are the paper's resolution (n = 800, dt = 1e-4 s) and 10 beats, which reach periodic
steady state (the beat-to-beat change is printed for every run).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from common import DYN_PER_CM, FMU_DIR, MMHG, RECORD, ROOT, T_C, foot_time, gamma_linear, last_beats

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
import sweep

RHO = 1050.0
R_STAR = 0.008


class Config:
    """Resolution and where the runs go: client None and serial True runs them here, one after the
    other; else on the Dask client's cluster. Both write the same results store."""

    def __init__(self, small: bool, out: pathlib.Path, client=None, serial: bool = False, store=None, retry_failed=False, progress=True):
        self.small = small
        self.out = out
        self.client = client
        self.serial = serial or client is None
        self.store = store or (ROOT / "results" / "sweeps" / "paper")
        self.retry_failed = retry_failed
        self.progress = progress
        self.n = 100 if small else 800
        self.step = 4e-4 if small else 1e-4
        self.beats = 3 if small else 10

    def case(self, measure="mid_stats", partner="Circulation0D", **artery):
        """One run of the segment coupled to `partner` (the 0D side's FMU, instance `circulation`)."""
        s = {"artery.n_cells": artery.pop("n_cells", self.n), "artery.dt_max": artery.pop("dt_max", self.step)}
        step = s["artery.dt_max"]
        s.update({f"artery.{k}": v for k, v in artery.items()})
        c = {"set": s, "stop": self.beats * T_C, "step": step, "measure": measure}
        if partner != "Circulation0D":
            c["fmus"] = {"circulation": str(FMU_DIR / f"{partner}.fmu"), "artery": str(FMU_DIR / "Artery1D.fmu")}
            c["record"] = [r for r in RECORD if r != "circulation.p_ao"]
            # the Windkessel's Q_d = (p_d - P_c)/R_c is algebraic and R_c is below the segment's
            # impedance: an explicit loop through it is unstable (docs/cosim.md), the iterative one solves it
            c["options"] = ["--algorithm", "iterative"]
        return c

    def run(self, cases, desc):
        """The measures of every case (a list of {measure: values}); a failed case stops the figure
        with every failure's cosim message."""
        s = sweep.run_sweep(cases, self.store, self.client, self.serial, self.retry_failed, progress=self.progress, desc=desc)
        c = s.counts
        print(f"{desc}: {c['total']} runs, {c['ran']} run now ({c['failed']} failed), {c['skipped_ok']} from the store", file=sys.stderr)
        return s.measures()

    def save(self, name, fig, summary):
        self.out.mkdir(parents=True, exist_ok=True)
        if fig is not None:
            fig.tight_layout()
            fig.savefig(self.out / f"{name}.png", dpi=120)
            plt.close(fig)
        (self.out / f"{name}.json").write_text(json.dumps(summary, indent=1))
        print(f"== {name}\n{json.dumps(summary, indent=1)}")


mid_stats = sweep.measure_mid_stats  # the "mid_stats" measure of the sweep registry


def series(m):
    """The "last_beats" or "last_beat_mid" measure's columns as numpy arrays."""
    return {k: np.asarray(v) for k, v in m["series"].items()}


def fig3(cfg: Config):
    c0s = [1e5, 2e5, 5e6]
    style = ["-.", "-", "--"]
    runs = cfg.run([cfg.case(["mid_stats", "last_beats"], c0=c0 * DYN_PER_CM) for c0 in c0s], "fig3")
    fig, ax = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
    summary = {}
    for c0, st, m in zip(c0s, style, runs):
        b = series(m["last_beats"])
        t = b["time"] - b["time"][0]
        ax[0].plot(t, b["artery.u_mid"] * 100, st, label=f"c0 = {c0:.0e} dyn/cm")
        ax[1].plot(t, b["artery.p_mid"] / MMHG, st)
        ax[2].plot(t, b["artery.R_mid"] * 100, st)
        ax[3].plot(t, b["artery.S_mid"] * 100, st)
        summary[f"c0={c0:.0e}"] = m["mid_stats"]
    for axis, lab in zip(ax, ["u (cm/s)", "p (mmHg)", "R (cm)", "S (cm)"]):
        axis.set_ylabel(lab)
        axis.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    ax[3].set_xlabel("time in the last two beats (s)")
    fig.suptitle("Mid-length u, p, R, S (paper Fig. 3)")
    cfg.save("fig3", fig, summary)
    return summary


def fig4(cfg: Config):
    c0s = np.logspace(5, 7, 5 if cfg.small else 9)
    runs = cfg.run([cfg.case(c0=float(c0) * DYN_PER_CM) for c0 in c0s], "fig4")
    stats = [m["mid_stats"] for m in runs]
    lam = np.array([s["lambda2_hat"] for s in stats])
    amp = np.array([s["A_hat"] for s in stats])
    summary = {
        "c0_dyn_cm": [float(c) for c in c0s],
        "lambda2_hat": lam.tolist(),
        "A_hat": amp.tolist(),
        "lambda2_drop": float((lam[0] - lam[-1]) / lam[0]),
        "A_drop": float((amp[0] - amp[-1]) / amp[0]),
        "worst_beat_to_beat_change": max(s["beat_to_beat_change"] for s in stats),
    }
    fig, ax = plt.subplots(2, 1, figsize=(6, 6), sharex=True)
    ax[0].semilogx(c0s, lam, "k*-")
    ax[0].set_ylabel("mean stretch (Rmax+Rmin)/(2R*)")
    ax[1].semilogx(c0s, amp, "k*-")
    ax[1].set_ylabel("amplitude (Rmax-R^)/R*")
    ax[1].set_xlabel("c0 (dyn/cm)")
    for a in ax:
        a.grid(alpha=0.3, which="both")
    fig.suptitle(f"Paper Fig. 4: drops {summary['lambda2_drop']:.0%} and {summary['A_drop']:.0%} (paper: 45 % and 95 %)")
    cfg.save("fig4", fig, summary)
    return summary


def prestressed_speed(p, c0, c1=0.38, c2=0.26, c3=0.046, rho=RHO, r_star=R_STAR, l_ratio=1.0):
    """Long-wave speed about the uniform Laplace state at pressure p (docs/artery-linearisation.md)."""
    from linearisation import prestressed_wave_speed

    return prestressed_wave_speed(p, c0, c1, c2, c3, rho, r_star, l_ratio)


def wave_speeds(b, c0):
    """The paper's wave-speed measures on one beat `b` of a run."""
    t, u, p = b["time"], b["artery.u_mid"], b["artery.p_mid"]
    # PU-loop slope (Khir & Parker, dp = rho c du) in early systole: from the foot of the pressure
    # upstroke until u has made 30 % of its rise
    i0 = int(np.argmin(p[: int(np.argmax(p)) + 1]))
    du = u - u[i0]
    i1 = i0 + int(np.argmax(du[i0:] > 0.3 * (u.max() - u[i0])))
    sl = np.polyfit(u[i0 : i1 + 1], p[i0 : i1 + 1], 1)[0] if i1 > i0 + 2 else float("nan")
    L = 0.08
    # foot-to-foot (intersecting tangents) of the pressure, inlet to outlet
    t_in, t_out = foot_time(t, b["circulation.p_u"]), foot_time(t, b["artery.p_d"])
    # flow: inlet to mid-length (the outlet flow is imposed by the 0D side, not a wave measurement)
    t_uin, t_umid = foot_time(t, b["artery.Q_u"]), foot_time(t, b["artery.u_mid"])
    p_mean = float(np.mean(p))
    return {
        "pu_loop_slope_speed_m_s": float(sl / RHO),
        # single-point sum-of-squares estimate over the beat (Davies et al. 2006)
        "sum_of_squares_speed_m_s": float(np.sqrt(np.sum(np.diff(p) ** 2) / np.sum(np.diff(u) ** 2)) / RHO),
        "foot_to_foot_speed_p_m_s": float(L / (t_out - t_in)) if t_out > t_in else float("nan"),
        "foot_to_foot_speed_flow_inlet_to_mid_m_s": float((L / 2) / (t_umid - t_uin)) if t_umid > t_uin else float("nan"),
        "linear_unstressed_speed_m_s": float(gamma_linear(c0)),
        "mean_pressure_mmHg": p_mean / MMHG,
        "prestressed_linear_speed_m_s": float(prestressed_speed(p_mean, c0)),
        "early_systole": (i0, i1),
    }


def fig5(cfg: Config):
    """PU loop and wave speeds at mid-length, c0 = 2e5 dyn/cm: with the closed-loop circulation (the
    paper's system) and with the Windkessel partner, whose outlet (R_c close to the segment's
    characteristic impedance) absorbs the wave, so that the single-point methods see one wave."""
    c0 = 2e5 * DYN_PER_CM
    partners = ["Circulation0D", "Windkessel"]
    runs = cfg.run([cfg.case("last_beats", partner=q, c0=c0) for q in partners], "fig5")
    fig, axes = plt.subplots(1, 2, figsize=(10, 5))
    summary = {}
    for q, m, ax in zip(partners, runs, axes):
        b = last_beats(series(m["last_beats"]), 1)
        w = wave_speeds(b, c0)
        i0, i1 = w.pop("early_systole")
        w["beat_to_beat_change"] = m["last_beats"]["beat_to_beat_change"]
        summary[q] = w
        u, p = b["artery.u_mid"], b["artery.p_mid"]
        ax.plot(u * 100, p / MMHG, "k-")
        ax.plot(u[i0 : i1 + 1] * 100, p[i0 : i1 + 1] / MMHG, "r-", lw=3, label=f"early systole: {w['pu_loop_slope_speed_m_s']:.2f} m/s")
        ax.set_xlabel("u (cm/s)")
        ax.set_ylabel("p (mmHg)")
        ax.legend()
        ax.grid(alpha=0.3)
        ax.set_title(f"partner {q}")
    fig.suptitle("PU loop at mid-length, c0 = 2e5 dyn/cm (paper Fig. 5)")
    cfg.save("fig5", fig, summary)
    return summary


def stent_case(cfg, ratio, c0=2e5 * DYN_PER_CM, measure="mid_stats", **remedy):
    return cfg.case(measure, partner=STENT_PARTNER, c0=c0, c_s=ratio * c0, x_star=0.04, sigma=0.01, **remedy)


def fig6(cfg: Config, remedy: dict):
    ratios = [1, 10, 100, 1000, 5000] if cfg.small else [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 5000]
    runs = cfg.run([stent_case(cfg, q, **remedy) for q in ratios], "fig6")
    st = [m["mid_stats"] for m in runs]
    base = st[0]
    rR = [s["R_max_cm"] / base["R_max_cm"] for s in st]
    rp = [s["p_max_mmHg"] / base["p_max_mmHg"] for s in st]
    summary = {
        "remedy": remedy,
        "partner": STENT_PARTNER,
        "c_s_over_c0": ratios,
        "R_max_ratio": rR,
        "p_max_ratio": rp,
        "worst_beat_to_beat_change": max(s["beat_to_beat_change"] for s in st),
    }
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.semilogx(ratios, rR, "k-", label="R max stented / unstented")
    ax.semilogx(ratios, rp, "k--", label="p max stented / unstented")
    ax.set_xlabel("c_s / c0")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    ax.set_title("Paper Fig. 6 (c0 = 2e5 dyn/cm, sigma = 1 cm)")
    cfg.save("fig6", fig, summary)
    return summary


def fig7(cfg: Config, remedy: dict):
    both = ["mid_stats", "last_beats"]
    runs = cfg.run([stent_case(cfg, 1, measure=both, **remedy), stent_case(cfg, 1000, measure=both, **remedy)], "fig7")
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    summary = {"remedy": remedy, "partner": STENT_PARTNER}
    for m, lab, lw in zip(runs, ["unstented", "c_s = 1000 c0"], [1, 2.5]):
        r = series(m["last_beats"])
        b = r
        t = b["time"] - b["time"][0]
        ax[0].plot(t, b["artery.u_mid"] * 100, lw=lw, label=lab)
        ax[1].plot(t, b["artery.p_mid"] / MMHG, lw=lw)
        b1 = last_beats(r, 1)
        tt = b1["time"]
        crossing = foot_time(tt, b1["artery.p_d"]) - foot_time(tt, b1["circulation.p_u"])
        summary[lab] = {"crossing_time_ms": float(crossing * 1e3), **m["mid_stats"]}
    a, s = summary["unstented"]["crossing_time_ms"], summary["c_s = 1000 c0"]["crossing_time_ms"]
    summary["crossing_time_ratio_unstented_over_stented"] = a / s if s > 0 else float("nan")
    ax[0].set_ylabel("u (cm/s)")
    ax[1].set_ylabel("p (mmHg)")
    ax[1].set_xlabel("time in the last two beats (s)")
    ax[0].legend()
    for x in ax:
        x.grid(alpha=0.3)
    fig.suptitle("Paper Fig. 7: mid-length u and p, stented (bold) and unstented")
    cfg.save("fig7", fig, summary)
    return summary


def grid(cfg: Config):
    ns = [50, 100, 200] if cfg.small else [100, 200, 400, 800, 1600]
    dts = [4e-4, 2e-4] if cfg.small else [4e-4, 2e-4, 1e-4]
    c0 = 2e5 * DYN_PER_CM
    keys = [(n, dt) for n in ns for dt in dts]
    runs = cfg.run([cfg.case("last_beat_mid", c0=c0, n_cells=n, dt_max=dt) for n, dt in keys], "grid")
    ref_key = (ns[-1], dts[-1])
    ref = series(runs[keys.index(ref_key)]["last_beat_mid"])
    tref = ref["time"]
    summary = {"reference": {"n_cells": ref_key[0], "dt": ref_key[1]}, "cases": []}
    for (n, dt), m in zip(keys, runs):
        b = series(m["last_beat_mid"])
        row = {"n_cells": n, "dt": dt, "beat_to_beat_change": m["last_beat_mid"]["beat_to_beat_change"]}
        for name in ("artery.p_mid", "artery.u_mid", "artery.R_mid"):
            y = np.interp(tref, b["time"], b[name])
            row[f"max_rel_diff_{name.split('.')[1]}"] = float(np.max(np.abs(y - ref[name])) / np.max(np.abs(ref[name])))
        summary["cases"].append(row)
    fig, ax = plt.subplots(figsize=(6, 4))
    for dt in dts:
        rows = [c for c in summary["cases"] if c["dt"] == dt and (c["n_cells"], c["dt"]) != ref_key]
        ax.loglog([c["n_cells"] for c in rows], [c["max_rel_diff_p_mid"] for c in rows], "o-", label=f"dt = {dt:g} s")
    ax.set_xlabel("n_cells")
    ax.set_ylabel("max rel. difference of p_mid vs finest")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    ax.set_title("Grid study, Fig. 3 case c0 = 2e5 dyn/cm")
    cfg.save("grid", fig, summary)
    return summary


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("which", nargs="*", default=["all"])
    ap.add_argument("--small", action="store_true", help="coarse grid and 3 beats (test of the scripts)")
    ap.add_argument("--out", default=None, help="output folder (default docs/figures, or results/small with --small)")
    ap.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: one a core)")
    ap.add_argument("--serial", action="store_true", help="run the cases one after the other in this process (no Dask)")
    ap.add_argument("--scheduler", help="an existing Dask scheduler, tcp://HOST:PORT")
    ap.add_argument("--store", default=None, help="results store (default results/sweeps/paper)")
    ap.add_argument("--retry-failed", action="store_true", help="run again the cases the store has as failed")
    a = ap.parse_args()
    out = pathlib.Path(a.out) if a.out else (ROOT / "results" / "small" if a.small else ROOT / "docs" / "figures")
    which = ["fig3", "fig4", "fig5", "fig6", "fig7", "grid"] if "all" in a.which else a.which
    unknown = [w for w in which if w not in FIGURES]
    if unknown:
        ap.error(f"unknown experiment(s) {unknown}: choose from {', '.join(FIGURES)} or all")
    remedy = STENT_REMEDY
    failed = []
    with sweep.sweep_client(a.serial, a.scheduler, a.workers) as client:
        cfg = Config(a.small, out, client, a.serial, a.store, a.retry_failed)
        for w in which:
            try:
                if w in ("fig6", "fig7"):
                    FIGURES[w](cfg, remedy)
                else:
                    FIGURES[w](cfg)
            except sweep.SweepError as e:  # the other figures still run; the failures are in the store
                print(f"== {w}: not made: {e}", file=sys.stderr)
                failed.append(w)
    if failed:
        print(
            f"experiments: {len(failed)} figure(s) not made: {', '.join(failed)} (re-run with --retry-failed after a fix)", file=sys.stderr
        )
        sys.exit(1)


# The stent remedy (docs/artery-numerics.md): an axial prestretch L* = L/1.2 keeps the axial tension
# positive inside the stent (with the paper's L* = L the membrane is compressed there and every
# stented run fails), and a small Kelvin-Voigt wall viscosity eta_w = 1e-4 s damps the growing
# oscillation that a stented segment otherwise develops against the closed-loop circulation
# (section 11). Stented and unstented runs of Figs. 6 and 7 use the same remedy.
STENT_REMEDY: dict = {"L_star": 0.08 / 1.2, "eta_w": 1e-4}
# The 0D side of the stent runs: the paper's closed loop.
STENT_PARTNER = "Circulation0D"
FIGURES = {"fig3": fig3, "fig4": fig4, "fig5": fig5, "fig6": fig6, "fig7": fig7, "grid": grid}

if __name__ == "__main__":
    main()
