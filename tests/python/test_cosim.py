"""The Rust master `cosim` against a co-simulation loop written here over fmpy's FMU2Slave: the same
FMUs, the same initialisation and the same Gauss-Seidel order must give the same values, with the
inputs held over a step (`--no-extrapolation`) and with the master's default, inputs that follow a
line (fmi2SetRealInputDerivatives): extrapolated from the source's value and output derivative
(fmi2GetRealOutputDerivatives) when the source steps later in the sweep, interpolated to its new
value when it has stepped already."""

import csv
import math
import os
import subprocess

import pytest
from fmuutil import FMU_DIR, ROOT, Unit

TARGET = os.environ.get("CARGO_TARGET_DIR", str(ROOT / "target"))
COSIM = os.path.join(TARGET, "release", "cosim")

# Circulation0D + Windkessel, connected as in tests/cosim_support: (from, output) -> (to, input)
CONNECTIONS = [
    (("circ", "p_u"), ("wk", "p_d")),
    (("wk", "Q_d"), ("circ", "Q_u")),
    (("wk", "p_u"), ("circ", "p_d")),
    (("circ", "Q_d"), ("wk", "Q_u")),
]
ORDER = ["circ", "wk"]  # cycle broken by the command-line order: the 0D side first
RECORD = ["circ.p_u", "circ.Q_d", "circ.p_ao", "circ.p_sv", "wk.p_u", "wk.Q_d", "wk.P_c", "wk.V_in"]
SETS = {"wk": {"R_c": 1.2e7}, "circ": {}}


def cosim_binary():
    if not os.path.exists(COSIM):
        subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "cosim"], cwd=ROOT, check=True)
    return COSIM


def run_cosim(tmp_path, stop, step, algorithm="gauss-seidel", extrapolate=True):
    out = tmp_path / f"{algorithm}-{extrapolate}.csv"
    args = [cosim_binary(), "run", f"circ={FMU_DIR / 'Circulation0D.fmu'}", f"wk={FMU_DIR / 'Windkessel.fmu'}"]
    for (a, x), (b, y) in CONNECTIONS:
        args += ["--connect", f"{a}.{x}={b}.{y}"]
    for name, values in SETS.items():
        for k, v in values.items():
            args += ["--set", f"{name}.{k}={v!r}"]
    args += ["--stop", repr(stop), "--step", repr(step), "--algorithm", algorithm, "--record", ",".join(RECORD), "--out", str(out)]
    if not extrapolate:
        args.append("--no-extrapolation")
    r = subprocess.run(args, check=False, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with open(out) as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time"] + RECORD
    return [[float(x) for x in row] for row in rows[1:]], r.stdout


def run_fmpy(stop, step, extrapolate=False):
    """Gauss-Seidel over FMU2Slave, in the order and with the call sequence the master uses."""
    units = {"circ": Unit("Circulation0D", name="circ"), "wk": Unit("Windkessel", name="wk")}
    values = {}
    start = {}  # the sources' values at the step start
    slope = {}  # their output derivatives there

    def read_outputs(name):
        for (a, x), _ in CONNECTIONS:
            if a == name:
                values[(a, x)] = units[a].get(x)

    def set_inputs(name, only_from=None):
        for src, (b, y) in CONNECTIONS:
            if b == name and (only_from is None or src[0] in only_from):
                units[b].set(**{y: values[src]})

    for name, u in units.items():
        u.slave.setupExperiment(startTime=0.0, stopTime=stop)
        u.set(**SETS[name])
    for u in units.values():
        u.slave.enterInitializationMode()
    done = []
    for name in ORDER:
        set_inputs(name, only_from=done)
        read_outputs(name)
        done.append(name)
    for name in ORDER:
        units[name].slave.exitInitializationMode()
    for name in ORDER:
        read_outputs(name)
    # the initial exchange, then the slopes at t = 0
    for name in ORDER:
        set_inputs(name)

    def read_slopes():
        for (a, x), _ in CONNECTIONS:
            slope[(a, x)] = units[a].slave.getRealOutputDerivatives([units[a].vr(x)], [1])[0]

    def set_line(name, h, stepped):
        """Each input of `name`: the value at the step start and the slope to the end value."""
        for src, (b, y) in CONNECTIONS:
            if b != name:
                continue
            end = values[src] if src[0] in stepped else start[src] + slope[src] * h
            units[b].set(**{y: start[src]})
            units[b].slave.setRealInputDerivatives([units[b].vr(y)], [1], [(end - start[src]) / h])

    if extrapolate:
        read_slopes()

    def row(t):
        return [t] + [units[r.split(".")[0]].get(r.split(".")[1]) for r in RECORD]

    n = max(1, math.ceil(stop / step - 1e-9))
    last_h = stop - (n - 1) * step
    if abs(last_h - step) <= 1e-9 * step:
        last_h = step
    rows = [row(0.0)]
    for i in range(n):
        t = i * step
        h = last_h if i + 1 == n else step
        start = dict(values)
        stepped = []
        for name in ORDER:
            if extrapolate:
                set_line(name, h, stepped)
            else:
                set_inputs(name)
            units[name].slave.doStep(t, h)
            read_outputs(name)
            stepped.append(name)
        if extrapolate:
            read_slopes()
        rows.append(row(stop if i + 1 == n else (i + 1) * step))
    for u in units.values():
        u.slave.terminate()
        u.free()
    return rows


def max_rel_diff(a, b):
    worst = 0.0
    for j in range(1, len(a[0])):
        col_a = [r[j] for r in a]
        col_b = [r[j] for r in b]
        scale = max(max(abs(x) for x in col_a), max(abs(x) for x in col_b), 1e-300)
        worst = max(worst, max(abs(x - y) for x, y in zip(col_a, col_b)) / scale)
    return worst


@pytest.mark.parametrize("extrapolate", [False, True])
@pytest.mark.parametrize("stop,step", [(0.4, 1e-4), (0.25, 3e-4)])
def test_rust_master_and_fmpy_loop_agree(tmp_path, stop, step, extrapolate):
    ours, _ = run_cosim(tmp_path, stop, step, extrapolate=extrapolate)
    theirs = run_fmpy(stop, step, extrapolate=extrapolate)
    assert len(ours) == len(theirs)
    assert [r[0] for r in ours] == pytest.approx([r[0] for r in theirs], rel=1e-12, abs=1e-15)
    d = max_rel_diff(ours, theirs)
    print(
        f"FIGURE master vs fmpy loop, extrapolate {extrapolate}, stop {stop} s, step {step} s: {len(ours)} rows, max relative difference {d:.3e}"
    )
    # the same FMUs, the same calls in the same order, the same floating-point expressions for the
    # lines (slope = (end - start) / h): bit for bit, as the README says
    assert d == 0.0


def test_fmpy_loop_distinguishes_held_from_extrapolated_inputs(tmp_path):
    """The comparison can fail: the master's extrapolating run differs from the held-input loop."""
    ours, _ = run_cosim(tmp_path, 0.25, 3e-4)
    held = run_fmpy(0.25, 3e-4, extrapolate=False)
    assert max_rel_diff(ours, held) > 1e-6


def test_fmpy_loop_distinguishes_jacobi(tmp_path):
    """The comparison can fail: the Jacobi run of the master differs from the Gauss-Seidel loop."""
    ours, _ = run_cosim(tmp_path, 0.1, 1e-4, algorithm="jacobi")
    theirs = run_fmpy(0.1, 1e-4)
    assert max_rel_diff(ours, theirs) > 1e-6
