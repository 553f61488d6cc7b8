"""Two properties of Artery1D's time stepping seen through fmpy (each a check that a one-line bug in
the scheme cannot pass, docs/testing.md):

- a stented segment with a mean through-flow (c_s = 10 c0, L* = L/1.2, 95 mmHg, 100 ml/s): its
  initial state obeys Bernoulli, p + rho u^2/2 = p_u along the segment (frictionless, the inlet takes
  p_u as the total pressure), and it is a steady state of the dynamic scheme (the convective term
  u u_x is not zero here, R and u vary through the stent);
- BDF2 with variable steps: communication steps alternating h, 2h (each one internal step, the
  input p_u(t) set at the step's end) are at least as accurate as constant steps of 2h;
- the input ramp: a long communication step is the linear interpolation of its inputs."""

import math

import numpy as np
import pytest
from fmuutil import Unit
from units import MMHG


def test_stented_through_flow_obeys_bernoulli_and_stays_steady():
    p_u, q = 95 * MMHG, 100e-6
    u = Unit("Artery1D", "bernoulli")
    try:
        u.start(n_cells=100, c_s=2000.0, L_star=0.08 / 1.2, p_u=p_u, Q_d=q)
        rho = u.get("rho")
        p0, u0, r0 = u.get("p_mid", "u_mid", "R_mid")
        for _ in range(500):
            u.step(1e-4)
        p1, u1, r1 = u.get("p_mid", "u_mid", "R_mid")
    finally:
        u.free()
    head = 0.5 * rho * u0 * u0
    print(
        f"mid: R = {r0 * 1e3:.4f} mm, u = {u0:.4f} m/s, rho u^2/2 = {head:.2f} Pa; after 50 ms: dp {p1 - p0:.2e} Pa, du {u1 - u0:.2e} m/s"
    )
    assert q / (math.pi * r0 * r0) == pytest.approx(u0, rel=1e-9)
    assert head > 50.0, "the test needs a large dynamic head in the stent"
    assert abs(p0 + head - p_u) < 1e-6 * p_u, (p0 + head, p_u)
    # measured: dp 0.024 Pa, du -3e-6 m/s (the dynamic rows' steady state differs from the static one's
    # by the discretisation of u u_x at n = 100); with u u_x's sign flipped, p_mid moves by ~rho u^2
    assert abs(p1 - p0) < 1e-3 * head and abs(r1 - r0) < 1e-6 * r0 and abs(u1 - u0) < 1e-4 * u0, (p1 - p0, r1 - r0, u1 - u0)


def pulse(t):
    return 10_000.0 + 1000.0 * math.sin(math.pi * t / 0.1) ** 2 if t < 0.1 else 10_000.0


def run(steps):
    """p_mid at the communication points of `steps` (s); each step one internal BDF step."""
    u = Unit("Artery1D", "bdf")
    try:
        u.start(n_cells=50, dt_max=1e-3, p_u=pulse(0.0), Q_d=0.0)
        t, out = 0.0, []
        for h in steps:
            u.set(p_u=pulse(t + h))
            u.slave.doStep(t, h)
            t += h
            out.append((t, u.get("p_mid")))
    finally:
        u.free()
    return out


def test_variable_step_bdf2_is_as_accurate_as_its_largest_step():
    """Steps alternating h, 2h (step ratios 2 and 1/2) must be at least as accurate as constant steps
    of 2h, against a constant 5e-6 s reference. (Measured, unmutated: alternating 0.57, 0.26 Pa
    against constant-2h 0.95, 0.33 Pa at h = 1e-4, 5e-5 s. The constant-step errors fall at order
    about 1.5 here (0.95, 0.33, 0.15, 0.049 Pa at 2e-4 .. 2.5e-5 s), not 2: docs/testing.md.)"""
    t_end = 0.12
    ref = {round(t, 9): p for t, p in run([5e-6] * round(t_end / 5e-6))}

    def err(steps):
        return max(abs(p - ref[round(t, 9)]) for t, p in run(steps))

    for h in (1e-4, 5e-5):
        alternating, constant = err([h, 2 * h] * round(t_end / (3 * h))), err([2 * h] * round(t_end / (2 * h)))
        print(f"h = {h}: alternating h, 2h {alternating:.3f} Pa, constant 2h {constant:.3f} Pa")
        assert alternating < constant, (h, alternating, constant)


def test_input_ramp_makes_a_long_step_the_linear_interpolation_of_its_inputs():
    """input_ramp (default 1 s, longer than the step): within a 5 ms communication step the inputs go
    linearly from the last values to the new ones, so 5 ms steps are the same run as 0.1 ms steps fed
    the linear interpolation of the 5 ms samples (same internal steps: dt_max = 1e-4 s)."""
    big, small, t_end = 5e-3, 1e-4, 0.1
    m = round(big / small)
    samples = [pulse(k * big) for k in range(round(t_end / big) + 1)]

    def go(h, values):
        u = Unit("Artery1D", "ramp")
        try:
            u.start(n_cells=50, p_u=samples[0], Q_d=0.0)
            out = []
            for k, v in enumerate(values):
                u.set(p_u=v)
                u.slave.doStep(k * h, h)
                out.append(u.get("p_mid"))
        finally:
            u.free()
        return np.array(out)

    a = go(big, samples[1:])
    lin = [samples[k // m] + (k % m + 1) / m * (samples[k // m + 1] - samples[k // m]) for k in range(len(samples[1:]) * m)]
    b = go(small, lin)[m - 1 :: m]
    held = go(small, [samples[k // m + 1] for k in range(len(lin))])[m - 1 :: m]
    d, d_held = np.max(np.abs(a - b)), np.max(np.abs(a - held))
    print(f"5 ms steps vs interpolated 0.1 ms steps: {d:.2e} Pa; vs held 0.1 ms steps: {d_held:.2e} Pa")
    assert d < 1e-6 * np.max(np.abs(a)), d
    assert d_held > 1e3 * d
