"""The long-wave speed about the uniform Laplace state: the Rust `ArteryParams::laplace_wave_speed`
(printed by examples/wave_speed.rs, built here with cargo) against the independent Python version
scripts/paper/linearisation.py, written again from docs/artery-linearisation.md, to 1e-10 relative
over a grid of pressures (0 to 20 kPa, 150 mmHg), prestretches L/L* (1 to 1.5) and stiffnesses c0."""

import os
import subprocess
import sys

import pytest
from fmuutil import ROOT

sys.path.insert(0, str(ROOT / "scripts" / "paper"))

import linearisation

PRESSURES = [0.0, 1e3, 5e3, 1e4, 12.7e3, 2e4]
RATIOS = [1.0, 1.1, 1.2, 1.5]
TOL = 1e-10


def rust_speeds(c0):
    cmd = ["cargo", "run", "--release", "--quiet", "--example", "wave_speed", "--"]
    args = [repr(c0), ",".join(map(repr, PRESSURES)), ",".join(map(repr, RATIOS))]
    out = subprocess.run(cmd + args, check=False, cwd=ROOT, env=os.environ, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    rows = {}
    for line in out.stdout.splitlines():
        p, lr, c, _ = line.split()
        rows[(float(p), float(lr))] = float(c)
    return rows


@pytest.mark.parametrize("c0", [100.0, 200.0, 5000.0])
def test_rust_wave_speed_matches_the_python_linearisation(c0):
    rust = rust_speeds(c0)
    assert len(rust) == len(PRESSURES) * len(RATIOS)
    worst = 0.0
    for (p, lr), c in rust.items():
        c_py = linearisation.prestressed_wave_speed(p, c0, l_ratio=lr)
        worst = max(worst, abs(c / c_py - 1))
        assert c == pytest.approx(c_py, rel=TOL, abs=0), (p, lr, c, c_py)
    print(f"c0 = {c0} N/m: worst relative difference {worst:.2e}")
    # the unstressed value is the paper's linear speed, gamma = 2.46 m/s at c0 = 200 N/m
    if c0 == 200.0:
        assert rust[(0.0, 1.0)] == pytest.approx(2.46, abs=0.005)
