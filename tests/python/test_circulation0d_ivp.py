"""Circulation0D (through fmpy) against an independent integration of the same equations: the
right-hand side of ../shared/DESIGN.md section 3 (the corrected (4.1), ideal-diode valves, the
activation a(t)) written again here, integrated by scipy's solve_ivp (DOP853, rtol 1e-12) over one
beat from the FMU's initial state (its x1_0..x12_0 start values), with every valve switch an event:
the valve states are frozen between events, and the integration is also broken at t_s and t_c (the
kinks of a(t)). The FMU runs standalone with dt_max = 2e-5 s (its RK4 error is then below 1e-10 of
each signal's scale). Every output that is a state or a flow must agree to 1e-8 of its scale (the
largest |value| over the beat) at every millisecond. The stored numbers of src/circulation/tests.rs
stay as regression; this is the check against a source that does not share the code."""

import math

import numpy as np
import pytest
from fmuutil import Unit, description, fmu_path
from scipy.integrate import solve_ivp

TOL = 1e-8
DT_MAX = 2e-5
H = 1e-3


def parameters():
    md = description(fmu_path("Circulation0D"))
    return {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter" and v.type == "Real"}


def activation(p, t):
    tau = t % p["t_c"]
    return 0.5 * (1 - math.cos(2 * math.pi * tau / p["t_s"])) if tau < p["t_s"] else 0.0


def drives(p, t, x):
    """z1..z4 (aortic, tricuspid, pulmonary, mitral) and the isovolumic pressures P_l, P_r."""
    a = activation(p, t)
    pl = p["U0_l"] * a + (p["Ed_l"] + p["Es_l"] * a) * (x[11] - p["V0_l"])
    pr = p["U0_r"] * a + (p["Ed_r"] + p["Es_r"] * a) * (x[5] - p["V0_r"])
    return np.array([pl - x[0], x[4] - pr, pr - x[6], x[10] - pl]), pl, pr


def rhs(p, s):
    r = [p["R_l"] + p["R1"], p["R4"], p["R_r"] + p["R5"], p["R8"]]

    def f(t, x):
        z, _, _ = drives(p, t, x)
        q = [s[i] * z[i] / r[i] for i in range(4)]
        x1, x2, x3, x4, x5, _, x7, x8, x9, x10, x11, _ = x
        return [
            (q[0] - x2) / p["C1"],
            (x1 - p["R2"] * x2 - x3) / p["L1"],
            (x2 - x4) / p["C2"],
            (x3 - p["R3"] * x4 - x5) / p["L2"],
            (x4 - q[1]) / p["C3"],
            q[1] - q[2],
            (q[2] - x8) / p["C4"],
            (x7 - p["R6"] * x8 - x9) / p["L3"],
            (x8 - x10) / p["C5"],
            (x9 - p["R7"] * x10 - x11) / p["L4"],
            (x10 - q[3]) / p["C6"],
            q[3] - q[0],
        ]

    return f


def independent_beat(p, times):
    """x(t) at `times` (one beat from t = 0) by solve_ivp with the valve switches as events."""
    x = np.array([p[f"x{i}_0"] for i in range(1, 13)])
    scale = np.array([1e4, 1e-4, 1e4, 1e-4, 1e3, 1e-4, 1e3, 1e-4, 1e3, 1e-4, 1e3, 1e-4])
    s = [1.0 if z > 0 else 0.0 for z in drives(p, 0.0, x)[0]]
    breaks = [0.0, p["t_s"], p["t_c"]]
    out = np.full((len(times), 12), np.nan)
    t0, switches = 0.0, 0
    for t_end in breaks[1:]:
        while t0 < t_end - 1e-15:
            events = []
            for i in range(4):

                def ev(t, y, i=i):
                    return drives(p, t, y)[0][i]

                ev.terminal = True
                ev.direction = -1.0 if s[i] else 1.0
                events.append(ev)
            sol = solve_ivp(rhs(p, s), (t0, t_end), x, method="DOP853", rtol=1e-12, atol=1e-13 * scale, dense_output=True, events=events)
            assert sol.success, sol.message
            t1 = sol.t[-1]
            sel = (times >= t0) & (times <= t1)
            out[sel] = sol.sol(times[sel]).T
            x = sol.y[:, -1]
            if sol.status == 1:  # a valve switched
                for i in range(4):
                    if len(sol.t_events[i]):
                        s[i] = 1.0 - s[i]
                        switches += 1
            t0 = t1
    return out, switches


@pytest.fixture(scope="module")
def beat():
    p = parameters()
    u = Unit("Circulation0D", "ivp")
    n = round(p["t_c"] / H)
    times = np.arange(n + 1) * H
    names = ["p_ao", "p_u", "Q_d", "p_sv", "V_rv", "p_pa", "p_pv", "V_lv", "Q_ao", "Q_mv", "V_total"]
    try:
        u.start(coupled=False, dt_max=DT_MAX)
        rows = [u.get(*names)]
        for _ in range(n):
            u.step(H)
            rows.append(u.get(*names))
    finally:
        u.free()
    fmu = {k: np.array([r[j] for r in rows]) for j, k in enumerate(names)}
    x, switches = independent_beat(p, times)
    return p, fmu, x, switches


def test_one_beat_matches_solve_ivp_of_the_design_equations(beat):
    _, fmu, x, switches = beat
    assert not np.isnan(x).any()
    assert switches >= 8, f"a beat opens and closes each of the 4 valves: {switches} switches"
    ind = {
        "p_ao": x[:, 0],
        "p_u": x[:, 2],
        "Q_d": x[:, 3],
        "p_sv": x[:, 4],
        "V_rv": x[:, 5],
        "p_pa": x[:, 6],
        "p_pv": x[:, 10],
        "V_lv": x[:, 11],
    }
    worst = {}
    for k, v in ind.items():
        err = np.max(np.abs(fmu[k] - v)) / np.max(np.abs(v))
        worst[k] = err
    print({k: f"{e:.2e}" for k, e in worst.items()})
    assert all(e < TOL for e in worst.values()), worst


def test_valve_flows_and_volume_match(beat):
    p, fmu, x, _ = beat
    times = np.arange(len(x)) * H
    zs = np.array([drives(p, t, xi)[0] for t, xi in zip(times, x)])
    q_ao = np.maximum(zs[:, 0], 0.0) / (p["R_l"] + p["R1"])
    q_mv = np.maximum(zs[:, 3], 0.0) / p["R8"]
    for name, v in (("Q_ao", q_ao), ("Q_mv", q_mv)):
        err = np.max(np.abs(fmu[name] - v)) / np.max(np.abs(v))
        print(f"{name}: {err:.2e}")
        assert err < TOL, (name, err)
    c = [p[f"C{i}"] for i in range(1, 7)]
    v_tot = c[0] * x[:, 0] + c[1] * x[:, 2] + c[2] * x[:, 4] + c[3] * x[:, 6] + c[4] * x[:, 8] + c[5] * x[:, 10] + x[:, 5] + x[:, 11]
    assert np.max(np.abs(fmu["V_total"] - v_tot)) / v_tot[0] < TOL
