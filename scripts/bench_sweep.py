"""Sweep throughput (cases an hour) against the number of Dask workers on this machine.

For each worker count (default 1 and 2) a fresh LocalCluster (one single-threaded worker process
each) runs the same fixed case set into a fresh results store (nothing skipped); a warm-up case per
worker first (process start, FMUs shipped and cached) is timed apart. A serial row (the cases one
after the other in this process, no Dask) gives the baseline.

  .venv/bin/python scripts/bench_sweep.py                  # 16 cases, n_cells 100, 1 beat, step 1e-4
  .venv/bin/python scripts/bench_sweep.py --cases 8 --n-cells 800 --beats 10   # paper-size cases
"""

from __future__ import annotations

import argparse
import os
import pathlib
import statistics
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import sweep

R3 = 130655939.66670002  # Circulation0D's default peripheral resistance (Pa.s/m3)


def case_set(n_cases, n_cells, beats, step, offset=0):
    """Distinct cases (c0 log-spaced, R3 varied by a few per cent), mid-length statistics measured."""
    return [
        {
            "set": {
                "artery.c0": 100.0 * 10 ** (2 * i / max(n_cases - 1, 1)),
                "artery.n_cells": n_cells,
                "artery.dt_max": step,
                "circulation.R3": R3 * (1 + 0.01 * (i + offset)),
            },
            "stop": beats * sweep.common.T_C,
            "step": step,
            "measure": "mid_stats",
        }
        for i in range(n_cases)
    ]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", type=int, default=16)
    ap.add_argument("--n-cells", type=int, default=100)
    ap.add_argument("--beats", type=float, default=1.0)
    ap.add_argument("--step", type=float, default=1e-4)
    ap.add_argument("--workers", default="1,2", help="comma-separated worker counts (default 1,2)")
    ap.add_argument("--no-serial", action="store_true")
    ap.add_argument("--no-raw", action="store_true", help="skip the plain cosim processes (the machine's ceiling)")
    a = ap.parse_args()
    cases = case_set(a.cases, a.n_cells, a.beats, a.step)
    print(
        f"case set: {a.cases} cases, n_cells {a.n_cells}, {a.beats:g} beats ({a.beats * sweep.common.T_C:g} s simulated), step {a.step:g} s, measure mid_stats"
    )
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        tmp = pathlib.Path(tmp)
        if not a.no_serial:
            t0 = time.time()
            s = sweep.run_sweep(cases, tmp / "serial", serial=True, progress=False)
            rows.append(("serial (no Dask)", 0.0, time.time() - t0, s))
        for w in [int(x) for x in a.workers.split(",")]:
            t0 = time.time()
            cluster, client = sweep.start_local_cluster(w, dashboard=False)
            client.wait_for_workers(w)
            warm = case_set(w, a.n_cells, min(a.beats, 0.25), a.step, offset=1000 + 10 * w)
            sweep.run_sweep(warm, tmp / f"warm-{w}", client=client, progress=False)
            start = time.time() - t0
            t0 = time.time()
            s = sweep.run_sweep(cases, tmp / f"dask-{w}", client=client, progress=False)
            rows.append((f"Dask, {w} worker{'s' if w > 1 else ''}", start, time.time() - t0, s))
            client.close()
            cluster.close()
    raw = {}
    if not a.no_raw:  # the machine's own ceiling: the same cosim commands, w at a time, no Python around them
        import subprocess
        from concurrent.futures import ThreadPoolExecutor

        assets = sweep.Assets(["Circulation0D.fmu", "Artery1D.fmu"])
        with tempfile.TemporaryDirectory(prefix="bench-raw-") as tmp:
            cmds = []
            for i, c in enumerate(sweep.normalize(c) for c in cases):
                cmd = [str(assets.paths["cosim"]), "run", "-q"] + [f"{n}={assets.paths[f]}" for n, f in c["fmus"].items()]
                cmd += [x for k, v in c["set"].items() for x in ("--set", f"{k}={v!r}")]
                cmd += ["--stop", repr(c["stop"]), "--step", repr(c["step"]), "--record", ",".join(c["record"]), "--out", f"{tmp}/{i}.csv"]
                cmds.append(cmd)
            for w in [int(x) for x in a.workers.split(",")]:
                t0 = time.time()
                with ThreadPoolExecutor(w) as pool:
                    assert all(r.returncode == 0 for r in pool.map(lambda c: subprocess.run(c, check=False, capture_output=True), cmds))
                raw[w] = len(cmds) / (time.time() - t0) * 3600
    base = None
    print(f"{'runner':<18} {'start+warm-up s':>15} {'wall s':>8} {'cases/hour':>11} {'per case s':>11} {'cosim s':>8} {'speed-up':>9}")
    for name, start, wall, s in rows:
        assert s.counts["ok"] == len(cases), s.counts
        rate = len(cases) / wall * 3600
        base = base or (rate if name.startswith("Dask, 1") else None)
        per = statistics.mean(r["meta"]["wall_s"] for r in s.records)
        cos = statistics.mean(r["meta"]["cosim_wall_s"] for r in s.records)
        sp = f"{rate / base:.2f}" if base and name.startswith("Dask") else "-"
        print(f"{name:<18} {start:>15.1f} {wall:>8.2f} {rate:>11.0f} {per:>11.3f} {cos:>8.3f} {sp:>9}")
    for w, rate in raw.items():
        print(
            f"{'cosim alone, ' + str(w) + ' at a time':<26} {'':>7} {len(cases) / rate * 3600:>8.2f} {rate:>11.0f}   (no CSV read, no measures: the machine's ceiling)"
        )
    print("(per case: mean wall of a case on its worker, cosim run + CSV read + measures; cosim: the cosim process alone;")
    print(" speed-up against 1 Dask worker)")
    try:
        print(f"load average during the run (1, 5, 15 min): {' '.join(f'{x:.2f}' for x in os.getloadavg())}; cores: {os.cpu_count()}")
    except OSError:
        pass


if __name__ == "__main__":
    main()
