"""Shared machinery of the paper-reproduction scripts: run the coupled system through the `cosim`
master, read its CSV, cut the last beats, measure periodicity and the paper's quantities.

Every run is a case: a dict of `--set` values (FMU-qualified names, SI units), a stop time, a
communication step. Cases run as separate `cosim` processes. experiments.py runs them through the
sweep runner (scripts/sweep.py: Dask, results store); run_case/run_cases here are the direct path
(CSV kept in results/runs), used by the tests as the reference.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import pathlib
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
import units  # scripts/units.py, on the path just set

MMHG = units.MMHG  # Pa (common.MMHG is what experiments.py and sweep.py use)
DYN_PER_CM = units.DYN_PER_CM  # N/m

TARGET = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
COSIM = TARGET / "release" / "cosim"
FMU_DIR = TARGET / "fmu"
RUNS = ROOT / "results" / "runs"

T_C = 0.8  # cardiac period of the default Circulation0D (s)
RECORD = [
    "circulation.p_u",
    "circulation.Q_d",
    "circulation.p_ao",
    "artery.Q_u",
    "artery.p_d",
    "artery.u_mid",
    "artery.p_mid",
    "artery.R_mid",
    "artery.S_mid",
    "artery.V_segment",
]


def _file_hash(path) -> str:
    h = hashlib.sha1()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def case_fmus(case: dict) -> dict:
    return case.get("fmus", {"circulation": str(FMU_DIR / "Circulation0D.fmu"), "artery": str(FMU_DIR / "Artery1D.fmu")})


def case_id(case: dict) -> str:
    """Content hash of the case and of the FMUs (and master) it runs with: a cached result is reused
    only for the same binaries."""
    key = {"case": case, "fmus": {k: _file_hash(v) for k, v in case_fmus(case).items()}, "cosim": _file_hash(COSIM)}
    return hashlib.sha1(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]


def run_case(case: dict, out_dir: pathlib.Path = RUNS, force: bool = False) -> dict:
    """Runs one case with cosim (unless its CSV exists) and returns the columns as arrays.

    case: {"set": {"artery.c0": 200.0, ...}, "stop": 8.0, "step": 1e-4, "fmus": {...} (optional)}
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    cid = case_id(case)
    csv_path = out_dir / f"{cid}.csv"
    if force or not csv_path.exists():
        fmus = case_fmus(case)
        cmd = [str(COSIM), "run"] + [f"{k}={v}" for k, v in fmus.items()]
        for k, v in case.get("set", {}).items():
            cmd += ["--set", f"{k}={v!r}" if isinstance(v, float) else f"{k}={v}"]
        cmd += ["--stop", repr(case.get("stop", 10 * T_C)), "--step", repr(case.get("step", 1e-4))]
        cmd += ["--record", ",".join(case.get("record", RECORD))]
        tmp = csv_path.with_suffix(".partial")
        cmd += ["--out", str(tmp)]
        proc = subprocess.run(cmd, check=False, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"cosim failed for case {case}:\n{proc.stderr.strip()}")
        tmp.rename(csv_path)
        (out_dir / f"{cid}.json").write_text(json.dumps(case, indent=1))
    return read_csv(csv_path)


def run_cases(cases: list[dict], workers: int = 2) -> list[dict]:
    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(run_case, cases))


def read_csv(path) -> dict:
    with open(path) as f:
        header = next(csv.reader(f))
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


def last_beats(r: dict, n: int = 2, t_c: float = T_C) -> dict:
    t = r["time"]
    keep = t >= t[-1] - n * t_c - 1e-9
    return {k: v[keep] for k, v in r.items()}


def beat_change(r: dict, names=("artery.R_mid", "artery.p_mid"), t_c: float = T_C) -> float:
    """Largest relative difference between the last beat and the one before (periodicity)."""
    t = r["time"]
    dt = t[1] - t[0]
    per = round(t_c / dt)
    worst = 0.0
    for n in names:
        y = r[n]
        a, b = y[-per:], y[-2 * per : -per]
        worst = max(worst, float(np.max(np.abs(a - b)) / np.max(np.abs(a))))
    return worst


def foot_time(t, y):
    """Foot of a systolic upstroke: intersection of the tangent at the steepest rise with the
    preceding minimum (the intersecting-tangent method)."""
    i_max = int(np.argmax(np.gradient(y, t)))
    i_min = int(np.argmin(y[: i_max + 1]))
    slope = np.gradient(y, t)[i_max]
    return t[i_max] - (y[i_max] - y[i_min]) / slope


def gamma_linear(c0, c1=0.38, c2=0.26, c3=0.046, rho=1050.0, r_star=0.008):
    """Linear wave speed about the unstressed state (3.11), SI."""
    return np.sqrt(c0 * (c1 * c2 - c3**2) / (c1 * rho * r_star))
