"""FMUs written in Python with pythonfmu (tests/python/pyfmu/*.py, built here) in the Rust master.

pythonfmu's binary uses libpython without linking it; cosim loads a libpython with global visibility
for it (src/cosim/python.rs). PyLumped, the Windkessel's inlet pressure with a resistance outlet,
drives Artery1D, and must give what the Windkessel FMU gives with the same inlet and (nearly) the same
outlet; PyCounter and PyReceiver exchange an Integer and a Boolean."""

import csv
import os
import subprocess
import sys
import zipfile

import pytest
from fmpy.ssp.ssd import read_ssd
from fmuutil import FMU_DIR, ROOT
from test_cosim import cosim_binary
from units import ML, MMHG

PYFMU = ROOT / "tests" / "python" / "pyfmu"
UNITS = ROOT / "scripts" / "units.py"
R = 1.1 * MMHG / ML  # PyLumped's outlet resistance, Pa.s/m3


@pytest.fixture(scope="module")
def pyfmus(tmp_path_factory):
    """Builds every model in tests/python/pyfmu with the pythonfmu of this interpreter (scripts/units.py
    goes into each FMU as a project file: pythonfmu imports the model while building, so it is on the
    builder's PYTHONPATH too)."""
    out = tmp_path_factory.mktemp("pyfmu")
    env = dict(os.environ, PYTHONPATH=str(UNITS.parent))
    for script in sorted(PYFMU.glob("Py*.py")):
        cmd = [sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d", str(out), str(UNITS)]
        r = subprocess.run(cmd, check=False, capture_output=True, text=True, env=env)
        assert r.returncode == 0, r.stdout + r.stderr
    return out


def env_with_python(**extra):
    """The environment with this interpreter first on PATH (the one pythonfmu built with), as a user
    who just ran `pythonfmu build` has it."""
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    env.pop("COSIM_LIBPYTHON", None)
    env.update(extra)
    return env


def cosim(args, env=None):
    r = subprocess.run([cosim_binary(), *args], check=False, capture_output=True, text=True, env=env or env_with_python(), timeout=300)
    return r


def read(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return {name: [float(r[i]) for r in rows[1:]] for i, name in enumerate(rows[0])}


RECORD = "artery.p_mid,artery.Q_u,artery.p_d,artery.V_segment,{0}.p_u,{0}.Q_d"


def test_pythonfmu_partner_drives_artery1d(pyfmus, tmp_path):
    # held inputs: the pythonfmu partner takes no input derivatives (the master would give it the
    # mid-step value) while the Windkessel it is compared with does; this test is about importing it
    common = ["--set", "artery.n_cells=40", "--stop", "0.4", "--no-extrapolation"]
    out = tmp_path / "py.csv"
    r = cosim(
        [
            "run",
            f"lumped={pyfmus / 'PyLumped.fmu'}",
            f"artery={FMU_DIR / 'Artery1D.fmu'}",
            *common,
            "--record",
            RECORD.format("lumped"),
            "--out",
            str(out),
        ]
    )
    assert r.returncode == 0, r.stderr
    assert "undefined symbol" not in r.stderr
    py = read(out)
    n = len(py["time"])
    assert n == 4001
    # plausible: the prescribed 80..120 mmHg at the inlet, an outlet pressure in the same range, a
    # systolic inflow, Q_d = p_d / R of the step before
    assert min(py["lumped.p_u"]) == pytest.approx(80 * MMHG, rel=1e-9)
    assert max(py["lumped.p_u"]) == pytest.approx(120 * MMHG, rel=1e-3)
    assert 75 * MMHG < min(py["artery.p_d"]) and max(py["artery.p_d"]) < 130 * MMHG
    assert max(py["artery.Q_u"]) > 1e-4  # > 100 ml/s in systole
    for k in range(1, n):
        assert py["lumped.Q_d"][k] == pytest.approx(py["artery.p_d"][k - 1] / R, rel=1e-12)

    # The Windkessel FMU with the same inlet and R_c = R, a negligible R_p and P_c0 = 0 is the same
    # resistance outlet (Q_d = (p_d - P_c)/R_c with P_c = p_d R_p/(R_c + R_p) ~ 1e-11 p_d)
    out = tmp_path / "wk.csv"
    wk_sets = ["--set", f"wk.R_c={R!r}", "--set", "wk.R_p=1e-3", "--set", "wk.P_c0=0"]
    r = cosim(
        [
            "run",
            f"wk={FMU_DIR / 'Windkessel.fmu'}",
            f"artery={FMU_DIR / 'Artery1D.fmu'}",
            *common,
            *wk_sets,
            "--record",
            RECORD.format("wk"),
            "--out",
            str(out),
        ]
    )
    assert r.returncode == 0, r.stderr
    wk = read(out)
    for a, b in [
        ("artery.p_mid", "artery.p_mid"),
        ("artery.Q_u", "artery.Q_u"),
        ("artery.p_d", "artery.p_d"),
        ("lumped.p_u", "wk.p_u"),
        ("lumped.Q_d", "wk.Q_d"),
    ]:
        scale = max(abs(x) for x in wk[b])
        worst = max(abs(x - y) for x, y in zip(py[a], wk[b], strict=True))
        assert worst <= 1e-10 * scale, f"{a} vs {b}: differs by {worst} (scale {scale})"
        print(f"{a} vs {b}: largest difference {worst:.3e} (scale {scale:.3e})")


def test_libpython_fallback_on_undefined_python_symbol(pyfmus, tmp_path):
    """Without pythonfmu's marker file the binary is still recognised: its load fails with an undefined
    Py* symbol, cosim loads libpython and tries again (`cosim info` only loads)."""
    fmu = tmp_path / "NoMarker.fmu"
    with zipfile.ZipFile(pyfmus / "PyLumped.fmu") as src, zipfile.ZipFile(fmu, "w") as dst:
        for item in src.infolist():
            if item.filename != "resources/slavemodule.txt":
                dst.writestr(item, src.read(item))
    r = cosim(["info", str(fmu)])
    assert r.returncode == 0, r.stderr
    assert "p_u" in r.stdout and "Q_d" in r.stdout


def test_libpython_not_found_is_a_clear_error(pyfmus):
    bad = "/nonexistent/libpython3.99.so.1.0"
    r = cosim(
        ["run", f"lumped={pyfmus / 'PyLumped.fmu'}", f"artery={FMU_DIR / 'Artery1D.fmu'}", "--stop", "0.01"],
        env=env_with_python(COSIM_LIBPYTHON=bad),
    )
    assert r.returncode == 1
    err = r.stderr
    assert "PyLumped.fmu: cannot load the FMU's shared library: the FMU needs libpython loaded with global visibility" in err, err
    assert "built with pythonfmu" in err and f"{bad} (no such file)" in err and "COSIM_LIBPYTHON" in err, err
    assert "panicked" not in err


def test_integer_and_boolean_connections(pyfmus, tmp_path):
    out = tmp_path / "ib.csv"
    fmus = [f"c={pyfmus / 'PyCounter.fmu'}", f"r={pyfmus / 'PyReceiver.fmu'}"]
    args = ["run", *fmus, "--connect", "c.count=r.n", "--connect", "r.flag=c.even", "--set", "c.increment=3"]
    ssp = tmp_path / "ib.ssp"
    r = cosim([*args, "--stop", "0.02", "--step", "0.001", "--out", str(out), "--write-ssp", str(ssp)])
    assert r.returncode == 0, r.stderr
    v = read(out)
    # the system with its Integer and Boolean connections, written as an .ssp: fmpy validates and
    # reads it, and cosim runs it to the same values
    ssd = read_ssd(str(ssp))
    assert {(c.startConnector, c.endConnector) for c in ssd.system.connections} == {("count", "n"), ("even", "flag")}
    r = cosim(["run", "--ssd", str(ssp), "--stop", "0.02", "--step", "0.001", "--out", str(tmp_path / "again.csv")])
    assert r.returncode == 0, r.stderr
    assert read(tmp_path / "again.csv") == v
    assert v["c.count"] == [3.0 * k for k in range(21)]
    # Gauss-Seidel, the counter first: the receiver sees the count of the same communication point
    assert v["r.n_seen"] == v["c.count"]
    assert v["r.flag_seen"] == [1.0 if k % 2 == 0 else 0.0 for k in range(21)]
    assert v["r.total"][-1] == sum(v["c.count"][1:])
    # the very first values come through the initialisation (the receiver's start value is -1, False)
    assert (v["r.n"][0], v["r.flag"][0]) == (0.0, 1.0)
    # Jacobi: one communication step later
    r = cosim([*args, "--stop", "0.005", "--step", "0.001", "--algorithm", "jacobi", "--out", str(out)])
    assert r.returncode == 0, r.stderr
    v = read(out)
    assert v["r.n_seen"][1:] == v["c.count"][:-1]

    r = cosim(["run", *fmus, "--connect", "c.count=r.flag", "--stop", "0.01", "--out", str(out)])
    assert r.returncode == 1
    assert "type mismatch: c.count is Integer but r.flag is Boolean" in r.stderr, r.stderr
    r = cosim(["run", *fmus, "--connect", "c.count=r.total", "--stop", "0.01", "--out", str(out)])
    assert r.returncode == 1
    assert "r.total" in r.stderr and "output connected to output" in r.stderr, r.stderr
