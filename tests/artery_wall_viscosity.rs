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
