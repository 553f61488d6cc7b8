//! The time-stepping driver of [`Artery`] against expected values that do not come from it: the
//! sub-step rule and the BDF2 growth bound counted by hand, the input ramp and the input slopes
//! against the same steps taken one by one, the mass balance against the test's own BDF2 formula
//! over the recorded volumes, the output derivatives against the derivative of the interpolating
//! polynomial through the recorded states, the outlet Windkessel against its equations, the
//! predictor against Lagrange extrapolation, and the errors by their messages. Small grids (10-12
//! cells), well under a second in all.
use super::*;
use crate::units::MMHG;

const P0: f64 = 90.0 * MMHG;
const Q0: f64 = 5e-5;

fn params(n: usize) -> ArteryParams {
    ArteryParams { n_cells: n, dt_max: 1e-3, ..ArteryParams::default() }
}

fn seg(prm: ArteryParams) -> Artery {
    let mut a = Artery::new(prm).unwrap();
    a.equilibrate(P0, Q0).unwrap();
    a
}

/// The node profiles (u, p, R, S), SI.
fn profiles(a: &Artery) -> Vec<f64> {
    [a.u(), a.p(), a.r(), a.s()].concat()
}

/// Inputs that move: a beat-like inlet pressure and outlet flow at time t.
fn inputs(t: f64) -> (f64, f64) {
    (P0 * (1.0 + 0.2 * (40.0 * t).sin()), Q0 * (1.0 + 0.5 * (25.0 * t).cos()))
}

/// The derivative at t[k] of the polynomial through (t[k-m..=k], y[k-m..=k]) (Lagrange), m = 1 or 2.
fn backward_derivative(t: &[f64], y: &[f64], m: usize) -> f64 {
    let k = t.len() - 1;
    let pts: Vec<usize> = (k - m..=k).collect();
    let mut d = 0.0;
    for &j in &pts {
        // d/dt of the Lagrange basis polynomial of node j at t[k]
        let mut dl = 0.0;
        for &i in &pts {
            if i == j {
                continue;
            }
            let mut term = 1.0 / (t[j] - t[i]);
            for &l in &pts {
                if l != i && l != j {
                    term *= (t[k] - t[l]) / (t[j] - t[l]);
                }
            }
            dl += term;
        }
        d += y[j] * dl;
    }
    d
}

#[test]
fn a_communication_step_is_equal_internal_steps_of_at_most_dt_max_landing_on_its_end() {
    let mut a = seg(params(10));
    let s0 = a.stats();
    assert_eq!((s0.steps, s0.newton_iterations, s0.smallest_step, s0.largest_step), (0, 0, 0.0, 0.0));
    // 2.5 dt_max: three equal steps
    a.advance(2.5e-3, P0, Q0).unwrap();
    let s = a.stats();
    assert_eq!(s.steps, 3);
    assert_eq!(a.time(), 2.5e-3);
    assert!((s.smallest_step - 2.5e-3 / 3.0).abs() < 1e-18 && (s.largest_step - 2.5e-3 / 3.0).abs() < 1e-18, "{s:?}");
    assert!(s.newton_iterations >= 3 && s.jacobians > s0.jacobians && (1..=12).contains(&s.max_iterations_per_step), "{s:?}");
    // within a relative 1e-9 of 3 dt_max: three steps (each a little longer than dt_max); beyond: four
    let t = a.time();
    a.advance(3e-3 * (1.0 + 1e-10), P0, Q0).unwrap();
    assert_eq!(a.stats().steps, 6);
    assert_eq!(a.time(), t + 3e-3 * (1.0 + 1e-10));
    a.advance(3e-3 * (1.0 + 1e-8), P0, Q0).unwrap();
    assert_eq!(a.stats().steps, 10);
    // a step at most twice the one before (BDF2 zero stability): after 1e-4, 1e-3 is 2e-4 + 4e-4 + 4e-4
    a.advance(1e-4, P0, Q0).unwrap();
    let n0 = a.stats().steps;
    a.advance(1e-3, P0, Q0).unwrap();
    assert_eq!(a.stats().steps - n0, 3);
    let s = a.stats();
    assert_eq!(s.smallest_step, 1e-4);
    assert!((s.largest_step - 1e-3 * (1.0 + 1e-10)).abs() < 1e-18, "{s:?}");
    assert_eq!(a.stats().rejected_steps, 0);
}

#[test]
fn the_input_ramp_is_the_line_from_the_inputs_before_over_its_first_seconds() {
    // ramp 2 ms within a 4 ms step (four internal steps): the inputs at the ends of the internal steps
    // are half way, then the new ones; the same as four steps taken one by one with those inputs
    let (p1, q1) = (100.0 * MMHG, 8e-5);
    let mut a = seg(ArteryParams { input_ramp: 2e-3, ..params(10) });
    let mut b = seg(ArteryParams { input_ramp: 0.0, ..params(10) });
    a.advance(4e-3, p1, q1).unwrap();
    b.advance(1e-3, P0 + 0.5 * (p1 - P0), Q0 + 0.5 * (q1 - Q0)).unwrap();
    b.advance(3e-3, p1, q1).unwrap();
    assert_eq!(a.stats().steps, 4);
    assert_eq!(profiles(&a), profiles(&b));
    assert_eq!((a.p_u_applied, a.q_d_applied), (p1, q1));
    // the default ramp (1 s, longer than the step) spans the whole communication step
    let mut a = seg(params(10));
    let mut b = seg(ArteryParams { input_ramp: 0.0, ..params(10) });
    a.advance(3e-3, p1, q1).unwrap();
    for k in 1..=3 {
        let w = k as f64 / 3.0;
        let (p, q) = if k == 3 { (p1, q1) } else { (P0 + w * (p1 - P0), Q0 + w * (q1 - Q0)) };
        b.advance(1e-3, p, q).unwrap();
    }
    assert_eq!(profiles(&a), profiles(&b));
}

#[test]
fn input_slopes_give_each_internal_step_the_inputs_line_at_its_end() {
    let (p1, q1, dp, dq) = (92.0 * MMHG, 6e-5, 2e4, 3e-3);
    let mut a = seg(params(10));
    let mut b = seg(ArteryParams { input_ramp: 0.0, ..params(10) });
    a.advance_extrapolated(2e-3, p1, q1, [Some(dp), Some(dq)]).unwrap();
    b.advance(1e-3, p1 + dp * 1e-3, q1 + dq * 1e-3).unwrap();
    b.advance(1e-3, p1 + dp * 2e-3, q1 + dq * 2e-3).unwrap();
    assert_eq!(profiles(&a), profiles(&b));
    assert_eq!(a.q_out(), q1 + dq * 2e-3);
    // a slope for p_u only: Q_d ramped from the value before
    let mut a = seg(params(10));
    let mut b = seg(ArteryParams { input_ramp: 0.0, ..params(10) });
    a.advance_extrapolated(2e-3, p1, q1, [Some(dp), None]).unwrap();
    b.advance(1e-3, p1 + dp * 1e-3, Q0 + 0.5 * (q1 - Q0)).unwrap();
    b.advance(1e-3, p1 + dp * 2e-3, q1).unwrap();
    assert_eq!(profiles(&a), profiles(&b));
    // and for Q_d only
    let mut a = seg(params(10));
    let mut b = seg(ArteryParams { input_ramp: 0.0, ..params(10) });
    a.advance_extrapolated(2e-3, p1, q1, [None, Some(dq)]).unwrap();
    b.advance(1e-3, P0 + 0.5 * (p1 - P0), q1 + dq * 1e-3).unwrap();
    b.advance(1e-3, p1, q1 + dq * 2e-3).unwrap();
    assert_eq!(profiles(&a), profiles(&b));
}

#[test]
fn the_volume_changes_by_the_boundary_fluxes_with_the_schemes_bdf_weights() {
    let n = 12;
    let prm = ArteryParams { input_ramp: 0.0, ..params(n) };
    let dx = prm.length / n as f64;
    let mut a = seg(prm);
    assert_eq!(a.volume_rate(), 0.0);
    let trapezoid = |a: &Artery| {
        let r = a.r();
        PI * dx * (0.5 * r[0] * r[0] + r[1..n].iter().map(|v| v * v).sum::<f64>() + 0.5 * r[n] * r[n])
    };
    assert!((a.volume() - trapezoid(&a)).abs() < 1e-15 * a.volume());
    assert_eq!(a.volume_at_reset(), a.volume());
    let h = 1e-3;
    let mut v = vec![a.volume()];
    let mut qmax = 0.0f64;
    for k in 1..=30 {
        let (p, q) = inputs(k as f64 * h);
        a.advance(h, p, q).unwrap();
        v.push(a.volume());
        assert!((a.volume() - trapezoid(&a)).abs() < 1e-15 * a.volume());
        assert_eq!(a.q_out(), q);
        assert_eq!(a.volume_rate(), a.q_u() - a.q_out());
        // BDF1 for the first step after the equilibrium, then BDF2 with equal steps
        let dvdt = if k == 1 { (v[1] - v[0]) / h } else { (1.5 * v[k] - 2.0 * v[k - 1] + 0.5 * v[k - 2]) / h };
        qmax = qmax.max(a.q_u().abs());
        assert!((dvdt - (a.q_u() - q)).abs() < 1e-7 * qmax, "step {k}: dV/dt {dvdt:e}, Q_u - Q_d {:e}", a.q_u() - q);
        let drift = a.volume() - a.volume_at_reset() - a.net_inflow();
        assert!(drift.abs() < 1e-12 * a.volume(), "step {k}: volume - net inflow drifts by {drift:e} m^3");
    }
    // Q_u is not the inlet node's flow pi R_0^2 u_0 (O(dx) apart), which q_u_node is
    assert_eq!(a.q_u_node(), PI * a.r()[0] * a.r()[0] * a.u()[0]);
}

#[test]
fn output_rates_are_the_derivatives_of_the_polynomial_through_the_last_states() {
    for n in [10usize, 11] {
        let mut a = seg(ArteryParams { input_ramp: 0.0, ..params(n) });
        let mid = |v: &[f64]| if n % 2 == 0 { v[n / 2] } else { 0.5 * (v[n / 2] + v[n / 2 + 1]) };
        assert_eq!((a.u_mid(), a.p_mid(), a.r_mid(), a.s_mid()), (mid(a.u()), mid(a.p()), mid(a.r()), mid(a.s())));
        let rates =
            |a: &Artery| [a.p_in_rate(), a.p_d_rate(), a.u_mid_rate(), a.p_mid_rate(), a.r_mid_rate(), a.s_mid_rate(), a.q_u_rate()];
        assert_eq!(rates(&a), [0.0; 7], "right after the equilibrium");
        let sample = |a: &Artery| [a.p_in(), a.p_d(), a.u_mid(), a.p_mid(), a.r_mid(), a.s_mid(), a.q_u()];
        let mut t = vec![a.time()];
        let mut ys = vec![sample(&a)];
        // unequal steps, each one internal step
        for (k, h) in [1e-3, 5e-4, 7e-4, 1e-3, 3e-4].into_iter().enumerate() {
            let (p, q) = inputs(a.time() + h);
            a.advance(h, p, q).unwrap();
            assert_eq!(a.stats().steps, k as u64 + 1);
            t.push(a.time());
            ys.push(sample(&a));
            assert_eq!(a.p_in(), a.p()[0]);
            assert_eq!(a.p_d(), a.p()[n]);
            let got = rates(&a);
            for (c, g) in got.iter().enumerate() {
                let y: Vec<f64> = ys.iter().map(|s| s[c]).collect();
                // first order after the first step (two states), then the quadratic
                let want = backward_derivative(&t, &y, if k == 0 { 1 } else { 2 });
                let scale = y.iter().map(|v| v.abs()).fold(0.0, f64::max) / h;
                assert!((g - want).abs() <= 1e-9 * scale, "n = {n}, step {k}, output {c}: rate {g:e}, polynomial {want:e}");
            }
            assert_ne!(got[0], 0.0);
        }
    }
}

#[test]
fn the_outlet_windkessel_holds_its_equations_at_every_step() {
    let (r1, c, r2, pout) = (2e7, 1e-8, 1.5e8, 700.0);
    for (cc, rr2) in [(c, r2), (0.0, r2), (c, 0.0)] {
        let prm = ArteryParams {
            outlet: OutletCondition::Windkessel,
            wk_r1: r1,
            wk_c: cc,
            wk_r2: rr2,
            wk_p_out: pout,
            input_ramp: 0.0,
            ..params(10)
        };
        let mut a = seg(prm);
        let h = 1e-3;
        let (mut t, mut pc, mut qo) = (vec![a.time()], vec![a.windkessel_pressure()], vec![a.q_out()]);
        for k in 1..=12 {
            let (p, _) = inputs(k as f64 * h);
            // the Q_d given is not used: the Windkessel sets the outflow
            a.advance(h, p, -1.0).unwrap();
            t.push(a.time());
            pc.push(a.windkessel_pressure());
            qo.push(a.q_out());
            let q = a.q_out();
            let what = format!("C = {cc:e}, R2 = {rr2:e}, step {k}");
            // R1 carries the outflow
            assert!((q - (a.p_d() - a.windkessel_pressure()) / r1).abs() < 1e-10 * q.abs(), "{what}: Q_d {q:e}");
            if rr2 == 0.0 {
                assert_eq!(a.windkessel_pressure(), pout, "{what}");
            } else if cc == 0.0 {
                assert!((a.windkessel_pressure() - (pout + rr2 * q)).abs() < 1e-9 * pout.max(1.0) + 1e-12 * rr2 * q.abs(), "{what}");
            } else {
                // C D_t p_c = Q_d - (p_c - p_out)/R2 with the scheme's BDF (BDF1 first)
                let dpc = if k == 1 { (pc[1] - pc[0]) / h } else { (1.5 * pc[k] - 2.0 * pc[k - 1] + 0.5 * pc[k - 2]) / h };
                let rhs = (q - (pc[k] - pout) / rr2) / cc;
                assert!((dpc - rhs).abs() < 1e-8 * rhs.abs().max(pc[k] / h * 1e-6), "{what}: D_t p_c {dpc:e}, equation {rhs:e}");
            }
            // dQ_out/dt: the backward derivative of the outflows (from the third step: the outflow of
            // the equilibrium is the Q_d it was given, not the Windkessel's)
            if k >= 3 {
                let want = backward_derivative(&t, &qo, 2);
                let got = a.q_out_rate();
                assert!((got - want).abs() < 1e-6 * want.abs().max(q.abs() / h * 1e-3), "{what}: dQ_out/dt {got:e} against {want:e}");
            }
        }
    }
    // the flow outlet has neither
    let mut a = seg(params(10));
    a.advance(1e-3, P0, Q0).unwrap();
    a.advance(1e-3, 1.1 * P0, Q0).unwrap();
    assert_eq!((a.q_out_rate(), a.windkessel_pressure()), (0.0, 0.0));
}

#[test]
fn restore_goes_back_to_the_snapshot_and_keeps_the_counters() {
    let mut a = seg(params(10));
    a.advance(2e-3, 1.05 * P0, Q0).unwrap();
    let snap = a.snapshot();
    let mut twin = a.clone();
    a.advance(1e-3, 1.2 * P0, 2.0 * Q0).unwrap();
    let steps = a.stats().steps;
    a.restore(&snap);
    assert_eq!(a.stats().steps, steps, "the counters are the segment's, not the snapshot's");
    assert_eq!(a.time(), twin.time());
    a.advance(1e-3, 1.1 * P0, Q0).unwrap();
    twin.advance(1e-3, 1.1 * P0, Q0).unwrap();
    let d = profiles(&a).iter().zip(profiles(&twin)).map(|(x, y)| (x - y).abs() / y.abs().max(1e-3)).fold(0.0, f64::max);
    assert!(d < 1e-10, "after restore the step differs by {d:e}");
    assert_eq!((a.q_u_hist, a.inflow, a.last_h, a.prev_h), (twin.q_u_hist, twin.inflow, twin.last_h, twin.prev_h));
    assert!(snap.work.is_none());
}

#[test]
fn bad_inputs_are_refused_by_name_before_any_step() {
    let mut a = seg(params(10));
    let before = profiles(&a);
    type Case = (f64, f64, f64, [Option<f64>; 2], &'static str);
    let cases: [Case; 7] = [
        (f64::NAN, P0, Q0, [None, None], "invalid input h: must be finite"),
        (0.0, P0, Q0, [None, None], "invalid input h: step size must be > 0, is 0"),
        (-1e-3, P0, Q0, [None, None], "step size must be > 0, is -0.001"),
        (1e-3, f64::NAN, Q0, [None, None], "invalid input p_u: must be finite, is NaN"),
        (1e-3, P0, f64::INFINITY, [None, None], "invalid input Q_d: must be finite, is inf"),
        (1e-3, P0, Q0, [Some(f64::NAN), None], "invalid input dp_u/dt"),
        (1e-3, P0, Q0, [None, Some(f64::NEG_INFINITY)], "invalid input dQ_d/dt"),
    ];
    for (h, p, q, sl, want) in cases {
        let e = a.advance_extrapolated(h, p, q, sl).unwrap_err().to_string();
        assert!(e.contains(want), "{e}");
    }
    assert_eq!(profiles(&a), before);
    assert_eq!(a.stats().steps, 0);
    // with a flow inlet the first input is Q_in
    let mut f = seg(ArteryParams { inlet: InletCondition::Flow, ..params(10) });
    for (sl, want) in [([None, None], "invalid input Q_in"), ([Some(f64::NAN), None], "invalid input dQ_in/dt")] {
        let q_in = if sl[0].is_some() { Q0 } else { f64::NAN };
        let e = f.advance_extrapolated(1e-3, q_in, Q0, sl).unwrap_err().to_string();
        assert!(e.contains(want), "{e}");
    }
}

#[test]
fn a_step_newton_cannot_solve_is_halved_to_its_floor_then_reported_with_a_resumable_state() {
    // the inlet pressure pulled far below zero in one step: the wall collapses at every step size
    for (rtol, floor, what, rejections) in [(0.0, "dt_max/64", "Newton failed", 7u64), (1e-6, "dt_max/2^20", "rejected", 0)] {
        let mut a = seg(ArteryParams { input_ramp: 0.0, rtol, ..params(10) });
        a.advance(1e-3, P0, Q0).unwrap();
        let (t, before, s) = (a.time(), profiles(&a), a.stats());
        let e = a.advance(1e-3, -5e5, Q0).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, ArteryError::Solver { time, .. } if time == t), "{msg}");
        assert!(msg.contains(what) && msg.contains(floor), "{msg}");
        assert_eq!(a.time(), t);
        assert_eq!(profiles(&a), before, "the failed step changed the state");
        assert_eq!(a.stats().steps, s.steps);
        let rej = a.stats().rejected_steps - s.rejected_steps;
        if rtol == 0.0 {
            // dt_max, /2, ..., /64: seven tries
            assert_eq!(rej, rejections, "{msg}");
            assert!(msg.contains("internal step 1.5625e-5 s (smallest allowed 1.5625e-5 s"), "{msg}");
        } else {
            assert!(rej >= 8, "{rej} rejections");
        }
        // resumable
        a.advance(1e-3, P0, Q0).unwrap();
        assert!((a.time() - (t + 1e-3)).abs() < 1e-15);
    }
}

#[test]
fn the_error_estimate_is_the_predictor_corrector_difference_with_the_bdf2_constant() {
    let mut a = seg(ArteryParams { rtol: 1e-5, atol: 0.0, ..params(10) });
    let mut w = a.take_work();
    let n = 10;
    // no estimate without two earlier step sizes
    assert_eq!(a.local_error(&w, 1e-4), 0.0);
    w.y = (0..=n).map(|i| Vector4::new(0.1 * i as f64, 1.0 + 0.01 * i as f64, 1.2, i as f64)).collect();
    w.pred = w.y.iter().enumerate().map(|(i, y)| y + Vector4::new(1e-6, -2e-6, 3e-7 * i as f64, 0.0)).collect();
    let rms = |c: f64, rtol: f64, atol: f64| {
        let mut s = 0.0;
        for (y, p) in w.y.iter().zip(&w.pred) {
            for k in 0..4 {
                s += (c * (y[k] - p[k]) / (rtol * y[k].abs() + atol)).powi(2);
            }
        }
        (s / (4.0 * (n + 1) as f64)).sqrt()
    };
    // equal steps: C = 2/11 (atol 0 is atol = rtol)
    a.last_h = Some(1e-4);
    a.prev_h = Some(1e-4);
    let e = a.local_error(&w, 1e-4);
    assert!((e - rms(2.0 / 11.0, 1e-5, 1e-5)).abs() < 1e-14 * e, "{e}");
    // h = 2 h1, h2 = h1/2: C = h/(a0 (h + h1 + h2) + h), a0 = (1 + 2w)/(1 + w) = 5/3 at w = 2
    a.prev_h = Some(5e-5);
    let e = a.local_error(&w, 2e-4);
    let c = 2e-4 / (5.0 / 3.0 * (2e-4 + 1e-4 + 5e-5) + 2e-4);
    assert!((e - rms(c, 1e-5, 1e-5)).abs() < 1e-14 * e, "{e}");
    a.params.atol = 1e-3;
    let e = a.local_error(&w, 2e-4);
    assert!((e - rms(c, 1e-5, 1e-3)).abs() < 1e-14 * e, "{e}");
}

#[test]
fn the_predictor_is_the_quadratic_through_the_last_three_states() {
    let mut a = seg(ArteryParams { rtol: 1e-6, input_ramp: 0.0, ..params(10) });
    for k in 1..=4 {
        let (p, q) = inputs(k as f64 * 2e-4);
        a.advance(2e-4, p, q).unwrap();
    }
    let (h1, h2) = (a.last_h.unwrap(), a.prev_h.unwrap());
    let dt = 1.3 * h1;
    let sc = a.scales;
    let solver = |u: &[f64], p: &[f64], r: &[f64], s: &[f64], i: usize| {
        Vector4::new(u[i] / sc.velocity, p[i] / sc.pressure, r[i] / sc.length, s[i] / sc.length)
    };
    let (pv, p2) = (a.prev.clone().unwrap(), a.prev2.clone().unwrap());
    // Lagrange basis at t + dt through t - h1 - h2, t - h1, t
    let (t0, t1, t2, tau) = (-h1 - h2, -h1, 0.0, dt);
    let l0 = (tau - t1) * (tau - t2) / ((t0 - t1) * (t0 - t2));
    let l1 = (tau - t0) * (tau - t2) / ((t1 - t0) * (t1 - t2));
    let l2 = (tau - t0) * (tau - t1) / ((t2 - t0) * (t2 - t1));
    let p_u = 95.0 * MMHG;
    let mut w = a.take_work();
    let _ = a.step(&mut w, dt, p_u, Q0);
    assert_eq!(w.pred.len(), 11);
    for i in 0..=10 {
        let want = solver(&p2.u, &p2.p, &p2.r, &p2.s, i) * l0
            + solver(&pv.u, &pv.p, &pv.r, &pv.s, i) * l1
            + solver(&a.u, &a.p, &a.r, &a.s, i) * l2;
        for c in 0..4 {
            let got = w.pred[i][c];
            let want = if i == 0 && c == 1 { p_u / sc.pressure - discrete::inlet_head(w.pred[0][0]).0 } else { want[c] };
            assert!((got - want).abs() < 1e-12 * want.abs().max(1e-6), "node {i}, component {c}: {got:e} against {want:e}");
        }
    }
}

#[test]
fn error_control_starts_small_and_grows_at_most_twofold() {
    let mut a = seg(ArteryParams { rtol: 1e-4, ..params(10) });
    a.advance(1e-3, P0, Q0).unwrap();
    let s = a.stats();
    // dt_max/16 twice (no estimate yet), then at most doubling: 1/16 + 1/16 + 1/8 + 1/4 + 1/2 = 1
    assert_eq!(s.smallest_step, 1e-3 / 16.0);
    assert!(s.steps >= 5, "{s:?}");
    let hn = a.h_next.unwrap();
    assert!(hn > 0.0 && hn <= 1e-3);
}

#[test]
fn the_axial_tension_is_the_membranes_t1_at_the_mid_points() {
    let n = 10;
    // prestretched and not at 90 mmHg, and axially compressed (L* > L) in the unstressed state of `new`
    for (l_star, equilibrate) in [(0.08 / 1.2, true), (0.08, true), (0.08 * 1.05, false)] {
        let mut a = Artery::new(ArteryParams { l_star, ..params(n) }).unwrap();
        if equilibrate {
            a.equilibrate(P0, Q0).unwrap();
        }
        let t1 = a.axial_tension();
        let prm = a.params().clone();
        let (r, s, dx) = (a.r(), a.s(), prm.length / n as f64);
        let mut want = Vec::new();
        for j in 0..n {
            let rx = (r[j + 1] - r[j]) / dx;
            let sx = (s[j + 1] - s[j]) / dx;
            let l1 = (1.0 + rx * rx).sqrt() / sx;
            let l2 = 0.5 * (r[j] + r[j + 1]) / prm.r_star;
            want.push(physics::tensions(l1, l2, 1.0, &prm.material()).t1 * prm.c0);
        }
        for j in 0..n {
            assert!((t1[j] - want[j]).abs() < 1e-9 * want[j].abs().max(1e-3), "L* = {l_star}: T1[{j}] = {} against {}", t1[j], want[j]);
        }
        let tmax = t1.iter().cloned().fold(0.0f64, f64::max);
        let (jmin, tmin) = t1.iter().enumerate().fold((0, f64::INFINITY), |m, (j, &v)| if v < m.1 { (j, v) } else { m });
        let note = a.compression_note();
        if tmin < 0.05 * tmax {
            let x = (jmin as f64 + 0.5) * dx;
            assert!(
                note.contains(&format!("T1 is {tmin:.3e} N/m at x = {x:.4e} m (max {tmax:.3e} N/m)")) && note.contains("L_star < L"),
                "{note}"
            );
        } else {
            assert_eq!(note, "", "L* = {l_star}: T1 from {tmin} to {tmax}");
        }
    }
    let tube = seg(ArteryParams { wall_law: WallLaw::Tube, ..params(n) });
    assert_eq!(tube.axial_tension(), vec![0.0; n]);
    assert_eq!(tube.compression_note(), "");
}

#[test]
fn the_grid_carries_the_stent_of_7_1_at_the_cell_mid_points() {
    // c(x)/c0 = 1 + delta exp(-((x - x*)/sigma)^8), delta = (c_s - c0)/c0, at x = (j + 1/2) L/n and
    // at the ends (SI, written here from the paper)
    let n = 16;
    // the paper's stent, and stents at the ends (where c_end sees them)
    for x_star in [0.04, 0.005, 0.075] {
        let prm = ArteryParams { c_s: 600.0, x_star, ..params(n) };
        let a = Artery::new(prm.clone()).unwrap();
        let w = a.build_work();
        let delta = (prm.c_s - prm.c0) / prm.c0;
        let c = |x: f64| 1.0 + delta * (-((x - prm.x_star) / prm.sigma).powi(8)).exp();
        for j in 0..n {
            let x = (j as f64 + 0.5) * prm.length / n as f64;
            assert!((w.grid.c_mid[j] - c(x)).abs() < 1e-12, "cell {j}: {} against {}", w.grid.c_mid[j], c(x));
        }
        assert!((w.grid.c_end[0] - c(0.0)).abs() < 1e-12 && (w.grid.c_end[1] - c(prm.length)).abs() < 1e-12, "{:?}", w.grid.c_end);
        assert!(w.grid.c_mid.iter().any(|&v| v > 2.0), "the stent is on the grid");
    }
}

#[test]
fn a_viscous_through_flow_loses_the_poiseuille_pressure() {
    // steady: dp/dx = -rho d(u^2/2)/dx - f pi mu Q/A^2, f = 8 (the membrane's Poiseuille profile) or
    // 2 (zeta + 2) (the tube law's); the static state's pressure drop against the trapezoid rule of
    // that over the nodes' areas
    let (mu, q) = (3.5e-3, 1e-4);
    for (prm, f) in [
        (ArteryParams { mu, ..params(40) }, 8.0),
        (ArteryParams { mu, wall_law: WallLaw::Tube, zeta: 9.0, p_dia: 80.0 * MMHG, ..params(40) }, 22.0),
    ] {
        let n = prm.n_cells;
        let mut a = Artery::new(prm.clone()).unwrap();
        a.equilibrate(P0, q).unwrap();
        let area = |i: usize| PI * a.r()[i] * a.r()[i];
        let dx = prm.length / n as f64;
        let mut loss = 0.0;
        for i in 0..n {
            loss += 0.5 * dx * f * PI * mu * q * (1.0 / area(i).powi(2) + 1.0 / area(i + 1).powi(2));
        }
        let u = |i: usize| q / area(i);
        let bernoulli = 0.5 * prm.rho * (u(n) * u(n) - u(0) * u(0));
        let drop = a.p()[0] - a.p()[n];
        assert!(loss > 1.0, "{loss} Pa");
        assert!(
            (drop - (loss + bernoulli)).abs() < 2e-3 * loss,
            "{:?}: p_0 - p_n = {drop} Pa, Poiseuille {loss} Pa + {bernoulli} Pa",
            prm.wall_law
        );
    }
}

#[test]
fn a_step_size_that_is_no_step_size_restarts_the_history_as_after_a_reset() {
    // each of the three kept step sizes alone, negative, zero, NaN or infinite: the next advance is
    // the one of a segment whose history was dropped (BDF1, then BDF2; with error control from
    // dt_max/16), bit for bit
    for rtol in [0.0, 1e-5] {
        let mut a = seg(ArteryParams { rtol, input_ramp: 0.0, ..params(10) });
        for k in 1..=4 {
            let (p, q) = inputs(k as f64 * 1e-3);
            a.advance(1e-3, p, q).unwrap();
        }
        let mut fresh = a.clone();
        (fresh.prev, fresh.prev2, fresh.prev_h, fresh.last_h, fresh.h_next) = (None, None, None, None, None);
        fresh.advance(1e-3, 95.0 * MMHG, Q0).unwrap();
        for field in 0..3 {
            for bad in [-2e-4, 0.0, f64::NAN, f64::INFINITY] {
                let mut b = a.clone();
                match field {
                    0 => b.last_h = Some(bad),
                    1 => b.prev_h = Some(bad),
                    _ => b.h_next = Some(bad),
                }
                b.advance(1e-3, 95.0 * MMHG, Q0).unwrap();
                assert_eq!(profiles(&b), profiles(&fresh), "rtol {rtol}, field {field} = {bad}");
                assert_eq!((b.last_h, b.prev_h, b.h_next), (fresh.last_h, fresh.prev_h, fresh.h_next));
            }
        }
        // an intact history is kept (not the restart)
        let mut b = a.clone();
        b.advance(1e-3, 95.0 * MMHG, Q0).unwrap();
        assert_ne!(profiles(&b), profiles(&fresh), "rtol {rtol}");
    }
}

#[test]
fn a_step_far_below_dt_max_is_taken_and_lands_on_its_end() {
    for rtol in [0.0, 1e-5] {
        let mut a = seg(ArteryParams { rtol, ..params(10) });
        a.advance(1e-7, P0, Q0).unwrap();
        assert_eq!((a.time(), a.stats().steps), (1e-7, 1));
        a.advance(1e-10, P0, Q0).unwrap();
        assert_eq!((a.time(), a.stats().steps), (1e-7 + 1e-10, 2));
    }
}

#[test]
fn with_error_control_a_rest_within_a_relative_1e9_of_the_controllers_step_is_one_step() {
    let mut a = seg(ArteryParams { rtol: 1e-3, ..params(10) });
    for _ in 0..10 {
        a.advance(1e-3, P0, Q0).unwrap();
    }
    assert!(a.last_h.unwrap() >= 5e-4, "{:?}", a.last_h);
    for (h, steps) in [(1e-3, 1), (1e-3 * (1.0 + 5e-10), 1), (1e-3 * (1.0 + 1e-6), 2), (1.5e-3, 2)] {
        a.h_next = Some(1e-3);
        a.last_h = Some(1e-3);
        let (n0, t0) = (a.stats().steps, a.time());
        a.advance(h, P0, Q0).unwrap();
        assert_eq!(a.stats().steps - n0, steps, "h = {h}");
        assert_eq!(a.time(), t0 + h);
        if steps == 2 {
            // no sliver: the rest is halved
            assert!((a.last_h.unwrap() - 0.5 * h).abs() < 1e-15, "h = {h}: last step {:?}", a.last_h);
        }
    }
}

#[test]
fn the_controller_proposes_the_step_its_estimate_asks_for() {
    // after an accepted step dt with estimate e: h_next = min(dt clamp(0.9 e^(-1/3), 0.2, 2), dt_max)
    // (one internal step that ends the communication step, the controller's step as long as it);
    // e from the same step taken on a copy
    let mut a = seg(ArteryParams { rtol: 1e-4, input_ramp: 0.0, ..params(10) });
    for _ in 1..=12 {
        a.advance(2e-4, P0, Q0).unwrap();
    }
    let mut seen = Vec::new();
    for (k, dp) in [0.0, 20.0, 200.0, 600.0, 1500.0].into_iter().enumerate() {
        let dt = 2e-4;
        (a.h_next, a.last_h) = (Some(dt), Some(dt));
        let (p, q) = (a.p_u_applied + dp, a.q_d_applied);
        let mut b = a.clone();
        let mut w = b.take_work();
        let e = match b.step(&mut w, dt, p, q) {
            Ok(Some(e)) => e,
            Ok(None) => panic!("no estimate"),
            // above the tolerance: rejected (the largest jump)
            Err(_) => continue,
        };
        let n0 = a.stats().steps;
        a.advance(dt, p, q).unwrap();
        assert_eq!(a.stats().steps, n0 + 1, "case {k}: one step");
        let want = (dt * (0.9 * e.powf(-1.0 / 3.0)).clamp(0.2, 2.0)).min(1e-3);
        let got = a.h_next.unwrap();
        assert!((got - want).abs() <= 1e-15 * want, "case {k}: estimate {e:e}, h_next {got:e} against {want:e}");
        seen.push((0.9 * e.powf(-1.0 / 3.0)).clamp(0.2, 2.0));
    }
    // the cases cover growth at the cap and growth below it
    assert!(seen.contains(&2.0) && seen.iter().any(|&g| g < 1.9), "{seen:?}");
}

#[test]
fn a_failure_inside_a_communication_step_leaves_the_time_of_the_last_accepted_internal_step() {
    // the inlet pressure following a line down from 90 mmHg over three internal steps: the wall
    // collapses after one or more of them, and the segment is left at the last accepted one
    let mut a = seg(params(10));
    a.advance(1e-3, P0, Q0).unwrap();
    let t0 = a.time();
    let mut found = false;
    for slope in [-6e6, -8e6, -1e7, -1.5e7, -2e7, -3e7] {
        let mut b = a.clone();
        let n0 = b.stats().steps;
        match b.advance_extrapolated(3e-3, P0, Q0, [Some(slope), None]) {
            Ok(()) => continue,
            Err(e) => {
                if b.stats().steps == n0 {
                    continue;
                }
                // each accepted internal step applied the line at its own end: the time says where
                let ArteryError::Solver { time, .. } = e else { panic!("{e}") };
                assert_eq!(time, b.time());
                assert!(b.time() > t0 && b.time() < t0 + 3e-3, "slope {slope}: t = {}", b.time());
                let want = P0 + slope * (b.time() - t0);
                assert!(
                    (b.p_u_applied - want).abs() < 1e-9 * P0,
                    "slope {slope}: p_u applied {} against {want} at t = {}",
                    b.p_u_applied,
                    b.time()
                );
                found = true;
                break;
            }
        }
    }
    assert!(found, "no slope made a later internal step fail");
}

/// The error-controlled `advance` of held inputs (no ramp), written out a second time from its
/// documentation (ArteryParams::rtol, docs/artery-numerics.md section 12) on top of `step`: the
/// controller's step capped by dt_max, by twice the last step and after a rejection by the retry;
/// the rest taken whole within a relative 1e-9, halved when less than two steps are left; after an
/// accepted step with estimate e the next step dt clamp(0.9 e^(-1/3), 0.2, 2) (no growth right
/// after a rejection, a step cut short by the end keeping the controller's step), after a
/// rejection dt clamp(0.9 e^(-1/3), 0.2, 0.9) (a failed Newton iteration: dt/2).
fn reference_advance(a: &mut Artery, h: f64, p: f64, q: f64) {
    let (t0, dt_max) = (a.time, a.params.dt_max);
    let (mut done, mut fail_cap, mut rejected_before) = (0.0, f64::INFINITY, false);
    while h - done > 1e-12 * h {
        let remaining = h - done;
        let mut cap = dt_max.min(fail_cap);
        if let Some(hp) = a.last_h {
            cap = cap.min(2.0 * hp);
        }
        let target = a.h_next.unwrap_or(dt_max / 16.0).min(cap);
        let (dt, whole) = if remaining <= target * (1.0 + 1e-9) {
            (remaining, true)
        } else if remaining < 2.0 * target {
            (0.5 * remaining, false)
        } else {
            (target, false)
        };
        let mut w = a.take_work();
        let r = a.step(&mut w, dt, p, q);
        a.work = Some(w);
        match r {
            Ok(err) => {
                (a.p_u_applied, a.q_d_applied) = (p, q);
                done = if whole { h } else { done + dt };
                a.time = if whole { t0 + h } else { t0 + done };
                fail_cap = f64::INFINITY;
                let grow = match err {
                    Some(e) if e > 0.0 => (0.9 * e.powf(-1.0 / 3.0)).clamp(0.2, 2.0),
                    Some(_) => 2.0,
                    None => 1.0,
                };
                let grow = if rejected_before { grow.min(1.0) } else { grow };
                rejected_before = false;
                let kept = if whole && grow >= 1.0 { a.h_next.unwrap_or(0.0) } else { 0.0 };
                a.h_next = Some((dt * grow).max(kept).min(dt_max));
            }
            Err(rej) => {
                a.stats.rejected_steps += 1;
                let next = match rej {
                    StepRejection::Newton(_) => 0.5 * dt,
                    StepRejection::ErrorTest(e) => {
                        a.stats.error_test_failures += 1;
                        dt * (0.9 * e.powf(-1.0 / 3.0)).clamp(0.2, 0.9)
                    }
                };
                assert!(next >= dt_max / 1048576.0, "the reference scenario reached the smallest step");
                fail_cap = next;
                rejected_before = true;
                a.h_next = Some(next);
            }
        }
    }
}

#[test]
fn the_error_controlled_advance_is_its_documented_algorithm() {
    // jumps of the inlet pressure (rejections by the error test, retries, the half rest), long and
    // short communication steps (the rest within 1e-9, the kept step), from a reset (no estimate
    // for two steps); the segment and the reference bit for bit, with their counters
    let prm = ArteryParams { rtol: 1e-4, input_ramp: 0.0, ..params(10) };
    let mut a = seg(prm);
    let mut r = a.clone();
    let plan = [
        (1e-3, 0.0),
        (4e-3, 300.0),
        (2e-4, 1500.0),
        (5e-3, 4000.0),
        (1e-3 * (1.0 + 5e-10), 0.0),
        (3e-4, -2000.0),
        (6e-3, 800.0),
        (2.5e-3, 0.0),
    ];
    for (k, (h, dp)) in plan.into_iter().enumerate() {
        let (p, q) = (a.p_u_applied + dp, a.q_d_applied);
        a.advance(h, p, q).unwrap();
        reference_advance(&mut r, h, p, q);
        assert_eq!(profiles(&a), profiles(&r), "step {k}");
        assert_eq!((a.time, a.h_next, a.last_h, a.prev_h), (r.time, r.h_next, r.last_h, r.prev_h), "step {k}");
        assert_eq!(a.stats(), r.stats(), "step {k}");
    }
    let s = a.stats();
    assert!(s.error_test_failures >= 3 && s.steps > 40, "the plan exercises the controller: {s:?}");
}

#[test]
fn the_kept_jacobian_is_refactored_when_the_step_or_its_bdf_coefficient_changes() {
    // equal steps reuse the factors; a new step size, or a new leading BDF coefficient a0 at the same
    // size (the step after a change), factors again: 2.5e-4 after 5e-4 has the ratio 1/2 of the step
    // before, the same a0, and a new size
    let mut a = seg(ArteryParams { input_ramp: 0.0, ..params(10) });
    let cost = |a: &mut Artery, h: f64| {
        let j0 = a.stats().jacobians;
        let (p, q) = inputs(a.time() + h);
        a.advance(h, p, q).unwrap();
        a.stats().jacobians - j0
    };
    for _ in 0..4 {
        cost(&mut a, 1e-3);
    }
    let equal: Vec<u64> = (0..6).map(|_| cost(&mut a, 1e-3)).collect();
    assert_eq!(equal, vec![0; 6], "equal steps");
    // and each of those steps is the step from fresh factors (not from stale ones that Newton's own
    // refresh would replace later in the step): the same state and counts bit for bit
    let mut changed = Vec::new();
    for h in [5e-4, 2.5e-4, 2.5e-4, 2.5e-4] {
        let mut fresh = a.clone();
        let (hs, a0) = (h / fresh.scales.time, bdf_coefficients(Some(h / fresh.last_h.unwrap())).0);
        let key = fresh.work.as_ref().unwrap().jac_key;
        let refactor = (hs - key.0).abs() > 1e-10 * hs || (a0 - key.1).abs() > 1e-10;
        if refactor {
            fresh.work.as_mut().unwrap().newton.factored = false;
        }
        let c = cost(&mut a, h);
        cost(&mut fresh, h);
        assert_eq!((profiles(&a), a.stats()), (profiles(&fresh), fresh.stats()), "h = {h}");
        changed.push(c);
    }
    assert_eq!(changed, vec![1, 1, 1, 0], "5e-4 (new size), 2.5e-4 (new size, same a0), 2.5e-4 (new a0), 2.5e-4");
}

#[test]
fn a_flow_inlet_takes_in_the_flow_it_is_given() {
    // the prescribed flow is the inlet flux of the discrete mass balance (Q_u), not the node's pi R_0^2 u_0
    let mut f = seg(ArteryParams { inlet: InletCondition::Flow, input_ramp: 0.0, ..params(10) });
    for k in 1..=5 {
        let q_in = Q0 * (1.0 + 0.3 * k as f64);
        f.advance(1e-3, q_in, Q0).unwrap();
        assert!((f.q_u() - q_in).abs() < 1e-6 * q_in, "Q_in {q_in:e}, Q_u {:e}", f.q_u());
        assert!((f.q_u_node() - q_in).abs() > 1e-4 * q_in, "the node's flow is another");
    }
}

#[test]
fn the_newton_contraction_rate_is_measured_again_every_eighth_step() {
    // THETA_REFRESH = 8: the counter of steps since the last measurement, and the kept rate set back
    // to 1 (no early acceptance) on the eighth
    let mut a = seg(ArteryParams { input_ramp: 0.0, ..params(10) });
    for k in 1..=20u32 {
        let (p, q) = inputs(k as f64 * 1e-3);
        a.advance(1e-3, p, q).unwrap();
        assert_eq!(a.work.as_ref().unwrap().since_theta, k % 8, "step {k}");
    }
}

#[test]
fn the_compression_note_names_the_cell_of_least_axial_tension() {
    // cells stretched axially by lambda1 = 1.2 at lambda2 = 1 (p = 0), one of them less: its T1 a
    // fraction of the others'; the note below 5 %
    let n = 10;
    let prm = params(n);
    let t1 = |l1: f64| physics::tensions(l1, 1.0, 1.0, &prm.material()).t1;
    let dx = prm.length / n as f64;
    for (frac, note) in [(0.02, true), (0.049, true), (0.08, false), (0.5, false)] {
        // lambda1 of the weak cell by bisection on T1 = frac T1(1.2)
        let (mut lo, mut hi) = (1.0, 1.2);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if t1(mid) < frac * t1(1.2) { lo = mid } else { hi = mid }
        }
        let mut a = Artery::new(prm.clone()).unwrap();
        let weak = 3;
        let mut s = 0.0;
        for j in 0..n {
            a.s[j] = s;
            s += dx / if j == weak { lo } else { 1.2 };
        }
        a.s[n] = s;
        let got = a.compression_note();
        assert_eq!(!got.is_empty(), note, "T1 at {frac} of the others: {got}");
        if note {
            assert!(got.contains(&format!("at x = {:.4e} m", (weak as f64 + 0.5) * dx)), "{got}");
        }
    }
}

#[test]
fn the_parameters_are_the_ones_given() {
    let prm = ArteryParams { c_s: 300.0, eta_w: 1e-3, ..params(12) };
    assert_eq!(seg(prm.clone()).params(), &prm);
}

#[test]
fn the_nodes_are_equally_spaced_over_the_length() {
    for n in [10usize, 11] {
        let a = seg(params(n));
        let x = a.x();
        assert_eq!(x.len(), n + 1);
        for (i, xi) in x.iter().enumerate() {
            assert!((xi - 0.08 * i as f64 / n as f64).abs() < 1e-17, "node {i}: {xi}");
        }
    }
}

#[test]
fn set_time_moves_the_clock_and_nothing_else() {
    let mut a = seg(params(10));
    a.advance(1e-3, P0, Q0).unwrap();
    let (before, stats) = (profiles(&a), a.stats());
    a.set_time(2.5);
    assert_eq!((a.time(), profiles(&a), a.stats()), (2.5, before, stats));
    // the next step goes on from there, as it would have from 1e-3
    let mut b = a.clone();
    b.set_time(1e-3);
    a.advance(1e-3, P0, Q0).unwrap();
    b.advance(1e-3, P0, Q0).unwrap();
    assert_eq!((a.time(), b.time()), (2.501, 2e-3));
    assert_eq!(profiles(&a), profiles(&b));
}

/// The guard against a Newton result that is not converged: the inlet flux of the discrete mass
/// balance must match the lumped inlet half cell within 1e3 NEWTON_TOL (1 + |half cell|). With
/// Newton stopped after its first update (its tolerance loosened to 1e-2 or 1e-1; the two differ
/// there by 4e-3, about 1 % of the half cell) the step that moves the inputs is refused with the
/// guard's message, and nothing of the segment changes; with NEWTON_TOL the same step is taken (so
/// is it with 3e-3: Newton then goes on to 5 iterations).
#[test]
fn a_step_whose_inlet_flux_misses_the_half_cell_is_refused() {
    let dt = 1e-3;
    let (p, q) = (1.3 * P0, 2.0 * Q0);
    let a0 = seg(params(12));
    let mut ok = a0.clone();
    let mut w = ok.take_work();
    assert!(ok.step(&mut w, dt, p, q).is_ok());
    for tol in [1e-2, 1e-1] {
        let mut a = a0.clone();
        let mut w = a.take_work();
        w.newton_tol = Some(tol);
        let before = profiles(&a);
        match a.step(&mut w, dt, p, q) {
            Err(StepRejection::Newton(m)) => assert!(m.contains("inlet flux inconsistent with the inlet half cell"), "tol {tol}: {m}"),
            Err(StepRejection::ErrorTest(e)) => panic!("tol {tol}: error test {e}"),
            Ok(_) => panic!("tol {tol}: a step with Newton stopped at {tol:e} was taken"),
        }
        assert_eq!(profiles(&a), before);
    }
}
