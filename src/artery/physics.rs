//! Physics of the membrane segment: pure functions, no state.
//!
//! Everything here is in the solver's **nondimensional units** (see [`Scales`]): lengths in units of
//! R*, pressures in units of c0/R*, tensions in units of c0, velocities in units of
//! U0 = sqrt(c0/(rho R*)), time in units of R*/U0, density 1. The Zhou-Fung material constants
//! c1, c2, c3 are already nondimensional; the local stiffness c(x) of (7.1) enters as c(x)/c0.
//!
//! Symbols follow the paper (Zhou-Fung membrane, equations (2.6)-(2.10), (5.4), (7.1)).

/// Conversion between SI and the solver's nondimensional units. Built once from the parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Scales {
    /// length scale: R* (m)
    pub length: f64,
    /// pressure scale: c0 / R* (Pa)
    pub pressure: f64,
    /// velocity scale U0 = sqrt(c0 / (rho R*)) (m/s)
    pub velocity: f64,
    /// time scale R* / U0 (s)
    pub time: f64,
    /// flow scale U0 R*^2 (m^3/s)
    pub flow: f64,
    /// tension scale c0 (N/m)
    pub tension: f64,
}

impl Scales {
    /// Scales for a wall of stiffness `c0` (N/m), unstressed radius `r_star` (m), blood density `rho`.
    pub fn new(c0: f64, r_star: f64, rho: f64) -> Self {
        let pressure = c0 / r_star;
        let velocity = (pressure / rho).sqrt();
        Scales { length: r_star, pressure, velocity, time: r_star / velocity, flow: velocity * r_star * r_star, tension: c0 }
    }
}

/// Zhou-Fung constants (2.8): w = c (e^Q - 1), Q = c1 E1^2 + c2 E2^2 + 2 c3 E1 E2.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Material {
    pub c1: f64,
    pub c2: f64,
    pub c3: f64,
}

/// Tensions (2.9), (2.10) and their partial derivatives with respect to the stretches.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tensions {
    /// axial tension T1
    pub t1: f64,
    /// circumferential tension T2
    pub t2: f64,
    /// dT1/dlambda1
    pub t1_l1: f64,
    /// dT1/dlambda2
    pub t1_l2: f64,
    /// dT2/dlambda1
    pub t2_l1: f64,
    /// dT2/dlambda2
    pub t2_l2: f64,
}

/// Zhou-Fung membrane tensions, (2.9) and (2.10):
///
/// T1 = 2 (lambda1/lambda2) c e^Q (c1 E1 + c3 E2),   T2 = 2 (lambda2/lambda1) c e^Q (c3 E1 + c2 E2),
///
/// with E_k = (lambda_k^2 - 1)/2 and Q = c1 E1^2 + c2 E2^2 + 2 c3 E1 E2 (2.8). `c` is the local
/// stiffness c(x) in units of c0. Also returns the four partial derivatives (used by the analytic
/// Jacobian): with a = c1 E1 + c3 E2 = (1/2) dQ/dE1, b = c3 E1 + c2 E2 = (1/2) dQ/dE2,
///
/// dT1/dl1 = 2c e^Q [a/l2 + (l1/l2)(c1 l1 + 2 a^2 l1)],   dT1/dl2 = 2c e^Q [-a l1/l2^2 + (l1/l2)(c3 l2 + 2 a b l2)],
/// dT2/dl1 = 2c e^Q [-b l2/l1^2 + (l2/l1)(c3 l1 + 2 a b l1)], dT2/dl2 = 2c e^Q [b/l1 + (l2/l1)(c2 l2 + 2 b^2 l2)].
pub fn tensions(l1: f64, l2: f64, c: f64, m: &Material) -> Tensions {
    let TensionParts { k, a, b, r12, r21 } = tension_parts(l1, l2, c, m);
    Tensions {
        t1: k * r12 * a,
        t2: k * r21 * b,
        t1_l1: k * (a / l2 + r12 * (m.c1 * l1 + 2.0 * a * a * l1)),
        t1_l2: k * (-a * l1 / (l2 * l2) + r12 * (m.c3 * l2 + 2.0 * a * b * l2)),
        t2_l1: k * (-b * l2 / (l1 * l1) + r21 * (m.c3 * l1 + 2.0 * a * b * l1)),
        t2_l2: k * (b / l1 + r21 * (m.c2 * l2 + 2.0 * b * b * l2)),
    }
}

/// T1 and T2 of [`tensions`] alone, without the derivatives: the residual of a simplified Newton
/// iteration (kept Jacobian) needs only these. The same operations in the same order as in
/// [`tensions`], so the values are bit for bit the same.
#[inline]
pub fn tensions_only(l1: f64, l2: f64, c: f64, m: &Material) -> (f64, f64) {
    let TensionParts { k, a, b, r12, r21 } = tension_parts(l1, l2, c, m);
    (k * r12 * a, k * r21 * b)
}

/// The common factors of [`tensions`] and [`tensions_only`]: k = 2 c e^Q, a = c1 E1 + c3 E2,
/// b = c3 E1 + c2 E2, r12 = l1/l2, r21 = l2/l1 (as l1^2/(l1 l2) and l2^2/(l1 l2): one division).
struct TensionParts {
    k: f64,
    a: f64,
    b: f64,
    r12: f64,
    r21: f64,
}

#[inline(always)]
fn tension_parts(l1: f64, l2: f64, c: f64, m: &Material) -> TensionParts {
    let e1 = 0.5 * (l1 * l1 - 1.0);
    let e2 = 0.5 * (l2 * l2 - 1.0);
    let q = m.c1 * e1 * e1 + m.c2 * e2 * e2 + 2.0 * m.c3 * e1 * e2;
    let inv = 1.0 / (l1 * l2);
    TensionParts { k: 2.0 * c * q.exp(), a: m.c1 * e1 + m.c3 * e2, b: m.c3 * e1 + m.c2 * e2, r12: l1 * l1 * inv, r21: l2 * l2 * inv }
}

/// Stretches (2.6) on a mid-point of the staggered grid: lambda1 = sqrt(1 + R'^2)/S',
/// lambda2 = R/R* (R* = 1 in solver units), from the mid-point values R, R', S'.
#[inline]
pub fn stretches(r: f64, r_x: f64, s_x: f64) -> (f64, f64) {
    ((1.0 + r_x * r_x).sqrt() / s_x, r)
}

/// Local stiffness (7.1) in units of c0: c(x)/c0 = 1 + delta exp(-((x - x*)/sigma)^8),
/// delta = (c_s - c0)/c0. Exactly 1 when delta = 0 (no stent).
#[inline]
pub fn stent_profile(x: f64, delta: f64, x_star: f64, sigma: f64) -> f64 {
    if delta == 0.0 {
        return 1.0;
    }
    let z = (x - x_star) / sigma;
    let z2 = z * z;
    let z4 = z2 * z2;
    1.0 + delta * (-(z4 * z4)).exp()
}

/// T2/R at a free end where R' = R'' = 0 (the left side of Laplace's law (5.4) divided by R):
/// h(lambda2) = T2(lambda1, lambda2)/lambda2 = (2/lambda1) c e^Q (c3 E1 + c2 E2), strictly increasing in
/// lambda2 > 0 (dh/dl2 = (2/l1) c e^Q l2 (c2 + 2 b^2) > 0), so Laplace's law p = h has at most one root.
pub fn laplace_h(l1: f64, l2: f64, c: f64, m: &Material) -> f64 {
    tensions(l1, l2, c, m).t2 / l2
}

/// The uniform Laplace state: the circumferential stretch lambda2 > 0 with R p = T2(lambda1, lambda2),
/// i.e. p = h(lambda2) (see [`laplace_h`]), for a given axial stretch `l1` and pressure `p` (units of
/// c0/R*). Returns `None` when p <= h(0+) (the wall collapses: no positive radius carries that
/// pressure) or when no root is found below lambda2 = 50.
pub fn laplace_stretch(p: f64, l1: f64, c: f64, m: &Material) -> Option<f64> {
    laplace_stretch_counted(p, l1, c, m).0
}

/// [`laplace_stretch`] and the number of tension evaluations it took (bracketing and safeguarded
/// Newton): the root finder's convergence is tested through the count, which falls back to
/// bisection (about 50 more) when the Newton step is wrong.
pub fn laplace_stretch_counted(p: f64, l1: f64, c: f64, m: &Material) -> (Option<f64>, u32) {
    let evals = std::cell::Cell::new(0u32);
    let root = laplace_root(p, l1, c, m, &evals);
    (root, evals.get())
}

fn laplace_root(p: f64, l1: f64, c: f64, m: &Material, evals: &std::cell::Cell<u32>) -> Option<f64> {
    let h = |l2: f64| {
        evals.set(evals.get() + 1);
        laplace_h(l1, l2, c, m) - p
    };
    let mut lo = 1e-9;
    if !(h(lo) < 0.0) {
        return None;
    }
    let mut hi = 1.0;
    while h(hi) < 0.0 {
        lo = hi;
        hi *= 1.5;
        if hi > 50.0 {
            return None;
        }
    }
    // safeguarded Newton (bisection fallback); dh/dl2 from the tension derivatives
    let mut x = 0.5 * (lo + hi);
    for _ in 0..200 {
        evals.set(evals.get() + 1);
        let t = tensions(l1, x, c, m);
        let f = t.t2 / x - p;
        if f == 0.0 {
            return Some(x);
        }
        if f < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let df = t.t2_l2 / x - t.t2 / (x * x);
        let mut xn = x - f / df;
        if !(xn > lo && xn < hi) {
            xn = 0.5 * (lo + hi);
        }
        if (xn - x).abs() <= 1e-15 * x {
            return Some(xn);
        }
        x = xn;
    }
    Some(x)
}

/// Linear wave speed about the unstressed state, paper (3.11):
/// gamma = sqrt(c0 (c1 c2 - c3^2)/(c1 rho R*)); in solver units sqrt((c1 c2 - c3^2)/c1).
pub fn gamma_unstressed(m: &Material) -> f64 {
    ((m.c1 * m.c2 - m.c3 * m.c3) / m.c1).sqrt()
}

/// Long-wave linear speed about a uniform prestressed Laplace state (lambda1, lambda2 = R/R*) of
/// stiffness c, derived in docs/artery-linearisation.md:
///
/// K = dp/dR = [T2_1 (dlambda1/dR) + T2_2]/R - T2/R^2, with dlambda1/dR = -[(T1 - T2)/R + T1_2]/T1_1,
/// c_lin^2 = K R/(2 rho).
///
/// Returns (c_lin, K, T1) in solver units; T1 also gives the dispersive correction
/// c(k)^2 = (K + T1 k^2) R/(2 rho) of the curvature term.
pub fn prestressed_speed(l1: f64, l2: f64, c: f64, m: &Material) -> (f64, f64, f64) {
    let t = tensions(l1, l2, c, m);
    let r = l2;
    let dl1_dr = -((t.t1 - t.t2) / r + t.t1_l2) / t.t1_l1;
    let k = (t.t2_l1 * dl1_dr + t.t2_l2) / r - t.t2 / (r * r);
    ((k * r / 2.0).sqrt(), k, t.t1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (7.1) at points where the eighth power is known exactly: the centre (1 + delta), one and
    /// two half-lengths off (1 + delta e^-1, 1 + delta e^-256), and no stent (exactly 1 however
    /// far from the centre); both sides alike.
    #[test]
    fn stent_profile_matches_7_1_at_known_points() {
        let (xs, sg, d) = (0.04, 0.01, 4.0);
        assert_eq!(stent_profile(xs, d, xs, sg), 1.0 + d);
        for side in [-1.0, 1.0] {
            let one = stent_profile(xs + side * sg, d, xs, sg);
            assert!((one - (1.0 + d * (-1.0f64).exp())).abs() < 1e-14, "{one}");
            let two = stent_profile(xs + side * 2.0 * sg, d, xs, sg);
            assert!((two - (1.0 + d * (-256.0f64).exp())).abs() < 1e-14, "{two}");
            // (x - x*)/sigma = 1.2: 1.2^8 = 4.29981696
            let z = stent_profile(xs + side * 1.2 * sg, d, xs, sg);
            assert!((z - (1.0 + d * (-4.29981696f64).exp())).abs() < 1e-12, "{z}");
        }
        assert_eq!(stent_profile(0.0, 0.0, xs, sg), 1.0);
        assert_eq!(stent_profile(xs, 0.0, xs, sg), 1.0);
        // a softer "stent" (delta < 0) lowers the centre
        assert_eq!(stent_profile(xs, -0.5, xs, sg), 0.5);
    }

    const M: Material = Material { c1: 0.38, c2: 0.26, c3: 0.046 };

    #[test]
    fn tension_derivatives_match_finite_differences() {
        for &(l1, l2, c) in &[(1.0, 1.0, 1.0), (1.2, 1.4, 3.0), (0.9, 1.7, 1.0), (1.05, 0.8, 1000.0)] {
            let t = tensions(l1, l2, c, &M);
            let h = 1e-6;
            let p = tensions(l1 + h, l2, c, &M);
            let q = tensions(l1 - h, l2, c, &M);
            let r = tensions(l1, l2 + h, c, &M);
            let s = tensions(l1, l2 - h, c, &M);
            let fd = [(p.t1 - q.t1) / (2.0 * h), (r.t1 - s.t1) / (2.0 * h), (p.t2 - q.t2) / (2.0 * h), (r.t2 - s.t2) / (2.0 * h)];
            let an = [t.t1_l1, t.t1_l2, t.t2_l1, t.t2_l2];
            for k in 0..4 {
                let scale = an[k].abs().max(c);
                assert!((fd[k] - an[k]).abs() < 1e-7 * scale, "{k}: fd {} an {}", fd[k], an[k]);
            }
        }
    }

    #[test]
    fn tensions_only_are_the_tensions_bit_for_bit() {
        for &(l1, l2, c) in &[(1.0, 1.0, 1.0), (1.2, 1.4, 3.0), (0.9, 1.7, 1.0), (1.05, 0.8, 1000.0), (1.17, 1.62, 1.0)] {
            let t = tensions(l1, l2, c, &M);
            assert_eq!(tensions_only(l1, l2, c, &M), (t.t1, t.t2));
        }
    }

    #[test]
    fn unstressed_state_is_stress_free_and_linear_speed_matches_paper() {
        let t = tensions(1.0, 1.0, 1.0, &M);
        assert_eq!(t.t1, 0.0);
        assert_eq!(t.t2, 0.0);
        // paper: 2.46 m/s for c0 = 2e5 dyn/cm, R* = 0.8 cm, rho = 1.05 g/cm^3
        let s = Scales::new(200.0, 0.008, 1050.0);
        let g = gamma_unstressed(&M) * s.velocity;
        assert!((g - 2.46).abs() < 0.005, "gamma = {g}");
        // the prestressed formula reduces to gamma at the unstressed state
        let (c, _, _) = prestressed_speed(1.0, 1.0, 1.0, &M);
        assert!((c - gamma_unstressed(&M)).abs() < 1e-14);
    }

    /// The root finder ends: at most 64 tension evaluations (measured 5-57) for pressures 0.02 to
    /// 3.14 c0/R* and axial stretches 1 to 1.5, and the root satisfies R p = T2 to round-off. (Its
    /// stopping test, a Newton change below 1e-15 relative, is finer than Newton resolves near the
    /// root, so many roots end in bisection steps: 13-57 evaluations where Newton alone needs about
    /// 6. A sharper test would change the last bits of every membrane run's initial state, which
    /// stay as they are, bit for bit; docs/testing.md.) A stopping test that never holds runs 200.
    #[test]
    fn laplace_root_is_exact_and_ends() {
        let mut worst = 0;
        for &l1 in &[1.0, 1.2, 1.5] {
            for k in 0..40 {
                let p = 0.02 + 0.08 * k as f64;
                let (root, n) = laplace_stretch_counted(p, l1, 1.0, &M);
                let l2 = root.unwrap_or_else(|| panic!("no root at p = {p}, l1 = {l1}"));
                let t = tensions(l1, l2, 1.0, &M);
                assert!((l2 * p - t.t2).abs() <= 3e-14 * t.t2.abs().max(1.0), "p = {p}, l1 = {l1}: R p - T2 = {:e}", l2 * p - t.t2);
                // the bracket takes at least two evaluations (h(1e-9), h(1)), Newton at least one
                assert!(n >= 3, "p = {p}, l1 = {l1}: {n} tension evaluations counted");
                worst = worst.max(n);
            }
        }
        assert!(worst <= 64, "the root finder took {worst} tension evaluations");
    }

    #[test]
    fn laplace_root_and_collapse_threshold() {
        let p = 0.4;
        let l2 = laplace_stretch(p, 1.0, 1.0, &M).unwrap();
        let t = tensions(1.0, l2, 1.0, &M);
        assert!((l2 * p - t.t2).abs() < 1e-13);
        // collapse threshold: h(0+) = -c2 e^{c2/4} at lambda1 = 1
        let pc = -M.c2 * (M.c2 / 4.0).exp();
        assert!(laplace_stretch(pc - 1e-3, 1.0, 1.0, &M).is_none());
        assert!(laplace_stretch(pc + 1e-3, 1.0, 1.0, &M).is_some());
    }
}
