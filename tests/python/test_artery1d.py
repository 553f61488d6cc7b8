"""Artery1D through fmpy: the paper's static state against an independent Laplace root, a run driven
by an input signal, bad parameters refused by name, a collapsing wall returned as fmi2Discard."""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi2 import fmi2Discard, fmi2LastSuccessfulTime, fmi2Terminated
from fmuutil import FMICallException, Unit, fmu_path
from units import MMHG

C0, C1, C2, C3, R_STAR = 200.0, 0.38, 0.26, 0.046, 0.008


def laplace_radius(p):
    """R with R p = T2 at lambda1 = 1 (S' = 1, R' = 0), by bisection: an independent check of the FMU."""

    def f(r):
        l2 = r / R_STAR
        e2 = 0.5 * (l2 * l2 - 1)
        t2 = 2 * l2 * C0 * math.exp(C2 * e2 * e2) * C2 * e2
        return t2 - r * p

    lo, hi = R_STAR, 3 * R_STAR
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if f(mid) < 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def test_static_state_is_the_laplace_radius():
    p = 95 * MMHG
    u = Unit("Artery1D")
    u.start(n_cells=40, p_u=p, Q_d=0.0)
    r0 = u.get("R_mid")
    u.step(1e-3, 50)
    r, pm, q = u.get("R_mid", "p_mid", "Q_u")
    assert r == pytest.approx(laplace_radius(p), rel=1e-6)
    assert r == pytest.approx(r0, rel=1e-9)
    assert pm == pytest.approx(p, rel=1e-6)
    assert abs(q) < 1e-12
    u.free()


def test_simulate_fmu_with_an_input_signal():
    t = np.linspace(0, 0.4, 401)
    p_u = (80 + 40 * np.sin(np.pi * np.clip(t / 0.3, 0, 1)) ** 2) * MMHG
    signal = np.array(list(zip(t, p_u, np.full_like(t, 80e-6))), dtype=[("time", float), ("p_u", float), ("Q_d", float)])
    r = simulate_fmu(
        fmu_path("Artery1D"),
        start_values={"n_cells": 100, "p_u": float(p_u[0]), "Q_d": 80e-6},
        input=signal,
        stop_time=0.4,
        output_interval=1e-3,
        output=["Q_u", "p_d", "p_mid", "R_mid", "V_segment"],
    )
    assert r["time"][-1] == pytest.approx(0.4)
    # the pulse reaches mid-length and the outlet: pressures rise well above diastole
    assert r["p_mid"].max() > 110 * MMHG and r["p_d"].max() > 110 * MMHG
    # the wall distends with the pulse and the segment fills
    assert r["R_mid"].max() > r["R_mid"][0] * 1.01
    assert r["V_segment"].max() > r["V_segment"][0] * 1.02
    # mass: the volume change is the integral of Q_u - Q_d (trapezoid rule on 1 ms samples)
    dv = r["V_segment"][-1] - r["V_segment"][0]
    integral = np.trapezoid(r["Q_u"] - 80e-6, r["time"])
    assert dv == pytest.approx(integral, rel=2e-2, abs=1e-8)


@pytest.mark.parametrize(
    "values, name",
    [
        ({"n_cells": 3}, "n_cells"),
        ({"c0": -1.0}, "c0"),
        ({"R_star": 0.0}, "R_star"),
        ({"c3": 0.5}, "c3"),  # c1 c2 = 0.0988 < c3^2
        ({"rho": -1.0}, "rho"),
        ({"L_star": 0.0}, "L_star"),
        ({"sigma": 0.0}, "sigma"),
        ({"rtol": -1e-3}, "rtol"),
        ({"rtol": 0.5}, "rtol"),
        ({"atol": 1e-3}, "atol"),  # an absolute tolerance without error control
    ],
)
def test_bad_parameters_are_refused_naming_them(values, name):
    u = Unit("Artery1D")
    u.slave.setupExperiment(startTime=0.0)
    u.set(**values)
    u.slave.enterInitializationMode()
    with pytest.raises(FMICallException):
        u.slave.exitInitializationMode()
    assert f"parameter {name}" in u.log_text()
    u.free()


def test_a_collapsing_wall_is_a_discard_with_the_last_good_time():
    u = Unit("Artery1D")
    u.start(n_cells=40, p_u=90 * MMHG, Q_d=0.0)
    u.step(1e-3, 5)
    u.set(p_u=-20e3)  # far below the collapse pressure of the membrane
    status = None
    for _ in range(200):
        try:
            u.step(1e-3)
        except FMICallException as e:
            status = e.status
            break
    assert status == fmi2Discard
    t_last = u.slave.getRealStatus(fmi2LastSuccessfulTime)
    assert 0.005 <= t_last < u.time + 1e-3
    assert u.slave.getBooleanStatus(fmi2Terminated)
    assert "discarded; state kept at t" in u.log_text()
    r = u.get("R_mid")
    assert math.isfinite(r) and r > 0
    u.free()


def test_c_s_follows_c0_until_it_is_set():
    # setting only c0 must not leave a "stent" of the default c_s behind
    u = Unit("Artery1D")
    u.start(n_cells=40, c0=100.0, p_u=95 * MMHG, Q_d=0.0)
    assert u.get("c_s") == 100.0
    v = Unit("Artery1D", name="stented")
    v.start(n_cells=40, c0=100.0, c_s=1000.0, p_u=95 * MMHG, Q_d=0.0)
    assert v.get("c_s") == 1000.0
    assert v.get("R_mid") < 0.9 * u.get("R_mid")  # the stent stiffens the middle
    u.free()
    v.free()


def test_error_control_through_fmpy_and_its_statistics():
    """rtol > 0: the solver's counters (local variables) show a controlled run, with larger
    internal steps than dt_max = 1e-4 would allow at fixed steps, and it agrees with the fixed-step
    run to the accuracy the tolerance gives (docs/artery-numerics.md section 12)."""
    t = np.linspace(0, 0.4, 401)
    p_u = (80 + 40 * np.sin(np.pi * np.clip(t / 0.3, 0, 1)) ** 2) * MMHG
    signal = np.array(list(zip(t, p_u, np.full_like(t, 80e-6))), dtype=[("time", float), ("p_u", float), ("Q_d", float)])
    stats = ["solver_steps", "solver_rejected_steps", "solver_error_test_failures", "solver_smallest_step", "solver_largest_step"]
    runs = {}
    for rtol, dt_max in [(0.0, 1e-4), (1e-7, 1e-3)]:
        runs[rtol] = simulate_fmu(
            fmu_path("Artery1D"),
            start_values={"n_cells": 60, "p_u": float(p_u[0]), "Q_d": 80e-6, "rtol": rtol, "dt_max": dt_max},
            input=signal,
            stop_time=0.4,
            output_interval=1e-3,
            output=["p_mid", *stats],
        )
    fixed, controlled = runs[0.0], runs[1e-7]
    assert fixed["solver_steps"][-1] == pytest.approx(4000)
    assert fixed["solver_error_test_failures"][-1] == 0
    assert fixed["solver_smallest_step"][-1] == pytest.approx(1e-4) and fixed["solver_largest_step"][-1] == pytest.approx(1e-4)
    # one step at most a communication step of 1 ms; the controller takes longer steps than 1e-4 s
    assert controlled["solver_largest_step"][-1] > 2e-4
    assert controlled["solver_steps"][-1] < 0.5 * fixed["solver_steps"][-1]
    assert np.all(np.diff(controlled["solver_steps"]) >= 1)
    err = np.max(np.abs(controlled["p_mid"] - fixed["p_mid"])) / np.ptp(fixed["p_mid"])
    print(
        f"controlled: {controlled['solver_steps'][-1]:.0f} steps ({controlled['solver_error_test_failures'][-1]:.0f} rejected), error {err:.2e}"
    )
    assert err < 5e-3
