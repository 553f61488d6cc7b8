//! Sub-stepping of a communication step (issue 15, item 1): a step h = k dt_max that is a few
//! rounding errors longer or shorter than k dt_max, as masters that compute h from their own time
//! points produce (libcosim's nanosecond clock, fmusim's 0.001000000000000001), is taken as exactly k
//! internal steps of h/k, and gives the result of the step h = k dt_max itself.

use artery_cosim::artery::{Artery, ArteryParams};
use artery_cosim::circulation::{Circulation, CirculationParams};
use artery_cosim::units::MMHG;

/// The representable value `ulps` steps above (below, if negative) h.
fn nudged(h: f64, ulps: i32) -> f64 {
    let mut x = h;
    for _ in 0..ulps.abs() {
        x = if ulps > 0 { x.next_up() } else { x.next_down() };
    }
    x
}

fn artery_at_03() -> Artery {
    let mut a = Artery::new(ArteryParams { n_cells: 100, ..Default::default() }).unwrap();
    a.equilibrate(95.0 * MMHG, 0.0).unwrap();
    // a little history first, so the step under test is a BDF2 step from t = 0.3 s
    for i in 0..30 {
        let p = (95.0 + 10.0 * (i as f64 / 30.0)) * MMHG;
        a.advance(0.01, p, 1e-5).unwrap();
    }
    assert!((a.time() - 0.3).abs() < 1e-12);
    a
}

fn outputs(a: &Artery) -> [f64; 5] {
    [a.p_mid(), a.u_mid(), a.r_mid(), a.q_u(), a.p_d()]
}

fn close(x: &[f64], y: &[f64], rel: f64) -> bool {
    x.iter().zip(y).all(|(a, b)| (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300))
}

#[test]
fn artery_counts_substeps_with_a_relative_tolerance() {
    let base = artery_at_03();
    let dt_max = base.params().dt_max;
    let p_u = 110.0 * MMHG;
    for k in [1usize, 2, 10, 37, 128] {
        let h = k as f64 * dt_max;
        let mut exact = base.clone();
        let s0 = exact.stats().steps;
        exact.advance(h, p_u, 2e-5).unwrap();
        assert_eq!(exact.stats().steps - s0, k as u64, "h = k dt_max exactly, k = {k}");
        let want = outputs(&exact);
        // a few ulp either way, and the absolute rounding error of a clock at t ~ 1 s (2e-16 s)
        // (a few ulp: the result to 1e-12; a clock's absolute error, up to 1e-11 of the step: the
        // result moves with the step itself, to 1e-9, where one extra split moved p_mid by 1e-5)
        let ulps = [nudged(h, 1), nudged(h, 4), nudged(h, -1), nudged(h, -4)].map(|x| (x, 1e-12));
        let clock = [h + 2e-16, h - 2e-16, h + 1e-15].map(|x| (x, 1e-9));
        for (hh, tol) in ulps.into_iter().chain(clock) {
            let mut a = base.clone();
            a.advance(hh, p_u, 2e-5).unwrap();
            assert_eq!(a.stats().steps - s0, k as u64, "k = {k}, h = {hh:e}: internal steps");
            assert_eq!(a.stats().rejected_steps, base.stats().rejected_steps);
            let got = outputs(&a);
            assert!(close(&got, &want, tol), "k = {k}, h = {hh:e}: {got:?} vs {want:?}");
            assert_eq!(a.time(), base.time() + hh, "lands on t + h");
        }
    }
}

#[test]
fn artery_still_splits_a_step_that_is_really_longer() {
    // 1e-6 of the step longer than dt_max is a real overshoot: two internal steps
    let base = artery_at_03();
    let dt_max = base.params().dt_max;
    let mut a = base.clone();
    a.advance(dt_max * (1.0 + 1e-6), 100.0 * MMHG, 0.0).unwrap();
    assert_eq!(a.stats().steps - base.stats().steps, 2);
}

#[test]
fn circulation_counts_substeps_with_a_relative_tolerance() {
    let mut base = Circulation::new(CirculationParams::default()).unwrap();
    // to t = 0.1 s, inside systole (no kink of a(t) in the steps below)
    for _ in 0..10 {
        base.advance(0.01, None).unwrap();
    }
    let dt_max = base.params().dt_max;
    for k in [1usize, 10, 100, 1000] {
        let h = k as f64 * dt_max;
        let mut exact = base.clone();
        exact.advance(h, None).unwrap();
        let n_exact = exact.step_count() - base.step_count();
        for hh in [nudged(h, 3), nudged(h, -3), h + 2e-16, h + 1e-15] {
            let mut c = base.clone();
            c.advance(hh, None).unwrap();
            assert_eq!(c.step_count() - base.step_count(), n_exact, "k = {k}, h = {hh:e}: internal steps");
            assert!(close(c.state(), exact.state(), 1e-12), "k = {k}, h = {hh:e}");
        }
        // a relative 1e-10 too (the count tolerance is relative to the step, not 1e-9 sub-steps)
        let mut c = base.clone();
        c.advance(h * (1.0 + 1e-10), None).unwrap();
        assert_eq!(c.step_count() - base.step_count(), n_exact, "k = {k}, h (1 + 1e-10): internal steps");
    }
}
