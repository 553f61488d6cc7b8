//! Physics checks of the 1D segment against closed-form results: (a) static Laplace state,
//! (b) linear waves about the unstressed state, (c) linear waves about a prestressed Laplace state
//! (speed derived in docs/artery-linearisation.md), (f) stent profile.
use artery_cosim::artery::{Artery, ArteryParams, WallLaw};
use std::f64::consts::PI;

use artery_cosim::units::MMHG;

/// Laplace's law R p = T2 solved independently of the code under test (no `laplace_radius`, no
/// `physics` tension code): the Zhou-Fung circumferential tension (2.10) written here again from
/// DESIGN.md section 2, in SI units, T2 = 2 (l2/l1) c0 e^Q (c3 E1 + c2 E2), E_k = (l_k^2 - 1)/2,
/// Q = c1 E1^2 + c2 E2^2 + 2 c3 E1 E2, with l1 = L/L* (uniform state: R' = 0, S' = L*/L) and
/// l2 = R/R*; the root of T2(l2)/(l2 R*) - p by bisection on l2 in (1e-3, 50) to 1e-15 relative.
fn independent_laplace_radius(prm: &ArteryParams, p: f64) -> f64 {
    let l1 = prm.length / prm.l_star;
    let t2 = |l2: f64| {
        let (e1, e2) = (0.5 * (l1 * l1 - 1.0), 0.5 * (l2 * l2 - 1.0));
        let q = prm.c1 * e1 * e1 + prm.c2 * e2 * e2 + 2.0 * prm.c3 * e1 * e2;
        2.0 * (l2 / l1) * prm.c0 * q.exp() * (prm.c3 * e1 + prm.c2 * e2)
    };
    let f = |l2: f64| t2(l2) / (l2 * prm.r_star) - p;
    let (mut lo, mut hi) = (1e-3, 50.0);
    assert!(f(lo) < 0.0 && f(hi) > 0.0, "no bracket for the Laplace root at p = {p}");
    while hi - lo > 1e-15 * hi {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi) * prm.r_star
}

/// The independent root against the library's (a mutant in the strain or tension code moves one, not
/// the other), over pressures and prestretches.
#[test]
fn laplace_radius_matches_an_independent_root() {
    for lr in [1.0, 1.1, 1.2, 1.5] {
        for p in [0.0, 2e3, 6e3, 1e4, 95.0 * MMHG, 2e4, 4e4] {
            let prm = ArteryParams { l_star: 0.08 / lr, ..Default::default() };
            let (r_ind, r_lib) = (independent_laplace_radius(&prm, p), prm.laplace_radius(p).unwrap());
            assert!((r_lib / r_ind - 1.0).abs() < 1e-10, "L/L* = {lr}, p = {p}: library {r_lib} vs independent {r_ind}");
        }
    }
}

/// The axial tension that `laplace_wave_speed` returns with the speed: at L = L* (lambda1 = 1,
/// E1 = 0) (2.9) reads T1 = 2 c0 e^Q c3 E2 / lambda2 with E2 = (lambda2^2 - 1)/2, Q = c2 E2^2,
/// written out here about the independent Laplace root at 95 mmHg (and T2 = R p checked with it).
#[test]
fn laplace_wave_speed_returns_the_axial_tension_of_the_state() {
    let prm = ArteryParams::default();
    let p = 95.0 * MMHG;
    let r = independent_laplace_radius(&prm, p);
    let l2 = r / prm.r_star;
    let e2 = 0.5 * (l2 * l2 - 1.0);
    let eq = (prm.c2 * e2 * e2).exp();
    let (t1, t2) = (2.0 * prm.c0 * eq * prm.c3 * e2 / l2, 2.0 * prm.c0 * eq * prm.c2 * e2 * l2);
    assert!((t2 - r * p).abs() <= 1e-9 * t2, "Laplace: T2 = {t2} N/m, R p = {} N/m", r * p);
    let (_, t1_rust) = prm.laplace_wave_speed(p).unwrap();
    assert!((t1_rust - t1).abs() <= 1e-9 * t1, "T1 {t1_rust} N/m vs {t1} N/m");
}

/// The scale of the outlet penalty (docs/stability.md section 7) is the characteristic impedance
/// c/A (rho = 1) of the uniform state at 95 mmHg: in solver units c/U0 over (R/R*)^2, with R the
/// independent Laplace root and U0 = sqrt(c0/(rho R*)). For the tube law, the diastolic state's:
/// c^2 = beta sqrt(A_d)/(2 rho A_d) = 2 E h/(3 rho r_d) against U0^2 = E h/(rho r_d), so sqrt(2/3).
#[test]
fn outlet_impedance_is_that_of_the_uniform_state_at_95_mmhg() {
    let prm = ArteryParams::default();
    let p = 95.0 * MMHG;
    let r = independent_laplace_radius(&prm, p);
    let (c, _) = prm.laplace_wave_speed(p).unwrap();
    let u0 = (prm.c0 / (prm.rho * prm.r_star)).sqrt();
    let want = (c / u0) / (r / prm.r_star).powi(2);
    assert!((prm.reference_impedance() / want - 1.0).abs() < 1e-10, "{} against {want}", prm.reference_impedance());
    let tube = ArteryParams { wall_law: WallLaw::Tube, ..ArteryParams::default() };
    assert!((tube.reference_impedance() - (2.0f64 / 3.0).sqrt()).abs() < 1e-12, "tube law: {}", tube.reference_impedance());
}

/// (a) constant p_u and Q_d = 0 with viscous damping: from the equilibrium at 6 kPa the inlet pressure
/// is raised to 10 kPa (linear ramp over 50 ms, the default input ramp) and held; the segment settles
/// to the uniform radius of Laplace's law R p = T2 (scalar root), rel. error < 1e-4. (Starting from the
/// unstressed state itself is avoided: there T1 = 0, and a fast inflation compresses the wall axially.)
#[test]
fn static_state_settles_to_laplace_radius() {
    let params = ArteryParams { n_cells: 40, mu: 0.5, dt_max: 5e-4, ..Default::default() };
    let p_u = 10_000.0;
    let r_lap = independent_laplace_radius(&params, p_u);
    let mut a = Artery::new(params).unwrap();
    a.equilibrate(6_000.0, 0.0).unwrap();
    assert!((a.r_mid() / r_lap - 1.0).abs() > 0.05, "the test must start away from the answer");
    a.advance(0.05, p_u, 0.0).unwrap();
    a.advance(1.5, p_u, 0.0).unwrap();
    let worst_r = a.r().iter().map(|r| ((r - r_lap) / r_lap).abs()).fold(0.0, f64::max);
    let worst_p = a.p().iter().map(|p| ((p - p_u) / p_u).abs()).fold(0.0, f64::max);
    eprintln!(
        "Laplace radius {r_lap} m; worst rel. error R {worst_r:e}, p {worst_p:e}; u max {:e}",
        a.u().iter().fold(0.0f64, |m, u| m.max(u.abs()))
    );
    assert!(worst_r < 1e-4, "R error {worst_r}");
    assert!(worst_p < 1e-4, "p error {worst_p}");
    // S linear between S(0) = 0 and S(L) = L*
    let l_star = a.params().l_star;
    for (x, s) in a.x().iter().zip(a.s()) {
        assert!((s - x * l_star / a.params().length).abs() < 1e-4 * l_star);
    }
}

/// (a') equilibrate gives the Laplace root itself, and it is an exact steady state of the scheme
/// (inviscid, with through-flow). The inlet condition takes p_u as the total pressure of the inflow,
/// so the uniform static pressure is p = p_u - rho u^2/2 with u = Q_d/(pi R^2), R the Laplace root at p.
#[test]
fn equilibrate_is_laplace_state_and_steady() {
    let params = ArteryParams { n_cells: 100, ..Default::default() };
    let p_u = 95.0 * MMHG;
    let q_d = 5e-5;
    let mut p = p_u;
    let mut r_lap = independent_laplace_radius(&params, p);
    for _ in 0..20 {
        let u = q_d / (std::f64::consts::PI * r_lap * r_lap);
        p = p_u - 0.5 * params.rho * u * u;
        r_lap = independent_laplace_radius(&params, p);
    }
    assert!(p_u - p > 1.0 && p_u - p < 5.0, "dynamic head {} Pa", p_u - p);
    let mut a = Artery::new(params).unwrap();
    a.equilibrate(p_u, q_d).unwrap();
    assert!(((a.r_mid() - r_lap) / r_lap).abs() < 1e-12);
    assert!(((a.q_u() - q_d) / q_d).abs() < 1e-12);
    a.advance(0.05, p_u, q_d).unwrap();
    let drift = a.r().iter().map(|r| ((r - r_lap) / r_lap).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-9, "drift {drift}");
    assert!(((a.q_u() - q_d) / q_d).abs() < 1e-8);
    assert!(((a.p_d() - p) / p).abs() < 1e-9);
}

struct Probe {
    t: Vec<f64>,
    p: Vec<f64>,
    u: Vec<f64>,
}

/// Run a small sin^2 pressure pulse of amplitude `amp` and duration `tau` on top of the equilibrium
/// at `p0`, with an absorbing outlet Q_d = pi R^2 (p_d - p0)/(rho c) + Q0, recording p and u at nodes.
fn pulse_run(params: ArteryParams, p0: f64, amp: f64, tau: f64, c_ref: f64, t_end: f64, probes: &[usize]) -> (Artery, Vec<Probe>) {
    let mut a = Artery::new(params).unwrap();
    a.equilibrate(p0, 0.0).unwrap();
    let r0 = a.r()[0];
    let rho = a.params().rho;
    let z = rho * c_ref / (PI * r0 * r0);
    let dt = a.params().dt_max;
    let mut out: Vec<Probe> = probes.iter().map(|_| Probe { t: vec![], p: vec![], u: vec![] }).collect();
    let steps = (t_end / dt).round() as usize;
    for k in 1..=steps {
        let t = k as f64 * dt;
        let pin = if t < tau { p0 + amp * (PI * t / tau).sin().powi(2) } else { p0 };
        let q_d = (a.p_d() - p0) / z;
        a.advance(dt, pin, q_d).unwrap();
        for (pr, &i) in out.iter_mut().zip(probes) {
            pr.t.push(a.time());
            pr.p.push(a.p()[i] - p0);
            pr.u.push(a.u()[i]);
        }
    }
    (a, out)
}

/// Time centroid of the main pulse (samples above 10 % of the maximum) of a signal.
fn centroid(t: &[f64], v: &[f64]) -> f64 {
    let vmax = v.iter().cloned().fold(f64::MIN, f64::max);
    let (mut s0, mut s1) = (0.0, 0.0);
    for (ti, vi) in t.iter().zip(v) {
        if *vi > 0.1 * vmax {
            s0 += vi;
            s1 += vi * ti;
        }
    }
    s1 / s0
}

fn max_of(v: &[f64]) -> f64 {
    v.iter().cloned().fold(f64::MIN, f64::max)
}

fn check_wave(params: ArteryParams, p0: f64, c_expected: f64, tau: f64, x1: f64, x2: f64, t_end: f64) {
    let n = params.n_cells;
    let len = params.length;
    let rho = params.rho;
    let i1 = (x1 / len * n as f64).round() as usize;
    let i2 = (x2 / len * n as f64).round() as usize;
    let amp = 50.0;
    let (a, pr) = pulse_run(params, p0, amp, tau, c_expected, t_end, &[i1, i2]);
    let xs = a.x();
    let t1 = centroid(&pr[0].t, &pr[0].p);
    let t2 = centroid(&pr[1].t, &pr[1].p);
    let c_meas = (xs[i2] - xs[i1]) / (t2 - t1);
    // Riemann invariants W1 = p + rho c u (carried right), W2 = p - rho c u (should stay ~0)
    let w1: Vec<Vec<f64>> = pr.iter().map(|q| q.p.iter().zip(&q.u).map(|(p, u)| p + rho * c_expected * u).collect()).collect();
    let w2: Vec<f64> = pr[0].p.iter().zip(&pr[0].u).map(|(p, u)| p - rho * c_expected * u).collect();
    // only up to the time the pulse has passed probe 1 plus its duration (before any reflection)
    let k_end = ((t1 + tau) / a.params().dt_max) as usize;
    let w2max = w2[..k_end].iter().fold(0.0f64, |m, w| m.max(w.abs()));
    let (m1, m2) = (max_of(&w1[0]), max_of(&w1[1]));
    eprintln!(
        "expected c = {c_expected:.4} m/s, measured {c_meas:.4} m/s (rel {:+.3e}); W1 peaks {m1:.3} / {m2:.3} Pa (rel {:+.3e}); max |W2| {w2max:.3} Pa; inlet amplitude {amp}",
        c_meas / c_expected - 1.0,
        m2 / m1 - 1.0
    );
    assert!((c_meas / c_expected - 1.0).abs() < 0.02, "speed {c_meas} vs {c_expected}");
    assert!((m2 / m1 - 1.0).abs() < 0.02, "W1 not carried: {m1} -> {m2}");
    assert!(w2max < 0.02 * m1, "W2 = p - rho c u not ~0: {w2max}");
    // a right-going wave has p = rho c u, so W1 = 2 p: twice the inlet pulse amplitude
    assert!((m1 / (2.0 * amp) - 1.0).abs() < 0.02, "W1 at probe 1: {m1} vs 2 x inlet amplitude {amp}");
}

/// (b) a small pulse about the unstressed state travels at gamma = sqrt(c0 (c1 c2 - c3^2)/(c1 rho R*))
/// (2.46 m/s at c0 = 200 N/m), and the Riemann invariant p + rho gamma u is carried unchanged.
/// (The paper prints "p + gamma u"; with u and p in their units the invariant is p + rho gamma u.)
#[test]
fn linear_pulse_about_unstressed_state_travels_at_gamma() {
    let params = ArteryParams { length: 0.3, l_star: 0.3, n_cells: 600, x_star: 0.15, ..Default::default() };
    let gamma = params.gamma_unstressed();
    assert!((gamma - 2.46).abs() < 0.005);
    check_wave(params, 0.0, gamma, 0.02, 0.075, 0.225, 0.125);
}

/// (c) the same about the prestressed Laplace state at 10 kPa (75 mmHg), against the long-wave speed
/// derived in docs/artery-linearisation.md (4.28 m/s here, against gamma = 2.46 m/s).
#[test]
fn linear_pulse_about_prestressed_state_travels_at_derived_speed() {
    let params = ArteryParams { length: 0.6, l_star: 0.6, n_cells: 600, x_star: 0.3, ..Default::default() };
    let p0 = 10_000.0;
    let (c, t1) = params.laplace_wave_speed(p0).unwrap();
    let r0 = params.laplace_radius(p0).unwrap();
    // dispersive correction of the curvature term at the pulse's wave number k ~ 2 pi/(c tau):
    // c(k)^2 = c^2 (1 + T1 k^2 / K), K = 2 rho c^2 / R; must be far below the 2 % tolerance
    let tau = 0.03;
    let k = 2.0 * PI / (c * tau);
    let disp = t1 * k * k / (2.0 * params.rho * c * c / r0);
    eprintln!("prestressed: R = {r0:.5} m, c_lin = {c:.4} m/s, T1 = {t1:.3} N/m, dispersive correction {:.2e}", disp / 2.0);
    assert!(disp / 2.0 < 5e-3);
    assert!(c > 1.5 * params.gamma_unstressed());
    check_wave(params, p0, c, tau, 0.15, 0.4, 0.135);
}

/// (f) the stent profile (7.1): c_s = c0 gives exactly the unstented solution whatever x*, sigma;
/// c_s > c0 stiffens the middle (smaller radius there than at the ends).
#[test]
fn stent_profile_neutral_at_cs_equal_c0_and_stiffens_middle() {
    let base = ArteryParams { n_cells: 100, ..Default::default() };
    let moved = ArteryParams { x_star: 0.02, sigma: 0.005, ..base.clone() };
    let pulse = |t: f64| (80.0 + 40.0 * (PI * t / 0.05).sin().powi(2)) * MMHG;
    let run = |p: ArteryParams| {
        let mut a = Artery::new(p).unwrap();
        a.equilibrate(pulse(0.0), 0.0).unwrap();
        for k in 1..=200 {
            a.advance(1e-4, pulse(k as f64 * 1e-4), 0.0).unwrap();
        }
        a
    };
    let (a, b) = (run(base.clone()), run(moved));
    assert_eq!(a.r(), b.r());
    assert_eq!(a.u(), b.u());
    assert_eq!(a.p(), b.p());
    assert_eq!(a.s(), b.s());

    // stented (with the axial prestretch L* = L/1.2 used for stented runs), static state at 95 mmHg
    let p95 = 95.0 * MMHG;
    for ratio in [10.0, 1000.0] {
        let st = ArteryParams { c_s: ratio * base.c0, l_star: base.length / 1.2, ..base.clone() };
        let mut s = Artery::new(st.clone()).unwrap();
        s.equilibrate(p95, 0.0).unwrap();
        let r_end = s.r()[0];
        let r_uniform = independent_laplace_radius(&ArteryParams { l_star: st.l_star, ..base.clone() }, p95);
        let t1min = s.axial_tension().iter().cloned().fold(f64::MAX, f64::min);
        eprintln!(
            "c_s/c0 = {ratio}: R_end = {r_end:.5} m (uniform Laplace {r_uniform:.5}), R_mid = {:.5} m, R* = {}, min T1 = {t1min:.2} N/m",
            s.r_mid(),
            st.r_star
        );
        // away from the stent the wall is close to the unstented Laplace state (not equal: the stent
        // takes less than its share of the axial stretch, so the free part is stretched a bit more)
        assert!((r_end / r_uniform - 1.0).abs() < 0.02, "end radius {r_end} vs uniform {r_uniform}");
        assert!(s.r_mid() < 0.9 * r_end, "stent must narrow the middle: {} vs {}", s.r_mid(), r_end);
        assert!(t1min > 0.0, "axial tension must stay positive with the prestretch");
        assert!(s.p().iter().all(|p| (p - p95).abs() < 1e-9 * p95), "static, no flow: uniform pressure");
    }
}
