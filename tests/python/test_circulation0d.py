"""Circulation0D run by fmpy's own driver, standalone, against the physiological targets of
../shared/DESIGN.md section 3 (the ranges the default parameter set is calibrated to)."""

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmuutil import FMICallException, Unit, fmu_path
from units import MMHG

ML = 1e-6


@pytest.fixture(scope="module")
def standalone():
    # fmpy's default driver, 10 beats (the DefaultExperiment), 1 ms output interval
    return simulate_fmu(fmu_path("Circulation0D"), start_values={"coupled": False}, output_interval=1e-3)


def last_beat(r, t_c=0.8):
    t = r["time"]
    return r[(t >= t[-1] - t_c - 1e-9)]


def test_runs_ten_beats_by_default(standalone):
    assert standalone["time"][-1] == pytest.approx(8.0)


def test_volume_is_conserved_standalone(standalone):
    v = standalone["V_total"]
    assert np.max(np.abs(v - v[0])) / v[0] < 1e-12


def test_physiological_ranges_in_the_last_beat(standalone):
    b = last_beat(standalone)
    p_ao = b["p_ao"] / MMHG
    assert 110 <= p_ao.max() <= 130, p_ao.max()
    assert 70 <= p_ao.min() <= 90, p_ao.min()
    assert 90 <= p_ao.mean() <= 100, p_ao.mean()
    v = b["V_lv"] / ML
    edv, esv = v.max(), v.min()
    assert 110 <= edv <= 140, edv
    ef = (edv - esv) / edv
    assert 0.55 <= ef <= 0.65, ef
    t = b["time"]
    stroke = np.trapezoid(b["Q_ao"], t) / ML
    co = stroke / 0.8 * 60 / 1000  # l/min
    assert 5.0 <= co <= 6.0, co
    assert stroke == pytest.approx(edv - esv, rel=0.02)
    p_pa = b["p_pa"] / MMHG
    assert 20 <= p_pa.max() <= 30 and 6 <= p_pa.min() <= 14, (p_pa.max(), p_pa.min())
    p_sv = b["p_sv"] / MMHG
    assert 2 <= p_sv.mean() <= 8, p_sv.mean()


def test_valves_never_pass_backflow(standalone):
    assert standalone["Q_ao"].min() >= 0.0
    assert standalone["Q_mv"].min() >= 0.0


def test_coupled_mode_uses_the_inputs():
    # With the segment's flow and pressure held at the standalone values the two modes agree;
    # with a different p_d the coupled run departs.
    a = Unit("Circulation0D", name="standalone")
    a.start(coupled=False)
    b = Unit("Circulation0D", name="coupled")
    b.start(coupled=True)
    c = Unit("Circulation0D", name="coupled-high")
    c.start(coupled=True)
    h = 1e-4
    for _ in range(2000):
        p_u, q_d = a.get("p_u", "Q_d")
        # a segment of zero volume: Q_u = Q_d and p_d = p_u
        b.set(Q_u=q_d, p_d=p_u)
        c.set(Q_u=q_d, p_d=p_u + 10 * MMHG)
        for u in (a, b, c):
            u.step(h)
    pa, pb = a.get("p_u"), b.get("p_u")
    assert abs(pb - pa) / pa < 1e-3  # held inputs lag by one step: O(h) coupling error
    qa, qb, qc = a.get("Q_d"), b.get("Q_d"), c.get("Q_d")
    assert abs(qb - qa) / abs(qa) < 1e-2
    # 10 mmHg more at the segment's outlet drives 10 mmHg / R3 more through L2, R3 (5.2): the
    # inertial time constant L2/R3 is milliseconds, the venous pressure x5 barely moves in 0.2 s.
    r3 = c.get("R3")
    assert qc - qa == pytest.approx(10 * MMHG / r3, rel=0.05)


def test_bad_parameter_is_refused_naming_it():
    with pytest.raises(FMICallException):
        simulate_fmu(fmu_path("Circulation0D"), start_values={"C2": -1e-9}, stop_time=0.1)
    u = Unit("Circulation0D")
    u.slave.setupExperiment(startTime=0.0)
    u.set(t_s=0.9)  # systole longer than the period t_c = 0.8
    u.slave.enterInitializationMode()
    with pytest.raises(FMICallException):
        u.slave.exitInitializationMode()
    assert "t_s" in u.log_text()
