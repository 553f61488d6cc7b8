"""Long-wave speed about the uniform Laplace state (docs/artery-linearisation.md), written again in
Python from the document (an independent check of the Rust `ArteryParams::laplace_wave_speed`).

c^2 = K R0 / (2 rho), K = { T2_2/R* - T2_1 [(T1 - T2)/R0 + T1_2/R*]/T1_1 }/R0 - T2/R0^2,
with the Zhou-Fung tensions (2.9), (2.10) and their partial derivatives in lambda1, lambda2 at
lambda1 = L/L*, lambda2 = R0/R*, R0 the Laplace root R0 p0 = T2.
"""

import math


def tensions(l1, l2, c0, c1, c2, c3):
    e1, e2 = 0.5 * (l1 * l1 - 1), 0.5 * (l2 * l2 - 1)
    q = c1 * e1 * e1 + c2 * e2 * e2 + 2 * c3 * e1 * e2
    eq = c0 * math.exp(q)
    return 2 * (l1 / l2) * eq * (c1 * e1 + c3 * e2), 2 * (l2 / l1) * eq * (c3 * e1 + c2 * e2)


def laplace_stretch(p, c0, c1, c2, c3, r_star, l1=1.0):
    f = lambda l2: tensions(l1, l2, c0, c1, c2, c3)[1] / (l2 * r_star) - p
    lo, hi = 1e-3, 1.0
    while f(hi) < 0:
        hi *= 1.5
        if hi > 100:
            raise ValueError(f"no Laplace root at p = {p}")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)


def prestressed_wave_speed(p, c0, c1=0.38, c2=0.26, c3=0.046, rho=1050.0, r_star=0.008, l_ratio=1.0):
    """Speed (m/s) of long waves about the uniform state at transmural pressure p (Pa); l_ratio = L/L*."""
    l1 = l_ratio
    l2 = laplace_stretch(p, c0, c1, c2, c3, r_star, l1)
    r0 = l2 * r_star
    t1, t2 = tensions(l1, l2, c0, c1, c2, c3)
    d = 3e-6  # central differences: truncation (d^2) and rounding (eps/d) both ~1e-11 relative here
    t1_1 = (tensions(l1 + d, l2, c0, c1, c2, c3)[0] - tensions(l1 - d, l2, c0, c1, c2, c3)[0]) / (2 * d)
    t1_2 = (tensions(l1, l2 + d, c0, c1, c2, c3)[0] - tensions(l1, l2 - d, c0, c1, c2, c3)[0]) / (2 * d)
    t2_1 = (tensions(l1 + d, l2, c0, c1, c2, c3)[1] - tensions(l1 - d, l2, c0, c1, c2, c3)[1]) / (2 * d)
    t2_2 = (tensions(l1, l2 + d, c0, c1, c2, c3)[1] - tensions(l1, l2 - d, c0, c1, c2, c3)[1]) / (2 * d)
    k = (t2_2 / r_star - t2_1 * ((t1 - t2) / r0 + t1_2 / r_star) / t1_1) / r0 - t2 / r0**2
    return math.sqrt(k * r0 / (2 * rho))


if __name__ == "__main__":
    # the table of docs/artery-linearisation.md
    for p, lr in ((0.0, 1.0), (5e3, 1.0), (1e4, 1.0), (12.7e3, 1.0), (1e4, 1.2), (12.7e3, 1.2)):
        print(f"p0 = {p:8.0f} Pa, L/L* = {lr}: c = {prestressed_wave_speed(p, 200.0, l_ratio=lr):.3f} m/s")
