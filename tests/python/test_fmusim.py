"""Each FMU through fmusim, Reference-FMUs' importer (v0.0.39, built by scripts/setup.sh into
$CARGO_TARGET_DIR/fmusim from ../shared/tools/fmusim), against fmpy with the same settings: co-simulation,
parameter sets given as --start-value (Real, Integer, Boolean), an input file, and the FMU state saved
by --final-fmu-state-file and restored by --initial-fmu-state-file. The two importers drive the FMU
with the same call sequence and the same communication points, so the values must agree to the
digits fmusim prints (%.16g).

The output interval is 2^-10 s: the communication points k 2^-10 are exact in binary, so both importers
pass the very same step sizes (an interval like 1e-3 gives steps of 1e-3 +- 1 ulp that the two round
alike too, but the exact grid keeps this test about the importers, not about sub-step counting)."""

import os
import subprocess

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmuutil import ROOT, fmu_path
from units import MMHG

TARGET = os.environ.get("CARGO_TARGET_DIR", str(ROOT / "target"))
FMUSIM = os.path.join(TARGET, "fmusim")
DT = 2.0**-10

# (model identifier, parameter set, stop time, inputs as (name, [(t, value), ...]) or None)
CASES = [
    ("Circulation0D", {"coupled": False}, 1.6, None),
    ("Circulation0D", {"coupled": False, "Es_l": 3.0e8, "t_c": 0.7}, 1.4, None),
    ("Circulation0D", {"Q_u": 8.0e-5}, 0.5, None),  # coupled (default): the inputs at their start values
    ("Windkessel", {}, 1.6, None),
    ("Windkessel", {"R_c": 1.2e7, "C": 5.0e-9, "p_d": 95 * MMHG}, 1.6, None),
    ("Artery1D", {"n_cells": 40}, 0.25, [("p_u", [(0.0, 95 * MMHG), (0.05, 110 * MMHG), (0.25, 110 * MMHG)])]),
    ("Artery1D", {"n_cells": 24, "c0": 500.0, "Q_d": 2.0e-5}, 0.25, [("Q_d", [(0.0, 2.0e-5), (0.1, -1.0e-5), (0.25, -1.0e-5)])]),
    # the standard 1D model: tube law, prescribed inflow Q_in, the Windkessel in the unit
    (
        "Artery1D",
        {"n_cells": 16, "wall_law": 1, "inlet": 1, "outlet": 1, "R1": 2.5e8, "C": 1.75e-10, "R2": 1.87e9, "mu": 4e-3},
        0.25,
        [("Q_in", [(0.0, 0.0), (0.05, 1.0e-5), (0.25, 5.0e-6)])],
    ),
    # the network (the aortic bifurcation compiled in) at a time step that divides fmusim's output step
    ("Network1D", {"dt": 2.0**-11}, 0.25, None),
]


@pytest.fixture(scope="module")
def fmusim():
    if not os.path.exists(FMUSIM):
        pytest.fail(f"{FMUSIM} is missing: scripts/setup.sh builds it (scripts/test.sh runs setup)")
    return FMUSIM


def fmt(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v)


def input_signal(inputs, tmp_path):
    """The piecewise-linear inputs as a CSV for fmusim and a structured array for fmpy, sampled at every
    communication point: an importer interpolating between samples is then at a sample (its value
    exactly), where two interpolation formulas may differ in the last bit between samples, and an
    input one ulp off moves Artery1D's Newton-converged outputs by up to about 1e-10."""
    end = max(t for _, pts in inputs for t, _ in pts)
    times = [k * DT for k in range(round(end / DT) + 1)]
    cols = {name: np.interp(times, [t for t, _ in pts], [v for _, v in pts]) for name, pts in inputs}
    signal = np.array(list(zip(times, *cols.values(), strict=True)), dtype=[("time", float)] + [(n, float) for n in cols])
    path = tmp_path / "input.csv"
    with open(path, "w") as f:
        f.write(",".join(f'"{n}"' for n in ["time", *cols]) + "\n")
        f.writelines(",".join(repr(float(x)) for x in row) + "\n" for row in signal)
    return signal, path


def run_fmusim(exe, fmu, out, stop, start=0.0, values=None, input_csv=None, final_state=None, initial_state=None):
    args = [exe, "--interface-type", "cs", "--start-time", repr(start), "--stop-time", repr(stop), "--output-interval", repr(DT)]
    for k, v in (values or {}).items():
        args += ["--start-value", k, fmt(v)]
    if input_csv:
        args += ["--input-file", str(input_csv)]
    if final_state:
        args += ["--final-fmu-state-file", str(final_state)]
    if initial_state:
        args += ["--initial-fmu-state-file", str(initial_state)]
    args += ["--output-file", str(out), fmu]
    r = subprocess.run(args, check=False, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, f"fmusim failed ({r.returncode}): {r.stdout}{r.stderr}"
    data = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    return data


def compare(sim, ref, what):
    """fmusim's columns against fmpy's result at the same times: equal to fmusim's 16 printed digits."""
    assert len(sim) == len(ref), f"{what}: {len(sim)} rows from fmusim, {len(ref)} from fmpy"
    np.testing.assert_allclose(sim["time"], ref["time"], rtol=0, atol=1e-12, err_msg=what)
    names = [n for n in sim.dtype.names if n != "time"]
    assert names, what
    for n in names:
        scale = max(float(np.max(np.abs(ref[n]))), 1e-300)
        np.testing.assert_allclose(sim[n], ref[n], rtol=2e-15, atol=2e-15 * scale, err_msg=f"{what}: {n}")
    return names


@pytest.mark.parametrize(("ident", "values", "stop", "inputs"), CASES, ids=lambda x: x if isinstance(x, str) else None)
def test_fmusim_agrees_with_fmpy(fmusim, tmp_path, ident, values, stop, inputs):
    fmu = fmu_path(ident)
    signal, csv = input_signal(inputs, tmp_path) if inputs else (None, None)
    sim = run_fmusim(fmusim, fmu, tmp_path / "fmusim.csv", stop, values=values, input_csv=csv)
    names = [n for n in sim.dtype.names if n != "time"]
    ref = simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=stop, output_interval=DT, start_values=values, input=signal, output=names)
    compare(sim, ref, f"{ident} {values}")
    # the run moved: a test of a constant would pass for the wrong reasons
    assert max(float(np.ptp(sim[n])) for n in names) > 0, f"{ident} {values}: every output is constant"


@pytest.mark.parametrize("ident", ["Circulation0D", "Windkessel", "Artery1D"])
def test_fmusim_state_files(fmusim, tmp_path, ident):
    """0 -> t1 saved with --final-fmu-state-file, t1 -> t2 from it with --initial-fmu-state-file: the
    values equal fmpy's uninterrupted run 0 -> t2, and fmpy started from the same state file (its
    fmu_state option) gives them too."""
    values, inputs = {"Circulation0D": ({"coupled": False}, None), "Windkessel": ({"R_c": 1.2e7}, None)}.get(
        ident, ({"n_cells": 32}, [("p_u", [(0.0, 95 * MMHG), (0.4, 115 * MMHG)])])
    )
    t1, t2 = 256 * DT, 512 * DT
    fmu = fmu_path(ident)
    signal, csv = input_signal(inputs, tmp_path) if inputs else (None, None)
    state = tmp_path / "state.bin"
    first = run_fmusim(fmusim, fmu, tmp_path / "a.csv", t1, values=values, input_csv=csv, final_state=state)
    assert state.stat().st_size > 0
    second = run_fmusim(fmusim, fmu, tmp_path / "b.csv", t2, start=t1, input_csv=csv, initial_state=state)
    names = [n for n in first.dtype.names if n != "time"]
    full = simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=t2, output_interval=DT, start_values=values, input=signal, output=names)
    compare(first, full[: len(first)], f"{ident} 0 -> t1")
    compare(second, full[len(first) - 1 :], f"{ident} t1 -> t2 from the state file")
    resumed = simulate_fmu(
        fmu,
        fmi_type="CoSimulation",
        start_time=t1,
        stop_time=t2,
        output_interval=DT,
        input=signal,
        output=names,
        initialize=False,
        fmu_state=state.read_bytes(),
    )
    compare(second, resumed, f"{ident} t1 -> t2, fmpy from fmusim's state file")
