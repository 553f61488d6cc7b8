"""The Kelvin-Voigt damping rate through fmpy: Artery1D (n = 40, L* = L, mu = 0) rings between a held
inlet pressure and a closed outlet after a 40 ms sin^2 pulse of 50 Pa on the Laplace state at 10 kPa;
the decay rate of p_d's oscillation (least squares through ln|extrema| over [0.3, 1.3] s), less the
elastic wall's, against alpha = eta_w c0 k^2 / (4 rho R*), k = pi/(2L), within 10 % (the derivation:
tests/artery_wall_viscosity.rs, docs/testing.md). Measured in Rust: +2.9 % at eta_w = 1e-3 s."""

import math

import numpy as np
from fmuutil import Unit

P0, DT, N_STEPS = 10_000.0, 1e-4, 13_000


def decay_rate(eta_w):
    u = Unit("Artery1D", f"kv{eta_w}")
    try:
        u.start(n_cells=40, dt_max=DT, eta_w=eta_w, p_u=P0, Q_d=0.0)
        t = np.arange(1, N_STEPS + 1) * DT
        sig = np.empty(N_STEPS)
        for k, tk in enumerate(t):
            u.set(p_u=P0 + 50.0 * math.sin(math.pi * tk / 0.04) ** 2 if tk < 0.04 else P0)
            u.step(DT)
            sig[k] = u.get("p_d") - P0
        c0, rho, r_star, length = u.get("c0", "rho", "R_star", "L")
    finally:
        u.free()
    a = np.abs(sig)
    i = np.arange(1, N_STEPS - 1)
    ext = i[(t[i] >= 0.3) & (a[i] >= a[i - 1]) & (a[i] > a[i + 1]) & ((sig[i] - sig[i - 1]) * (sig[i + 1] - sig[i]) <= 0)]
    slope = np.polyfit(t[ext], np.log(a[ext]), 1)[0]
    return -slope, len(ext), (c0, rho, r_star, length)


def test_kelvin_voigt_damping_rate_through_fmpy():
    a0, n0, (c0, rho, r_star, length) = decay_rate(0.0)
    assert n0 > 20
    eta_w = 1e-3
    a1, _, _ = decay_rate(eta_w)
    k = math.pi / (2 * length)
    predicted = eta_w * c0 * k * k / (4 * rho * r_star)
    print(f"elastic {a0:.4f} 1/s, eta_w = {eta_w} s: {a1:.4f} 1/s, difference {a1 - a0:.4f}, predicted {predicted:.4f}")
    assert abs((a1 - a0) / predicted - 1) < 0.1, (a1 - a0, predicted)
