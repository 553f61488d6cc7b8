//! The stented segment with a mean through-flow against a closed (reflecting) end: with the elastic
//! wall its ringing hardly decays (it grew threefold in 1 s with the Laplace end rows before the
//! summation-by-parts closures, docs/stability.md; what is left is the stent's own slow growth, the
//! Eulerian stiffness c(x)), with the Kelvin-Voigt wall viscosity it decays, the more the larger
//! eta_w: the viscous term is dissipative. Same set-up as examples/inlet_energy.rs:
//! equilibrium at 95 mmHg with Q0 = 100 ml/s, a 20 Pa sin^2 pulse of 10 ms in p_u, then p_u and Q_d
//! constant; c_s = 1000 c0, L* = L/1.2.
use artery_cosim::artery::{Artery, ArteryParams};
use std::f64::consts::PI;

/// Largest |p_d - p_d(0)| in the windows [0.1, 0.2] s and [1.1, 1.2] s.
fn amplitudes(eta_w: f64) -> (f64, f64) {
    let (p0, q, dt) = (95.0 * artery_cosim::units::MMHG, 100e-6, 1e-4);
    let prm = ArteryParams { n_cells: 100, dt_max: dt, l_star: 0.08 / 1.2, c_s: 200.0 * 1000.0, eta_w, ..Default::default() };
    let mut a = Artery::new(prm).unwrap();
    a.equilibrate(p0, q).unwrap();
    let pd0 = a.p_d();
    let (mut early, mut late) = (0.0f64, 0.0f64);
    for k in 1..=12000 {
        let t = k as f64 * dt;
        let pu = if t < 0.01 { p0 + 20.0 * (PI * t / 0.01).sin().powi(2) } else { p0 };
        a.advance(dt, pu, q).unwrap();
        let d = (a.p_d() - pd0).abs();
        if (1000..2000).contains(&k) {
            early = early.max(d);
        }
        if k > 11000 {
            late = late.max(d);
        }
    }
    (early, late)
}

#[test]
fn wall_viscosity_damps_the_stented_ringing() {
    let (e0, l0) = amplitudes(0.0);
    let (e1, l1) = amplitudes(1e-4);
    let (e2, l2) = amplitudes(1e-3);
    eprintln!("elastic: {e0:.2} -> {l0:.2} Pa; eta_w = 1e-4 s: {e1:.2} -> {l1:.2} Pa; eta_w = 1e-3 s: {e2:.2} -> {l2:.2} Pa");
    // elastic: no threefold growth any more (the end rows fed it), but no decay either
    assert!(l0 < 1.5 * e0 && l0 > 0.5 * e0, "elastic stented ringing: {e0} -> {l0} Pa");
    assert!(l1 < 0.8 * e1, "with eta_w = 1e-4 s it decays: {e1} -> {l1} Pa");
    assert!(l2 < 0.5 * l1, "a larger eta_w damps more, it never pumps: {l1} vs {l2} Pa at 1.2 s");
}

/// Free ringing of the unstented segment (n = 40, L* = L, mu = 0) between a held inlet pressure and a
/// closed outlet, after a 40 ms sin^2 pulse of 50 Pa on top of the Laplace state at 10 kPa: the decay
/// rate of the outlet pressure's oscillation, from a least-squares line through ln|extrema| over
/// [0.3, 1.3] s (the higher modes are gone by then: they damp (2m+1)^2 times faster).
fn ringing_decay_rate(eta_w: f64) -> (f64, usize) {
    let (p0, dt) = (10_000.0, 1e-4);
    let prm = ArteryParams { n_cells: 40, dt_max: dt, eta_w, ..Default::default() };
    let mut a = Artery::new(prm).unwrap();
    a.equilibrate(p0, 0.0).unwrap();
    let mut sig = Vec::new();
    for k in 1..=13000 {
        let t = k as f64 * dt;
        let pu = if t < 0.04 { p0 + 50.0 * (PI * t / 0.04).sin().powi(2) } else { p0 };
        a.advance(dt, pu, 0.0).unwrap();
        sig.push((t, a.p_d() - p0));
    }
    let ext: Vec<(f64, f64)> = sig
        .windows(3)
        .filter(|w| {
            w[1].0 >= 0.3 && w[1].1.abs() >= w[0].1.abs() && w[1].1.abs() > w[2].1.abs() && (w[1].1 - w[0].1) * (w[2].1 - w[1].1) <= 0.0
        })
        .map(|w| (w[1].0, w[1].1.abs().ln()))
        .collect();
    let m = ext.len() as f64;
    let (st, sy) = ext.iter().fold((0.0, 0.0), |(a, b), (t, y)| (a + t, b + y));
    let (tm, ym) = (st / m, sy / m);
    let (num, den) = ext.iter().fold((0.0, 0.0), |(a, b), (t, y)| (a + (t - tm) * (y - ym), b + (t - tm) * (t - tm)));
    (-num / den, ext.len())
}

/// The Kelvin-Voigt damping rate that eta_w predicts, measured within 10 %. Derivation (long waves
/// about the uniform state R0, p0; R' the radius perturbation): the viscous tension eta_w c0 dlambda2/dt
/// = eta_w c0 R'_t / R* adds eta_w c0 R'_t / (R* R0) to p = T2/R (the tangential equation sees the T2
/// perturbation only multiplied by R_x, second order). With p' = K R' + eta_w c0 R'_t/(R* R0), the mass
/// equation R'_t = -(R0/2) u_x and momentum u_t = -p_x/rho give R'_tt = (R0/(2 rho)) p'_xx, so a mode
/// cos(k x) obeys s^2 + (eta_w c0 k^2/(2 rho R*)) s + omega0^2 = 0: its amplitude decays at
///   alpha = eta_w c0 k^2 / (4 rho R*),
/// whatever the elastic stiffness K (and the curvature term, which only changes omega0). Held inlet
/// pressure and closed outlet: quarter wave, k = pi/(2L). At eta_w = 1e-3 s: alpha = 2.29 1/s. The
/// elastic wall's own rate (scheme and end closures; ~0) is measured and subtracted.
#[test]
fn kelvin_voigt_damping_rate_matches_the_predicted_rate() {
    let prm = ArteryParams::default();
    let k = PI / (2.0 * prm.length);
    let (a0, n0) = ringing_decay_rate(0.0);
    eprintln!("elastic: decay rate {a0:.4} 1/s ({n0} extrema)");
    assert!(n0 > 20, "the ringing must be resolved: {n0} extrema");
    for eta_w in [1e-3, 2e-3] {
        let predicted = eta_w * prm.c0 * k * k / (4.0 * prm.rho * prm.r_star);
        let (a1, n1) = ringing_decay_rate(eta_w);
        let measured = a1 - a0;
        eprintln!(
            "eta_w = {eta_w} s: decay rate {a1:.4} 1/s ({n1} extrema), minus elastic {measured:.4}, predicted {predicted:.4} (rel {:+.3})",
            measured / predicted - 1.0
        );
        assert!((measured / predicted - 1.0).abs() < 0.1, "eta_w = {eta_w}: damping {measured} 1/s vs predicted {predicted} 1/s");
    }
}
