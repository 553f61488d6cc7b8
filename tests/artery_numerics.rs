//! Numerical checks of the 1D segment: (d) discrete mass conservation, (e) observed orders of
//! convergence in dt and dx, (h) refused parameters and inputs, wall collapse as a clean error, state
//! cloning and serialisation.
use artery_cosim::artery::{Artery, ArteryError, ArteryParams, OutletCondition, WallLaw};
use std::f64::consts::PI;

use artery_cosim::units::MMHG;

fn p_inlet(t: f64) -> f64 {
    let tc = t % 0.8;
    let pulse = if tc < 0.3 { (PI * tc / 0.3).sin().powi(2) } else { 0.0 };
    (80.0 + 40.0 * pulse) * MMHG
}

/// Run the physiological pulse with a resistive outlet, communication steps `hs` (cycled), and
/// return (volume change, BDF-weighted net inflow, trapezoid integral of Q_u - Q_d over the outputs).
fn mass_run(n: usize, dt_max: f64, hs: &[f64], t_end: f64) -> (f64, f64, f64) {
    let params = ArteryParams { n_cells: n, dt_max, ..Default::default() };
    let r_out = 90.0 * MMHG / 8.3e-5;
    let mut a = Artery::new(params).unwrap();
    // start from the steady state of this outlet law, Q_d = p_d/R_out: with the total-pressure inlet
    // p_d = p_u - rho u^2/2 depends on Q_d (fixed point, contracts at once)
    let mut q0 = p_inlet(0.0) / r_out;
    for _ in 0..5 {
        a.equilibrate(p_inlet(0.0), q0).unwrap();
        q0 = a.p_d() / r_out;
    }
    a.equilibrate(p_inlet(0.0), q0).unwrap();
    let v0 = a.volume();
    assert_eq!(v0, a.volume_at_reset());
    let mut trap = 0.0;
    let mut q_prev = a.q_u() - q0;
    let mut k = 0;
    while a.time() < t_end - 1e-12 {
        let h = hs[k % hs.len()].min(t_end - a.time());
        k += 1;
        let q_d = a.p_d() / r_out;
        let t_new = a.time() + h;
        a.advance(h, p_inlet(t_new), q_d).unwrap();
        let q = a.q_u() - q_d;
        trap += 0.5 * h * (q + q_prev);
        q_prev = q;
    }
    (a.volume() - v0, a.net_inflow(), trap)
}

/// (d) the change of V_segment equals the time integral of Q_u - Q_d: exactly (1e-8 relative; measured
/// ~1e-12) with the scheme's own BDF weights, also with varying communication steps (variable-step
/// BDF2); the trapezoid rule on the outputs agrees to O(dt^2).
#[test]
fn mass_is_conserved() {
    // a mix of communication steps: fmpy-like 12.8 ms (128 internal steps), the internal step, odd ones
    let (dv, inflow, _) = mass_run(200, 1e-4, &[0.0128, 1e-4, 3.3e-5, 7.7e-4], 0.25);
    let rel = (dv - inflow).abs() / dv.abs();
    eprintln!("variable steps: dV = {dv:.6e} m^3, BDF net inflow = {inflow:.6e} m^3, rel. difference {rel:.2e}");
    assert!(dv.abs() > 1e-8, "the test needs a real volume change");
    assert!(rel < 1e-8);

    let (dv1, i1, tr1) = mass_run(100, 2e-4, &[2e-4], 0.3);
    let (dv2, i2, tr2) = mass_run(100, 1e-4, &[1e-4], 0.3);
    let (e1, e2) = ((tr1 - dv1).abs() / dv1.abs(), (tr2 - dv2).abs() / dv2.abs());
    eprintln!(
        "trapezoid vs dV: dt = 2e-4: {e1:.3e}, dt = 1e-4: {e2:.3e} (ratio {:.2}); BDF: {:.1e}, {:.1e}",
        e1 / e2,
        (dv1 - i1).abs() / dv1.abs(),
        (dv2 - i2).abs() / dv2.abs()
    );
    assert!((dv1 - i1).abs() < 1e-8 * dv1.abs() && (dv2 - i2).abs() < 1e-8 * dv2.abs());
    assert!(e2 < 1e-3, "trapezoid rule far off: {e2}");
    assert!(e1 / e2 > 3.0 && e1 / e2 < 5.0, "trapezoid discrepancy not O(dt^2): ratio {}", e1 / e2);
}

/// A smooth nonlinear problem: prestressed state at 75 mmHg, a 10 mmHg Gaussian pulse
/// exp(-((t - 15 ms)/5 ms)^2) (C-infinity; 1e-4 of its peak at t = 0), closed outlet, 30 ms (the pulse
/// reaches the closed end and reflects). Returns (R, u, p) at the nodes of the coarsest grid (every `stride`-th node).
fn smooth_run(n: usize, dt: f64, stride: usize) -> Vec<[f64; 3]> {
    let params = ArteryParams { n_cells: n, dt_max: dt, ..Default::default() };
    let p0 = 75.0 * MMHG;
    let mut a = Artery::new(params).unwrap();
    a.equilibrate(p0, 0.0).unwrap();
    let steps = (0.03 / dt).round() as usize;
    for k in 1..=steps {
        let t = k as f64 * dt;
        let pin = p0 + 10.0 * MMHG * (-((t - 0.015) / 0.005).powi(2)).exp();
        a.advance(dt, pin, 0.0).unwrap();
    }
    (0..=n).step_by(stride).map(|i| [a.r()[i], a.u()[i], a.p()[i]]).collect()
}

/// Max-norm errors of (R, u, p) of each solution against a reference solution (same nodes).
fn errors(sols: &[Vec<[f64; 3]>], reference: &[[f64; 3]]) -> Vec<[f64; 3]> {
    sols.iter()
        .map(|s| {
            let mut e = [0.0f64; 3];
            for (x, y) in s.iter().zip(reference) {
                for k in 0..3 {
                    e[k] = e[k].max((x[k] - y[k]).abs());
                }
            }
            e
        })
        .collect()
}

/// Observed orders: per refinement pair, and the mean over the whole range log2(e_0/e_last)/(levels-1).
fn report(what: &str, e: &[[f64; 3]]) {
    for var in 0..3 {
        let name = ["R", "u", "p"][var];
        let pairs: Vec<String> = (0..e.len() - 1).map(|k| format!("{:.2}", (e[k][var] / e[k + 1][var]).log2())).collect();
        let mean = (e[0][var] / e[e.len() - 1][var]).log2() / (e.len() - 1) as f64;
        let errs: Vec<String> = e.iter().map(|x| format!("{:.3e}", x[var])).collect();
        eprintln!("{what} convergence of {name}: max errors {} -> pair orders {} -> mean order {mean:.2}", errs.join(" "), pairs.join(" "));
        assert!(mean > 1.8 && mean < 2.3, "{what}: mean observed order of {name} = {mean}");
    }
}

/// (e) observed order ~2 in dt (n = 100 fixed, dt = 4e-4 ... 5e-5, reference dt = 1.25e-5) and in dx
/// (dt = 1e-5, n = 100 ... 800, reference n = 1600, compared on the n = 100 nodes), max-norm errors of
/// R, u, p at the final time against the reference solution. Individual pairs scatter (dispersive
/// wave phase errors); the mean order over the range is asserted.
#[test]
fn observed_orders_of_convergence() {
    let dts = [4e-4, 2e-4, 1e-4, 5e-5];
    let sols: Vec<_> = dts.iter().map(|&dt| smooth_run(100, dt, 1)).collect();
    let reference = smooth_run(100, 1.25e-5, 1);
    report("dt", &errors(&sols, &reference));
    let ns = [100usize, 200, 400, 800];
    let sols: Vec<_> = ns.iter().map(|&n| smooth_run(n, 1e-5, n / 100)).collect();
    let reference = smooth_run(1600, 1e-5, 16);
    report("dx", &errors(&sols, &reference));
}

fn expect_param(p: ArteryParams, name: &str) {
    match Artery::new(p) {
        Err(ArteryError::Parameter { name: got, message }) => {
            assert_eq!(got, name, "{message}");
            assert!(!message.is_empty());
        }
        other => panic!("{name}: expected a parameter error, got {other:?}"),
    }
}

/// (h) bad parameters are refused, naming the parameter (FMI variable name).
#[test]
fn bad_parameters_are_refused_by_name() {
    let d = ArteryParams::default;
    assert!(d().validate().is_ok());
    expect_param(ArteryParams { n_cells: 3, ..d() }, "n_cells");
    expect_param(ArteryParams { c0: 0.0, ..d() }, "c0");
    expect_param(ArteryParams { c0: -1.0, ..d() }, "c0");
    expect_param(ArteryParams { c0: f64::NAN, ..d() }, "c0");
    expect_param(ArteryParams { r_star: 0.0, ..d() }, "R_star");
    expect_param(ArteryParams { c1: 0.0, ..d() }, "c1");
    expect_param(ArteryParams { c3: 0.4, ..d() }, "c3"); // c1 c2 <= c3^2
    expect_param(ArteryParams { c2: f64::INFINITY, ..d() }, "c2");
    expect_param(ArteryParams { rho: 0.0, ..d() }, "rho");
    expect_param(ArteryParams { mu: -1e-3, ..d() }, "mu");
    expect_param(ArteryParams { length: 0.0, ..d() }, "L");
    expect_param(ArteryParams { l_star: -0.08, ..d() }, "L_star");
    expect_param(ArteryParams { dt_max: 0.0, ..d() }, "dt_max");
    expect_param(ArteryParams { c_s: 0.0, ..d() }, "c_s");
    expect_param(ArteryParams { sigma: 0.0, ..d() }, "sigma");
    expect_param(ArteryParams { x_star: 0.09, ..d() }, "x_star");
    expect_param(ArteryParams { x_star: -0.01, ..d() }, "x_star");
    expect_param(ArteryParams { x_star: f64::NAN, ..d() }, "x_star");
    expect_param(ArteryParams { input_ramp: -1e-3, ..d() }, "input_ramp");
    expect_param(ArteryParams { eta_w: -1e-4, ..d() }, "eta_w");
    expect_param(ArteryParams { eta_w: f64::NAN, ..d() }, "eta_w");
    let e = Artery::new(ArteryParams { n_cells: 2, ..d() }).unwrap_err();
    assert!(e.to_string().starts_with("invalid parameter n_cells:"), "{e}");
}

/// (h) `ArteryParams::validate` at the boundary of every documented range: each real refused as
/// NaN by its name; n_cells in [4, 1e6]; c0, c1, R_star, L, L_star, rho, dt_max, c_s, sigma refused
/// at 0; input_ramp, eta_w, mu accepted at 0 and refused just below; rtol, atol in [0, 0.1], atol
/// only with rtol > 0; x_star in [0, L]; convexity c1 c2 > c3^2; the tube law's E, h, r_d > 0,
/// zeta > -1, alpha in [1, 4/3], no stent and no wall viscosity; zeta and alpha at their defaults
/// with the membrane; the Windkessel's R1 > 0 and C, R2 >= 0.
#[test]
fn every_parameter_range_is_checked_at_its_boundary() {
    type Set = fn(&mut ArteryParams, f64);
    let d = ArteryParams::default;
    // refusals through Artery::new (expect_param), which validates before it allocates
    let refused = expect_param;
    let ok = |p: ArteryParams, what: &str| assert!(p.validate().is_ok(), "{what}: {:?}", p.validate());
    let reals: [(&str, Set); 27] = [
        ("c0", |p, v| p.c0 = v),
        ("c1", |p, v| p.c1 = v),
        ("c2", |p, v| p.c2 = v),
        ("c3", |p, v| p.c3 = v),
        ("R_star", |p, v| p.r_star = v),
        ("L", |p, v| p.length = v),
        ("L_star", |p, v| p.l_star = v),
        ("rho", |p, v| p.rho = v),
        ("mu", |p, v| p.mu = v),
        ("dt_max", |p, v| p.dt_max = v),
        ("c_s", |p, v| p.c_s = v),
        ("x_star", |p, v| p.x_star = v),
        ("sigma", |p, v| p.sigma = v),
        ("input_ramp", |p, v| p.input_ramp = v),
        ("eta_w", |p, v| p.eta_w = v),
        ("rtol", |p, v| p.rtol = v),
        ("atol", |p, v| p.atol = v),
        ("E", |p, v| p.e_wall = v),
        ("h", |p, v| p.h_wall = v),
        ("r_d", |p, v| p.r_d = v),
        ("P_dia", |p, v| p.p_dia = v),
        ("zeta", |p, v| p.zeta = v),
        ("alpha", |p, v| p.alpha = v),
        ("R1", |p, v| p.wk_r1 = v),
        ("C", |p, v| p.wk_c = v),
        ("R2", |p, v| p.wk_r2 = v),
        ("p_out", |p, v| p.wk_p_out = v),
    ];
    let with = |set: Set, v: f64| {
        let mut p = d();
        set(&mut p, v);
        p
    };
    for (name, set) in reals {
        refused(with(set, f64::NAN), name);
        refused(with(set, f64::INFINITY), name);
    }
    ok(d(), "the defaults");
    for (n, good) in [(3, false), (4, true), (1_000_000, true), (1_000_001, false)] {
        let p = ArteryParams { n_cells: n, ..d() };
        if good { ok(p, "n_cells") } else { refused(p, "n_cells") }
    }
    for (name, set) in reals.iter().filter(|(n, _)| ["c0", "c1", "R_star", "L", "L_star", "rho", "dt_max", "c_s", "sigma"].contains(n)) {
        refused(with(*set, 0.0), name);
        refused(with(*set, -1.0), name);
    }
    for (name, set) in reals.iter().filter(|(n, _)| ["input_ramp", "eta_w", "mu"].contains(n)) {
        ok(with(*set, 0.0), name);
        refused(with(*set, -1e-300), name);
    }
    for (rtol, atol, good, name) in [
        (0.0, 0.0, true, ""),
        (0.1, 0.0, true, ""),
        (0.1, 0.1, true, ""),
        (1e-3, 1e-300, true, ""),
        (0.1 * (1.0 + f64::EPSILON), 0.0, false, "rtol"),
        (-1e-300, 0.0, false, "rtol"),
        (1e-3, 0.1 * (1.0 + f64::EPSILON), false, "atol"),
        (1e-3, -1e-300, false, "atol"),
        (0.0, 1e-300, false, "atol"),
    ] {
        let p = ArteryParams { rtol, atol, ..d() };
        if good { ok(p, "rtol, atol") } else { refused(p, name) }
    }
    let l = d().length;
    ok(ArteryParams { x_star: 0.0, ..d() }, "x_star = 0");
    ok(ArteryParams { x_star: l, ..d() }, "x_star = L");
    refused(ArteryParams { x_star: l * (1.0 + f64::EPSILON), ..d() }, "x_star");
    refused(ArteryParams { x_star: -1e-300, ..d() }, "x_star");
    let (c1, c2) = (d().c1, d().c2);
    let c3 = (c1 * c2).sqrt();
    refused(ArteryParams { c3: c3 * (1.0 + 1e-12), ..d() }, "c3");
    refused(ArteryParams { c3: -c3 * (1.0 + 1e-12), ..d() }, "c3");
    ok(ArteryParams { c3: c3 * (1.0 - 1e-12), ..d() }, "c3 just convex");
    // c1 c2 - c3^2 exactly 0 (0.25 * 1 - 0.5^2, exact in binary): not convex
    refused(ArteryParams { c1: 0.25, c2: 1.0, c3: 0.5, ..d() }, "c3");
    // the tube law
    let t = || ArteryParams { wall_law: WallLaw::Tube, ..d() };
    ok(t(), "the tube law's defaults");
    for (name, set) in reals.iter().filter(|(n, _)| ["E", "h", "r_d"].contains(n)) {
        let mut p = t();
        set(&mut p, 0.0);
        refused(p, name);
    }
    refused(ArteryParams { zeta: -1.0, ..t() }, "zeta");
    ok(ArteryParams { zeta: -1.0 + 1e-12, ..t() }, "zeta just above -1");
    ok(ArteryParams { alpha: 1.0, ..t() }, "alpha = 1");
    ok(ArteryParams { alpha: 4.0 / 3.0, ..t() }, "alpha = 4/3");
    refused(ArteryParams { alpha: 1.0 - 1e-12, ..t() }, "alpha");
    refused(ArteryParams { alpha: 4.0 / 3.0 + 1e-12, ..t() }, "alpha");
    refused(ArteryParams { c_s: 2.0 * d().c0, ..t() }, "c_s");
    refused(ArteryParams { eta_w: 1e-4, ..t() }, "eta_w");
    // the membrane ignores the tube law's friction and profile, so it refuses other values
    refused(ArteryParams { zeta: 3.0, ..d() }, "zeta");
    refused(ArteryParams { alpha: 1.1, ..d() }, "alpha");
    ok(ArteryParams { e_wall: 1.0, h_wall: 1.0, r_d: 1.0, ..d() }, "the membrane ignores E, h, r_d");
    // the Windkessel outlet
    let w = |r1: f64, c: f64, r2: f64| ArteryParams { outlet: OutletCondition::Windkessel, wk_r1: r1, wk_c: c, wk_r2: r2, ..d() };
    ok(w(1e7, 1e-9, 1e8), "a Windkessel");
    ok(w(1e7, 0.0, 0.0), "C = R2 = 0");
    refused(w(0.0, 1e-9, 1e8), "R1");
    refused(w(-1.0, 1e-9, 1e8), "R1");
    refused(w(1e7, -1e-300, 1e8), "C");
    refused(w(1e7, 1e-9, -1e-300), "R2");
    ok(ArteryParams { wk_r1: -1.0, wk_c: -1.0, wk_r2: -1.0, ..d() }, "the flow outlet ignores the Windkessel's values");
    // the derived values: the error control's absolute tolerance, the stent contrast of (7.1)
    assert_eq!(ArteryParams { rtol: 1e-3, atol: 0.0, ..d() }.atol_effective(), 1e-3);
    assert_eq!(ArteryParams { rtol: 1e-3, atol: 1e-6, ..d() }.atol_effective(), 1e-6);
    assert_eq!(ArteryParams { c0: 200.0, c_s: 300.0, ..d() }.stent_delta(), 0.5);
    assert_eq!(ArteryParams { c0: 200.0, c_s: 200.0, ..d() }.stent_delta(), 0.0);
}

/// (h) NaN/inf inputs and non-positive step sizes are refused (Input error, state untouched).
#[test]
fn bad_inputs_are_refused() {
    let mut a = Artery::new(ArteryParams { n_cells: 20, ..Default::default() }).unwrap();
    a.equilibrate(1e4, 0.0).unwrap();
    let r = a.r().to_vec();
    for (h, p, q, name) in [
        (1e-3, f64::NAN, 0.0, "p_u"),
        (1e-3, 1e4, f64::INFINITY, "Q_d"),
        (0.0, 1e4, 0.0, "h"),
        (-1.0, 1e4, 0.0, "h"),
        (f64::NAN, 1e4, 0.0, "h"),
    ] {
        match a.advance(h, p, q) {
            Err(ArteryError::Input { name: got, .. }) => assert_eq!(got, name),
            other => panic!("expected input error for {name}, got {other:?}"),
        }
    }
    assert!(matches!(a.equilibrate(f64::NAN, 0.0), Err(ArteryError::Input { .. })));
    assert_eq!(a.r(), &r[..]);
    assert_eq!(a.time(), 0.0);
}

/// (h) a pressure so negative that the wall collapses is an Err(Solver), not a panic, with the state
/// at the last good internal step, which can be resumed.
#[test]
fn wall_collapse_is_a_clean_solver_error() {
    // zero-order hold of the inputs (input_ramp = 0): the collapse happens in the first internal step
    let params = ArteryParams { n_cells: 50, input_ramp: 0.0, ..Default::default() };
    // collapse threshold at the inlet: p < -c2 e^{c2/4} c0/R* (about -6.9 kPa)
    assert!(params.laplace_radius(-6.0e3).is_some());
    assert!(params.laplace_radius(-8.0e3).is_none());
    let mut a = Artery::new(params.clone()).unwrap();
    a.equilibrate(2e3, 0.0).unwrap();
    a.advance(0.01, 2e3, 0.0).unwrap();
    let (t, r) = (a.time(), a.r().to_vec());
    match a.advance(0.01, -2e4, 0.0) {
        Err(ArteryError::Solver { time, message }) => {
            eprintln!("collapse at once: t = {time}: {message}");
            assert_eq!(time, t);
        }
        other => panic!("expected a solver error, got {other:?}"),
    }
    assert_eq!(a.time(), t);
    assert_eq!(a.r(), &r[..]);
    assert!(a.stats().rejected_steps >= 6);
    // resumable
    a.advance(0.01, 2e3, 0.0).unwrap();
    assert!((a.time() - (t + 0.01)).abs() < 1e-15);
    assert!(matches!(a.equilibrate(-2e4, 0.0), Err(ArteryError::Solver { .. })));

    // with the input ramp the outlet flow rises linearly over the step, from 0 to 1 l/s in 0.2 s: the
    // outlet is sucked empty (the flow chokes there) on the way, near t = 0.05 s, after many good
    // steps. (A ramp of the inlet pressure to -20 kPa no longer does: with the mirror-node end rows,
    // R' = 0, the curvature carries a necked inlet, R_0 -> 0.8 mm, where Laplace's law had no root.
    // The axisymmetric membrane is outside its validity there; docs/stability.md.)
    let mut c = Artery::new(ArteryParams { input_ramp: 1.0, ..params }).unwrap();
    c.equilibrate(2e3, 0.0).unwrap();
    match c.advance(0.2, 2e3, 1e-3) {
        Err(ArteryError::Solver { time, message }) => {
            eprintln!("collapse on the ramp: t = {time}: {message}");
            assert!(time > 0.03 && time < 0.1, "{time}");
            assert_eq!(c.time(), time);
            assert!(c.r().iter().all(|r| *r > 0.0 && r.is_finite()));
            assert!(c.stats().steps > 300);
        }
        other => panic!("expected a solver error, got {other:?}"),
    }
    // the state at the last good time is consistent and the model can be re-initialised and continued
    c.equilibrate(0.0, 0.0).unwrap();
    c.advance(1e-3, 0.0, 0.0).unwrap();
}

/// The solver state clones (FMU get/set state) and serialises (postcard, with the kept Jacobian
/// factors of the simplified Newton iteration): the continuations of a clone and of a deserialised
/// copy are both bitwise identical to the original's.
#[test]
fn state_clones_and_serialises() {
    let mut a = Artery::new(ArteryParams { n_cells: 60, ..Default::default() }).unwrap();
    a.equilibrate(p_inlet(0.0), 0.0).unwrap();
    a.advance(0.05, p_inlet(0.05), 0.0).unwrap();
    let bytes = postcard::to_stdvec(&a).unwrap();
    let mut b: Artery = postcard::from_bytes(&bytes).unwrap();
    let mut c = a.clone();
    for k in 1..=20 {
        let t = 0.05 + k as f64 * 1e-3;
        a.advance(1e-3, p_inlet(t), 0.0).unwrap();
        b.advance(1e-3, p_inlet(t), 0.0).unwrap();
        c.advance(1e-3, p_inlet(t), 0.0).unwrap();
    }
    assert_eq!(a.r(), c.r());
    assert_eq!(a.time(), b.time());
    eprintln!("serialised state at n = 60: {} bytes", bytes.len());
    assert_eq!(a.r(), b.r());
    assert_eq!(a.u(), b.u());
    assert_eq!(a.p(), b.p());
    assert_eq!(a.s(), b.s());
}
