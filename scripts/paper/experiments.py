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
defaults are the paper's resolution (n = 800, dt = 1e-4 s) and 10 beats for Figs. 3-7, 30 beats for
the grid and time-step study (the beat-to-beat change is in every figure's JSON). The stent figures
run for every wall viscosity of STENT_ETA_W (STENT_REMEDY's is the main one); failed runs are
reported in the JSON (time of failure), not hidden.
"""

from __future__ import annotations

import argparse
import itertools
import json
import pathlib
import re
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from common import COSIM, DYN_PER_CM, FMU_DIR, MMHG, RECORD, ROOT, T_C, foot_time, gamma_linear, last_beats

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
import sweep

RHO = 1050.0
R_STAR = 0.008


class Config:
    """Resolution and where the runs go: client None and serial True runs them here, one after the
    other; else on the Dask client's cluster. Both write the same results store."""

    def __init__(
        self,
        small: bool,
        out: pathlib.Path,
        client=None,
        serial: bool = False,
        store=None,
        retry_failed=False,
        progress=True,
        periodic=None,
        accuracy=None,
    ):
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
        # --periodic TOL: every run starts from the periodic state (cosim run --periodic), and two
        # beats of it are recorded unless a figure asks for more; None: the runs as before
        self.periodic = periodic
        # --accuracy TOL: the grid, step and periodic search `cosim run --accuracy TOL` chooses for
        # the default case (`cosim accuracy TOL`), applied to every run
        if accuracy is not None:
            chosen = json.loads(subprocess.run([str(COSIM), "accuracy", repr(accuracy)], check=True, capture_output=True, text=True).stdout)
            self.n, self.step, self.periodic = chosen["n_cells"], chosen["dt_max"], chosen["periodic"]
            if chosen["rtol"] > 0:
                raise ValueError(f"--accuracy {accuracy}: the chosen setting uses error control, which the experiments do not pass on")
        if self.periodic is not None:
            self.beats = 2
        # wall times differ from run to run: only the full-resolution JSONs carry them
        self.timings = not small

    def case(self, measure="mid_stats", partner="Circulation0D", beats=None, record=None, **artery):
        """One run of the segment coupled to `partner` (the 0D side's FMU, instance `circulation`),
        `beats` beats long (default self.beats), recording `record` (default: common.RECORD). The
        communication step is the segment's dt_max unless `step` is given."""
        s = {"artery.n_cells": artery.pop("n_cells", self.n), "artery.dt_max": artery.pop("dt_max", self.step)}
        step = artery.pop("step", s["artery.dt_max"])  # the communication step: dt_max unless given
        s.update({f"artery.{k}": v for k, v in artery.items()})
        c = {"set": s, "stop": (beats or self.beats) * T_C, "step": step, "measure": measure}
        if partner != "Circulation0D":
            c["fmus"] = {"circulation": str(FMU_DIR / f"{partner}.fmu"), "artery": str(FMU_DIR / "Artery1D.fmu")}
            c["record"] = [r for r in RECORD if r != "circulation.p_ao"]
            # the Windkessel's Q_d = (p_d - P_c)/R_c is algebraic and R_c is below the segment's
            # impedance: an explicit loop through it is unstable (docs/cosim.md), the iterative one solves it
            c["options"] = ["--algorithm", "iterative"]
        if record is not None:
            c["record"] = list(record)
        if self.periodic is not None:
            c["options"] = c.get("options", []) + ["--periodic", repr(self.periodic)]
        return c

    def records(self, cases, desc):
        """The store's records of every case (status, measures or error, meta with the wall time)."""
        s = sweep.run_sweep(cases, self.store, self.client, self.serial, self.retry_failed, progress=self.progress, desc=desc)
        c = s.counts
        print(
            f"{desc}: {c['total']} runs, {c['ran']} run now ({c['failed']} failed), {c['skipped_ok']} from the store"
            f" ({c['skipped_failed']} stored as failed)",
            file=sys.stderr,
        )
        return s

    def run(self, cases, desc):
        """The measures of every case (a list of {measure: values}); a failed case stops the figure
        with every failure's cosim message."""
        return self.records(cases, desc).measures()

    def wall(self, rec):
        """The cosim wall time of a record (s), or None (no timings in --small)."""
        return rec.get("meta", {}).get("cosim_wall_s") if self.timings else None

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


def ringing_peak(b, name="artery.S_mid", f_min=10.0):
    """The strongest frequency above f_min (Hz) in one beat of `name` (Hann window, mean removed):
    the oscillations that follow the systolic peak."""
    t, y = b["time"], b[name]
    w = np.hanning(len(y))
    spec = np.abs(np.fft.rfft((y - y.mean()) * w))
    f = np.fft.rfftfreq(len(y), t[1] - t[0])
    keep = f >= f_min
    return float(f[keep][np.argmax(spec[keep])])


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
        summary[f"c0={c0:.0e}"] = {**m["mid_stats"], "ringing_peak_Hz": ringing_peak(last_beats(b, 1))}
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
    # the softest wall, slowest to reach the periodic state, also at twice the beats (a check)
    runs = cfg.run(
        [cfg.case(c0=float(c0) * DYN_PER_CM) for c0 in c0s] + [cfg.case(c0=float(c0s[0]) * DYN_PER_CM, beats=2 * cfg.beats)], "fig4"
    )
    check = runs.pop()["mid_stats"]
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
        "beat_to_beat_change": [s["beat_to_beat_change"] for s in stats],
        "more_beats_check": {
            "c0_dyn_cm": float(c0s[0]),
            "beats": 2 * cfg.beats,
            "beat_to_beat_change": check["beat_to_beat_change"],
            "lambda2_hat_change": check["lambda2_hat"] - stats[0]["lambda2_hat"],
            "A_hat_change": check["A_hat"] - stats[0]["A_hat"],
            "R_max_cm_change": check["R_max_cm"] - stats[0]["R_max_cm"],
            "p_max_mmHg_change": check["p_max_mmHg"] - stats[0]["p_max_mmHg"],
        },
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


def partner_cells(cfg, partner):
    """The segment's cells with `partner`: the Windkessel's outlet flow is algebraic in p_d with
    R_c ~ 0.7 Z_c, an explicit loop through it diverges (docs/cosim.md, docs/stability.md section
    7.1); its runs use the iterative algorithm (Config.case) and so the paper's grid too."""
    return min(cfg.n, WINDKESSEL_CELLS) if partner == "Windkessel" else cfg.n


def fig5(cfg: Config):
    """PU loop and wave speeds at mid-length, c0 = 2e5 dyn/cm: with the closed-loop circulation (the
    paper's system) and with the Windkessel partner, whose outlet (R_c close to the segment's
    characteristic impedance) absorbs the wave, so that the single-point methods see one wave."""
    c0 = 2e5 * DYN_PER_CM
    partners = ["Circulation0D", "Windkessel"]
    recs = cfg.records([cfg.case("last_beats", partner=q, c0=c0, n_cells=partner_cells(cfg, q)) for q in partners], "fig5").records
    if recs[0]["status"] != "ok":  # the paper's system must run; the Windkessel comparison may fail
        raise sweep.SweepError(f"fig5, closed loop: {recs[0].get('error')}")
    fig, axes = plt.subplots(1, 2, figsize=(10, 5))
    summary = {}
    for q, rec, ax in zip(partners, recs, axes):
        if rec["status"] != "ok":
            summary[q] = {"n_cells": partner_cells(cfg, q), "status": "failed", "failed_at_s": failure_time(rec.get("error"))}
            summary[q]["error"] = (rec.get("error") or "")[:300]
            ax.set_title(f"partner {q}, n = {partner_cells(cfg, q)}: failed at t = {summary[q]['failed_at_s']} s")
            continue
        m = rec["measures"]
        b = last_beats(series(m["last_beats"]), 1)
        w = wave_speeds(b, c0)
        i0, i1 = w.pop("early_systole")
        w["beat_to_beat_change"] = m["last_beats"]["beat_to_beat_change"]
        w["n_cells"] = partner_cells(cfg, q)
        summary[q] = w
        u, p = b["artery.u_mid"], b["artery.p_mid"]
        ax.plot(u * 100, p / MMHG, "k-")
        ax.plot(u[i0 : i1 + 1] * 100, p[i0 : i1 + 1] / MMHG, "r-", lw=3, label=f"early systole: {w['pu_loop_slope_speed_m_s']:.2f} m/s")
        ax.set_xlabel("u (cm/s)")
        ax.set_ylabel("p (mmHg)")
        ax.legend()
        ax.grid(alpha=0.3)
        ax.set_title(f"partner {q}, n = {partner_cells(cfg, q)}")
    fig.suptitle("PU loop at mid-length, c0 = 2e5 dyn/cm (paper Fig. 5)")
    cfg.save("fig5", fig, summary)
    return summary


def stent_case(cfg, ratio, c0=2e5 * DYN_PER_CM, measure=None, partner=None, **remedy):
    """A stented (c_s = ratio c0) run. The unstented run and the Fig. 7 stent (ratios 1 and
    FIG7_RATIO) record the last beats too, so that Fig. 7 reuses Fig. 6's runs."""
    if measure is None:
        measure = ["mid_stats", "last_beats"] if ratio in (1, FIG7_RATIO) else "mid_stats"
    partner = partner or STENT_PARTNER
    n = partner_cells(cfg, partner)
    return cfg.case(measure, partner=partner, c0=c0, c_s=ratio * c0, x_star=0.04, sigma=0.01, n_cells=remedy.pop("n_cells", n), **remedy)


def failure_time(error: str):
    """The time (s) at which a cosim run stopped, from its error message (None if not stated)."""
    m = re.search(r"at t = ([-+0-9.eE]+) s", error or "")
    return float(m.group(1)) if m else None


def stent_rows(cfg, ratios, recs):
    """One row a stent stiffness: the mid-length maxima, their ratio to the unstented run (ratios[0]
    must be 1), the beat-to-beat change, or when the run failed the time and the message's head."""
    rows = []
    base = recs[0]["measures"]["mid_stats"] if recs[0]["status"] == "ok" else None
    for q, rec in zip(ratios, recs):
        row = {"c_s_over_c0": q, "status": rec["status"]}
        if rec["status"] == "ok":
            st = rec["measures"]["mid_stats"]
            row.update({k: st[k] for k in ("beat_to_beat_change", "R_max_cm", "p_max_mmHg", "u_max_cm_s")})
            row["periodic"] = st["beat_to_beat_change"] < PERIODIC_TOL
            if base is not None:
                row["R_max_ratio"] = st["R_max_cm"] / base["R_max_cm"]
                row["p_max_ratio"] = st["p_max_mmHg"] / base["p_max_mmHg"]
        else:
            row["failed_at_s"] = failure_time(rec.get("error"))
            row["error"] = (rec.get("error") or "")[:300]
        w = cfg.wall(rec)
        if w is not None:
            row["wall_s"] = w
        rows.append(row)
    return rows


def max_rel_diff(a, b, names):
    """max |a - b| / peak-to-peak of b over the last beat (both "last_beats" series on the same
    times), for each name."""
    out = {}
    for name in names:
        ya, yb = last_beats(a, 1)[name], last_beats(b, 1)[name]
        k = min(len(ya), len(yb))
        out[name.split(".")[1]] = float(np.max(np.abs(ya[-k:] - yb[-k:])) / np.ptp(yb[-k:]))
    return out


def fig6(cfg: Config, remedy: dict, eta_ws=None):
    """Stented/unstented maxima at mid-length against c_s/c0, for every wall viscosity of eta_ws
    (default STENT_ETA_W and remedy's; --small: 0 and remedy's), the closed loop at (n, dt) and the
    Windkessel partner at n = WINDKESSEL_CELLS for remedy's eta_w; a dt check (STENT_DT_CHECK) and
    the paper's L* = L (every stented run fails) for remedy's eta_w."""
    ratios = [1, 10, 100, 1000, 5000] if cfg.small else STENT_RATIOS
    main_eta = remedy["eta_w"]
    if eta_ws is None:
        eta_ws = [0.0, main_eta] if cfg.small else sorted(set(STENT_ETA_W) | {main_eta})
    series_cases = [(eta, q) for eta in eta_ws for q in ratios]
    cases = [stent_case(cfg, q, **{**remedy, "eta_w": eta}) for eta, q in series_cases]
    # the Windkessel partner (absorbing outlet), main eta_w
    cases += [stent_case(cfg, q, partner="Windkessel", **remedy) for q in ratios]
    # dt check at the main eta_w
    dt_fine = cfg.step / 4 if cfg.small else STENT_DT_CHECK["dt"]
    dt_ratios = [1] + [q for q in STENT_DT_CHECK["ratios"] if q in ratios and q != 1]
    cases += [stent_case(cfg, q, dt_max=dt_fine, **remedy) for q in dt_ratios]
    # the paper's L* = L (no prestretch), main eta_w
    lstar_ratios = [q for q in (10, 1000) if q in ratios]
    cases += [stent_case(cfg, q, **{**remedy, "L_star": 0.08}) for q in lstar_ratios]
    recs = cfg.records(cases, "fig6").records
    nr = len(ratios)
    by_eta = {eta: stent_rows(cfg, ratios, recs[i * nr : (i + 1) * nr]) for i, eta in enumerate(eta_ws)}
    off = len(eta_ws) * nr
    wk = stent_rows(cfg, ratios, recs[off : off + nr])
    off += nr
    fine = stent_rows(cfg, dt_ratios, recs[off : off + len(dt_ratios)])
    off += len(dt_ratios)
    lstar = stent_rows(cfg, lstar_ratios, [recs[off + i] for i in range(len(lstar_ratios))])
    coarse = {r["c_s_over_c0"]: r for r in by_eta[main_eta]}
    dt_check = {"dt_fine": dt_fine, "dt": cfg.step, "eta_w": main_eta, "cases": []}
    for r in fine:
        c = coarse[r["c_s_over_c0"]]
        row = {"c_s_over_c0": r["c_s_over_c0"], "fine": r}
        for k in ("R_max_ratio", "p_max_ratio", "R_max_cm", "p_max_mmHg"):
            if k in r and k in c:
                row[f"{k}_fine_minus_coarse"] = r[k] - c[k]
        dt_check["cases"].append(row)
    # how much the ratios depend on eta_w: largest |ratio(eta) - ratio(main)| over the stented runs
    # that are periodic (and main's), and over every run that finished (periodic or not)
    sens = {}
    for eta, rows in by_eta.items():
        d = {}
        for k in ("R_max_ratio", "p_max_ratio"):
            pairs = [(r, coarse[r["c_s_over_c0"]]) for r in rows if r["c_s_over_c0"] != 1 and k in r and k in coarse[r["c_s_over_c0"]]]
            per = [abs(r[k] - c[k]) for r, c in pairs if r["periodic"] and c["periodic"]]
            d[f"max_abs_{k}_minus_main_periodic"] = max(per) if per else None
            d[f"max_abs_{k}_minus_main_all_finished"] = max((abs(r[k] - c[k]) for r, c in pairs), default=None)
        d["not_periodic"] = [r["c_s_over_c0"] for r in rows if r["status"] == "ok" and not r["periodic"]]
        d["failed"] = [r["c_s_over_c0"] for r in rows if r["status"] != "ok"]
        sens[f"{eta:g}"] = d
    # the wall viscosity's effect on the unstented run (L* = L/1.2): against the elastic wall
    unst = {eta: recs[i * nr] for i, eta in enumerate(eta_ws)}
    names = ("artery.p_mid", "artery.u_mid", "artery.R_mid", "artery.Q_u")
    eta_effect = {}
    if 0.0 in unst and unst[0.0]["status"] == "ok":
        ref = series(unst[0.0]["measures"]["last_beats"])
        for eta, rec in unst.items():
            if eta != 0.0 and rec["status"] == "ok":
                eta_effect[f"{eta:g}"] = max_rel_diff(series(rec["measures"]["last_beats"]), ref, names)
    summary = {
        "remedy": remedy,
        "partner": STENT_PARTNER,
        "n_cells": cfg.n,
        "dt": cfg.step,
        "beats": cfg.beats,
        "periodic_tol": PERIODIC_TOL,
        "c_s_over_c0": ratios,
        # the main setting (remedy's eta_w), as before
        "R_max_ratio": [r.get("R_max_ratio") for r in by_eta[main_eta]],
        "p_max_ratio": [r.get("p_max_ratio") for r in by_eta[main_eta]],
        "worst_beat_to_beat_change": max((r["beat_to_beat_change"] for r in by_eta[main_eta] if r["status"] == "ok"), default=None),
        "by_eta_w": {f"{eta:g}": rows for eta, rows in by_eta.items()},
        "eta_w_sensitivity": sens,
        "unstented_eta_w_effect_vs_elastic": eta_effect,
        "windkessel": {"n_cells": partner_cells(cfg, "Windkessel"), "eta_w": main_eta, "rows": wk},
        "dt_check": dt_check,
        "paper_L_star_equal_L": {"eta_w": main_eta, "rows": lstar},
    }
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    for eta, rows in by_eta.items():
        lw, lab = (2.5, f"eta_w = {eta:g} s (main)") if eta == main_eta else (1, f"eta_w = {eta:g} s")
        for a, k in zip(ax, ("R_max_ratio", "p_max_ratio")):
            ok = [r for r in rows if k in r]
            (line,) = a.semilogx([r["c_s_over_c0"] for r in ok], [r[k] for r in ok], "-", lw=lw, label=lab)
            bad = [r for r in ok if not r["periodic"]]
            a.semilogx([r["c_s_over_c0"] for r in bad], [r[k] for r in bad], "o", mfc="none", color=line.get_color())
            for r in rows:
                if r["status"] != "ok":
                    a.axvline(r["c_s_over_c0"], color=line.get_color(), ls=":", lw=1)
    for a, k in zip(ax, ("R_max_ratio", "p_max_ratio")):
        ok = [r for r in wk if k in r]
        a.semilogx(
            [r["c_s_over_c0"] for r in ok],
            [r[k] for r in ok],
            "k--",
            lw=1,
            label=f"Windkessel partner, n = {partner_cells(cfg, 'Windkessel')}",
        )
        a.set_xlabel("c_s / c0")
        a.grid(alpha=0.3, which="both")
    ax[0].set_ylabel("R max stented / unstented")
    ax[1].set_ylabel("p max stented / unstented")
    ax[0].legend(fontsize=7)
    fig.suptitle(
        "Paper Fig. 6 (c0 = 2e5 dyn/cm, sigma = 1 cm, L* = L/1.2); open circles: not periodic (beat-to-beat > "
        f"{PERIODIC_TOL:g}), dotted: failed",
        fontsize=9,
    )
    cfg.save("fig6", fig, summary)
    return summary


def fig7(cfg: Config, remedy: dict, eta_ws=None):
    """Mid-length u and p, c_s = FIG7_RATIO c0 against the unstented artery (the plot: remedy's
    eta_w), and the crossing times of the wave for every eta_w and with the Windkessel partner."""
    main_eta = remedy["eta_w"]
    if eta_ws is None:
        eta_ws = [0.0, main_eta] if cfg.small else sorted(set(STENT_ETA_W) | {main_eta})
    cases = [stent_case(cfg, q, **{**remedy, "eta_w": eta}) for eta in eta_ws for q in (1, FIG7_RATIO)]
    cases += [stent_case(cfg, q, partner="Windkessel", **remedy) for q in (1, FIG7_RATIO)]
    recs = cfg.records(cases, "fig7").records
    labels = ["unstented", f"c_s = {FIG7_RATIO} c0"]

    def pair(rs):
        out = {}
        for rec, lab in zip(rs, labels):
            if rec["status"] != "ok":
                out[lab] = {"status": "failed", "failed_at_s": failure_time(rec.get("error")), "error": (rec.get("error") or "")[:300]}
                continue
            b1 = last_beats(series(rec["measures"]["last_beats"]), 1)
            tt = b1["time"]
            crossing = foot_time(tt, b1["artery.p_d"]) - foot_time(tt, b1["circulation.p_u"])
            out[lab] = {"status": "ok", "crossing_time_ms": float(crossing * 1e3), **rec["measures"]["mid_stats"]}
        a, s = (out[lab].get("crossing_time_ms") for lab in labels)
        if a is not None and s is not None:
            out["crossing_time_ratio_unstented_over_stented"] = a / s if s > 0 else float("nan")
            out["u_max_ratio"] = out[labels[1]]["u_max_cm_s"] / out[labels[0]]["u_max_cm_s"]
        return out

    summary = {"remedy": remedy, "partner": STENT_PARTNER, "c_s_over_c0": FIG7_RATIO, "by_eta_w": {}}
    for i, eta in enumerate(eta_ws):
        summary["by_eta_w"][f"{eta:g}"] = pair(recs[2 * i : 2 * i + 2])
    summary["windkessel"] = {"n_cells": partner_cells(cfg, "Windkessel"), "eta_w": main_eta, **pair(recs[-2:])}
    # the main setting, flat (as before)
    summary.update(summary["by_eta_w"][f"{main_eta:g}"])
    i = eta_ws.index(main_eta)
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for rec, lab, lw in zip(recs[2 * i : 2 * i + 2], labels, [1, 2.5]):
        if rec["status"] != "ok":
            continue
        b = series(rec["measures"]["last_beats"])
        t = b["time"] - b["time"][0]
        ax[0].plot(t, b["artery.u_mid"] * 100, lw=lw, label=lab)
        ax[1].plot(t, b["artery.p_mid"] / MMHG, lw=lw)
    ax[0].set_ylabel("u (cm/s)")
    ax[1].set_ylabel("p (mmHg)")
    ax[1].set_xlabel("time in the last two beats (s)")
    ax[0].legend()
    for x in ax:
        x.grid(alpha=0.3)
    fig.suptitle(f"Paper Fig. 7: mid-length u and p, stented (bold) and unstented, eta_w = {main_eta:g} s")
    cfg.save("fig7", fig, summary)
    return summary


GRID_NAMES = ("artery.p_mid", "artery.u_mid", "artery.R_mid", "artery.Q_u")


def beat_residue(r, names=GRID_NAMES):
    """max |last beat - the one before| / peak-to-peak of the last beat, for each name (the
    normalisation of the grid study's differences)."""
    dt = r["time"][1] - r["time"][0]
    per = round(T_C / dt)
    return {n.split(".")[1]: float(np.max(np.abs(r[n][-per:] - r[n][-2 * per : -per])) / np.ptp(r[n][-per:])) for n in names}


def diff_last_beat(a, b, names=GRID_NAMES):
    """max over the last beat of |a - b| / peak-to-peak of b, on a's times (b's step divides a's, so
    the times coincide and np.interp only takes b's own values). Times are taken from each run's end
    (a whole number of beats), so runs of different lengths compare at the same phase."""
    ta, tb = a["time"] - a["time"][-1], b["time"] - b["time"][-1]
    keep = ta >= ta[-1] - T_C + 1e-9
    kb = tb >= tb[-1] - T_C + 1e-9
    return {n.split(".")[1]: float(np.max(np.abs(a[n][keep] - np.interp(ta[keep], tb, b[n]))) / np.ptp(b[n][kb])) for n in names}


def grid(cfg: Config):
    """Grid and time-step study of the Fig. 3 case (c0 = 2e5 dyn/cm, the default closed loop), dt =
    the communication step, GRID_BEATS beats for every case. Differences over the last beat against
    the reference (finest n at the smallest dt), and between successive refinements (observed orders).
    At the second n, longer runs: dt = H, and the two steps apart (H at the finest dt_max, dt_max at
    the coarsest H: which of the coupling and the segment's time stepping makes the dt error)."""
    ns = [50, 100, 200] if cfg.small else [100, 200, 400, 800, 1600]
    dts = [4e-4, 2e-4] if cfg.small else [1e-4, 5e-5, 2.5e-5]
    beats = cfg.beats if cfg.small else GRID_BEATS
    c0 = 2e5 * DYN_PER_CM
    keys = [(n, dt) for n in ns for dt in dts]
    cases = [cfg.case("last_beats", c0=c0, n_cells=n, dt_max=dt, beats=beats, record=GRID_NAMES) for n, dt in keys]
    # the time-step series run longer at one n (the residue of the small steps hides the dt error
    # after GRID_BEATS beats), and the paper's resolution as Figs. 3-7 run it (cfg.beats beats)
    long_n = ns[1]
    long_beats = 2 * beats if cfg.small else GRID_LONG_BEATS
    long_keys = [(long_n, dt) for dt in dts]
    cases += [cfg.case("last_beats", c0=c0, n_cells=n, dt_max=dt, beats=long_beats, record=GRID_NAMES) for n, dt in long_keys]
    # which step makes the dt error: the communication step (the coupling) or the segment's own
    # dt_max? The coarsest step with the segment at the finest dt_max
    cases.append(cfg.case("last_beats", c0=c0, n_cells=long_n, dt_max=dts[-1], step=dts[0], beats=long_beats, record=GRID_NAMES))
    cases.append(cfg.case("last_beats", c0=c0, record=GRID_NAMES))
    # the two steps apart (long_n, long_beats): the communication step H at the finest dt_max (the
    # coupling's error) and dt_max at the coarsest H (the segment's time stepping); the ends of both
    # series are runs above, the middle ones run here
    split_keys = [(h, dts[-1]) for h in dts[1:-1]] + [(dts[0], d) for d in dts[1:-1]]
    cases += [cfg.case("last_beats", c0=c0, n_cells=long_n, dt_max=d, step=h, beats=long_beats, record=GRID_NAMES) for h, d in split_keys]
    all_recs = cfg.records(cases, "grid").records
    for c, rec in zip(cases, all_recs):
        if rec["status"] != "ok":
            raise sweep.SweepError(f"grid case {c['set']}, {c['stop']} s failed: {rec.get('error')}")
    split_recs = dict(zip(split_keys, all_recs[len(cases) - len(split_keys) :]))
    all_recs = all_recs[: len(cases) - len(split_keys)]
    recs = all_recs[: len(keys)]
    run = {k: series(rec["measures"]["last_beats"]) for k, rec in zip(keys, recs)}
    long_run = {k: series(rec["measures"]["last_beats"]) for k, rec in zip(long_keys, all_recs[len(keys) : len(keys) + len(long_keys)])}
    paper = series(all_recs[-1]["measures"]["last_beats"])
    split = series(all_recs[-2]["measures"]["last_beats"])
    ref_key = (ns[-1], dts[-1])
    ref = run[ref_key]
    short = [n.split(".")[1] for n in GRID_NAMES]
    summary = {
        "reference": {"n_cells": ref_key[0], "dt": ref_key[1]},
        "beats": beats,
        "c0_dyn_cm": 2e5,
        "normalisation": "max over the last beat of |difference| / peak-to-peak of the reference (residue: last beat - the one before)",
        "cases": [],
    }
    ref_res = beat_residue(ref)
    for k, rec in zip(keys, recs):
        n, dt = k
        b = run[k]
        res = beat_residue(b)
        row = {"n_cells": n, "dt": dt, "beat_to_beat_change": rec["measures"]["last_beats"]["beat_to_beat_change"]}
        row["residue"] = res
        if k != ref_key:
            d = diff_last_beat(b, ref)
            row["diff_vs_reference"] = d
            # resolved: the difference exceeds what the two runs' distance from periodicity allows
            row["resolved"] = {v: d[v] > res[v] + ref_res[v] for v in short}
        w = cfg.wall(rec)
        if w is not None:
            row["wall_s"] = w
        summary["cases"].append(row)

    def successive(pairs, runs=run):
        out = []
        for ka, kb in pairs:
            d = diff_last_beat(runs[ka], runs[kb])
            noise = {v: beat_residue(runs[ka])[v] + beat_residue(runs[kb])[v] for v in short}
            out.append({"a": {"n_cells": ka[0], "dt": ka[1]}, "b": {"n_cells": kb[0], "dt": kb[1]}, "diff": d, "residue_sum": noise})
        return out

    # in n at each dt: |y(n) - y(2n)|; in dt at each n: |y(dt) - y(dt/2)|; observed order = log2 of the
    # ratio of two successive differences (only meaningful where both exceed the residue)
    in_n = {f"{dt:g}": successive([((ns[i], dt), (ns[i + 1], dt)) for i in range(len(ns) - 1)]) for dt in dts}
    in_dt = {str(n): successive([((n, dts[j]), (n, dts[j + 1])) for j in range(len(dts) - 1)]) for n in ns}

    def orders(seq):
        out = []
        for x, y in itertools.pairwise(seq):
            o = {}
            for v in short:
                ok = x["diff"][v] > x["residue_sum"][v] and y["diff"][v] > y["residue_sum"][v]
                o[v] = float(np.log2(x["diff"][v] / y["diff"][v])) if ok else None
            out.append({"from": x["a"], "to": y["b"], "order": o})
        return out

    summary["successive_in_n"] = in_n
    summary["successive_in_dt"] = in_dt
    summary["observed_order_in_n"] = {dt: orders(seq) for dt, seq in in_n.items()}
    summary["observed_order_in_dt"] = {n: orders(seq) for n, seq in in_dt.items()}
    # each dt against the smallest at the same n
    summary["vs_smallest_dt_same_n"] = {str(n): successive([((n, dt), (n, dts[-1])) for dt in dts[:-1]]) for n in ns}
    # the long time-step series: residues, successive differences, order, and how far each
    # GRID_BEATS-beat run was from the long run's state (its true distance from periodicity)
    seq = successive([(long_keys[j], long_keys[j + 1]) for j in range(len(dts) - 1)], long_run)
    summary["long_dt_series"] = {
        "n_cells": long_n,
        "beats": long_beats,
        "residue": {f"{k[1]:g}": beat_residue(long_run[k]) for k in long_keys},
        "beat_to_beat_change": {
            f"{k[1]:g}": rec["measures"]["last_beats"]["beat_to_beat_change"]
            for k, rec in zip(long_keys, all_recs[len(keys) : len(keys) + len(long_keys)])
        },
        "successive_in_dt": seq,
        "vs_smallest_dt": [diff_last_beat(long_run[k], long_run[long_keys[-1]]) for k in long_keys[:-1]],
        "observed_order_in_dt": orders(seq),
        "short_run_vs_long_run": {f"{k[1]:g}": diff_last_beat(run[k], long_run[k]) for k in long_keys},
    }
    if cfg.timings:
        summary["long_dt_series"]["wall_s"] = {
            f"{k[1]:g}": cfg.wall(rec) for k, rec in zip(long_keys, all_recs[len(keys) : len(keys) + len(long_keys)])
        }
    summary["coupling_check"] = {
        "n_cells": long_n,
        "beats": long_beats,
        "step": dts[0],
        "dt_max": dts[-1],
        "beat_to_beat_change": all_recs[-2]["measures"]["last_beats"]["beat_to_beat_change"],
        "residue": beat_residue(split),
        "vs_step_and_dt_max_coarse": diff_last_beat(split, long_run[long_keys[0]]),
        "vs_step_and_dt_max_fine": diff_last_beat(split, long_run[long_keys[-1]]),
        "wall_s": cfg.wall(all_recs[-2]),
    }
    # (H, dt_max) -> record of the long runs at long_n
    by_steps = {(dt, dt): rec for (_, dt), rec in zip(long_keys, all_recs[len(keys) : len(keys) + len(long_keys)])}
    by_steps[(dts[0], dts[-1])] = all_recs[-2]
    by_steps.update(split_recs)
    split_runs = {k: series(rec["measures"]["last_beats"]) for k, rec in by_steps.items()}

    def split_series(ks, label):
        seq = []
        for ka, kb in itertools.pairwise(ks):
            d = diff_last_beat(split_runs[ka], split_runs[kb])
            noise = {v: beat_residue(split_runs[ka])[v] + beat_residue(split_runs[kb])[v] for v in short}
            seq.append({"a": {"step": ka[0], "dt_max": ka[1]}, "b": {"step": kb[0], "dt_max": kb[1]}, "diff": d, "residue_sum": noise})
        return {
            "varied": label,
            "runs": [
                {
                    "step": k[0],
                    "dt_max": k[1],
                    "beat_to_beat_change": by_steps[k]["measures"]["last_beats"]["beat_to_beat_change"],
                    "residue": beat_residue(split_runs[k]),
                    **({"wall_s": cfg.wall(by_steps[k])} if cfg.timings else {}),
                }
                for k in ks
            ],
            "successive": seq,
            "vs_finest": [diff_last_beat(split_runs[k], split_runs[ks[-1]]) for k in ks[:-1]],
            "observed_order": orders(seq),
        }

    summary["step_split"] = {
        "n_cells": long_n,
        "beats": long_beats,
        "step_at_finest_dt_max": split_series([(h, dts[-1]) for h in dts], "step (communication step H)"),
        "dt_max_at_coarsest_step": split_series([(dts[0], d) for d in dts], "dt_max (the segment's time step)"),
    }
    # the paper's resolution (n = cfg.n, dt = cfg.step, cfg.beats beats) against the converged answer
    summary["paper_resolution"] = {
        "n_cells": cfg.n,
        "dt": cfg.step,
        "beats": cfg.beats,
        "beat_to_beat_change": all_recs[-1]["measures"]["last_beats"]["beat_to_beat_change"],
        "residue": beat_residue(paper),
        "vs_reference": diff_last_beat(paper, ref),
        "vs_long_smallest_dt": diff_last_beat(paper, long_run[long_keys[-1]]),
        "vs_same_resolution_grid_beats": diff_last_beat(paper, run[(cfg.n, cfg.step)]) if (cfg.n, cfg.step) in run else None,
    }
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    for a, v in zip(ax, ("p_mid", "Q_u")):
        for j, dt in enumerate(dts):
            rows = [c for c in summary["cases"] if c["dt"] == dt and "diff_vs_reference" in c]
            (line,) = a.loglog(
                [c["n_cells"] for c in rows], [c["diff_vs_reference"][v] for c in rows], "o-", label=f"vs ref, dt = {dt:g} s"
            )
            seq = in_n[f"{dt:g}"]
            a.loglog(
                [s["a"]["n_cells"] for s in seq],
                [s["diff"][v] for s in seq],
                "s--",
                color=line.get_color(),
                mfc="none",
                lw=0.8,
                label=f"|y(n) - y(2n)|, dt = {dt:g} s",
            )
            a.loglog(
                [c["n_cells"] for c in summary["cases"] if c["dt"] == dt],
                [c["residue"][v] for c in summary["cases"] if c["dt"] == dt],
                ":",
                color=line.get_color(),
                lw=1,
            )
        a.set_xlabel("n_cells")
        a.set_ylabel(f"max |diff| / peak-to-peak of {v}, last beat")
        a.grid(alpha=0.3, which="both")
        a.set_title(f"{v} (dotted: beat-to-beat residue)", fontsize=9)
    ax[0].legend(fontsize=7)
    # against dt: each dt against the smallest at the same n (GRID_BEATS beats), and the long series
    a = ax[2]
    lr = summary["long_dt_series"]
    for v, mk, col in (("p_mid", "o", "C0"), ("Q_u", "s", "C3")):
        for n in ns:
            rows = summary["vs_smallest_dt_same_n"][str(n)]
            a.loglog([r["a"]["dt"] for r in rows], [r["diff"][v] for r in rows], mk + "-", lw=0.6, ms=3, color="0.6")
        a.loglog(dts[:-1], [d[v] for d in lr["vs_smallest_dt"]], mk + "-", lw=2, color=col, label=f"{v}, n = {long_n}, {long_beats} beats")
        seq = lr["successive_in_dt"]
        a.loglog(
            [x["a"]["dt"] for x in seq],
            [x["diff"][v] for x in seq],
            mk + "--",
            mfc="none",
            lw=1,
            color=col,
            label=f"{v}: |y(dt) - y(dt/2)|",
        )
        a.loglog(dts, [lr["residue"][f"{dt:g}"][v] for dt in dts], mk + ":", lw=1, ms=3, color=col, label=f"{v}: its residue")
    sp = summary["step_split"]
    for key, mk, lab in (
        ("step_at_finest_dt_max", "^", f"H, dt_max = {dts[-1]:g}"),
        ("dt_max_at_coarsest_step", "v", f"dt_max, H = {dts[0]:g}"),
    ):
        a.loglog(dts[:-1], [d["p_mid"] for d in sp[key]["vs_finest"]], mk + "-.", lw=1, color="C2", label=f"p_mid against {lab}")
    d0 = lr["successive_in_dt"][0]["diff"]["p_mid"]
    a.loglog([dts[0], dts[-1]], [d0, d0 * dts[-1] / dts[0]], "k-", lw=0.5, label="slope 1")
    a.loglog([dts[0], dts[-1]], [d0, d0 * (dts[-1] / dts[0]) ** 2], "k--", lw=0.5, label="slope 2")
    a.set_xlabel("dt (s)")
    a.set_ylabel(f"max |y(dt) - y({dts[-1]:g})| / peak-to-peak")
    a.set_title(f"against dt (grey: each n, {beats} beats)", fontsize=9)
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize=7)
    fig.suptitle(
        f"Grid and time-step study, c0 = 2e5 dyn/cm, {beats} beats, reference n = {ref_key[0]}, dt = {ref_key[1]:g} s", fontsize=10
    )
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
    ap.add_argument(
        "--periodic",
        type=float,
        metavar="TOL",
        help="start every run from the periodic state to TOL (cosim run --periodic) and record 2 beats (default: off)",
    )
    ap.add_argument(
        "--accuracy",
        type=float,
        metavar="TOL",
        help="every run at the grid, step and periodic search cosim run --accuracy TOL picks for the default case (measured there only; default: the paper's resolution)",
    )
    a = ap.parse_args()
    if a.accuracy is not None and a.periodic is not None:
        ap.error("--accuracy chooses the periodic search itself: give --accuracy or --periodic")
    out = pathlib.Path(a.out) if a.out else (ROOT / "results" / "small" if a.small else ROOT / "docs" / "figures")
    which = ["fig3", "fig4", "fig5", "fig6", "fig7", "grid"] if "all" in a.which else a.which
    unknown = [w for w in which if w not in FIGURES]
    if unknown:
        ap.error(f"unknown experiment(s) {unknown}: choose from {', '.join(FIGURES)} or all")
    remedy = STENT_REMEDY
    failed = []
    with sweep.sweep_client(a.serial, a.scheduler, a.workers) as client:
        cfg = Config(a.small, out, client, a.serial, a.store, a.retry_failed, periodic=a.periodic, accuracy=a.accuracy)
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


# The stent remedy (docs/artery-numerics.md section 11, docs/stability.md section 7.4): an axial
# prestretch L* = L/1.2 keeps the axial tension positive inside the stent (with the paper's L* = L the
# membrane is compressed there and every stented run fails), and a Kelvin-Voigt wall viscosity eta_w:
# 1e-3 s, the low end of the measured arterial values (1-3 ms), is the main setting; an elastic
# stented wall (eta_w = 0) is not periodic as dt -> 0 (its stiffness c(x) is tied to the Eulerian x).
# Stented and unstented runs of Figs. 6 and 7 use the same remedy.
STENT_REMEDY: dict = {"L_star": 0.08 / 1.2, "eta_w": 1e-3}
# the wall viscosities of the stent figures (the sensitivity; STENT_REMEDY's is the main one)
STENT_ETA_W = [0.0, 5e-5, 1e-4, 1e-3]
STENT_RATIOS = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 5000]
FIG7_RATIO = 1000
# the time-step check of the stent ratios (main eta_w, against cfg.step)
STENT_DT_CHECK = {"dt": 2.5e-5, "ratios": [10, 1000]}
# The 0D side of the stent runs: the paper's closed loop.
STENT_PARTNER = "Circulation0D"
# the Windkessel partner's segment (see partner_cells): any n with the iterative coupling
WINDKESSEL_CELLS = 100_000
# a run is called periodic when its beat-to-beat change is below this
PERIODIC_TOL = 1e-4
# beats of every case of the grid and time-step study (near the periodic state at small dt)
GRID_BEATS = 30
# beats of the study's longer time-step series (at its second n): after GRID_BEATS beats the residue
# of the dt <= 5e-5 s runs (slow standing waves damped only by R2, R3, x 0.93-0.96 a beat) is as large
# as their dt differences
GRID_LONG_BEATS = 100
FIGURES = {"fig3": fig3, "fig4": fig4, "fig5": fig5, "fig6": fig6, "fig7": fig7, "grid": grid}

if __name__ == "__main__":
    main()
