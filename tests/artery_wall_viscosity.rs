//! The stented segment with a mean through-flow against a closed (reflecting) end: with the elastic
//! wall its ringing grows (docs/artery-numerics.md section 11, "Stented coupled runs"), with the
//! Kelvin-Voigt wall viscosity eta_w = 1e-4 s it decays. Same set-up as examples/inlet_energy.rs:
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
fn wall_viscosity_stops_the_stented_growth() {
    let (e0, l0) = amplitudes(0.0);
    let (e1, l1) = amplitudes(1e-4);
    eprintln!("elastic: {e0:.2} -> {l0:.2} Pa; eta_w = 1e-4 s: {e1:.2} -> {l1:.2} Pa");
    assert!(l0 > 3.0 * e0, "the elastic stented ringing grows (documented instability): {e0} -> {l0} Pa");
    assert!(l1 < 0.8 * e1, "with eta_w = 1e-4 s it decays: {e1} -> {l1} Pa");
}
