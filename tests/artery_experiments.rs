//! Stent experiments behind docs/artery-numerics.md, on grids small enough for the default suite
//! (they were `#[ignore]`d printers without an assert; the figures at n = 800 are in the docs).
//! Run: `cargo test --release --test artery_experiments -- --nocapture`
use artery_cosim::artery::{Artery, ArteryParams};
use std::f64::consts::PI;

use artery_cosim::units::MMHG;

fn p_inlet(t: f64) -> f64 {
    let tc = t % 0.8;
    let pulse = if tc < 0.3 { (PI * tc / 0.3).sin().powi(2) } else { 0.0 };
    (80.0 + 40.0 * pulse) * MMHG
}

struct Run {
    ok: Result<(), String>,
    t_end: f64,
    r_mid_max: f64,
    p_mid_max: f64,
    t1_min: f64,
    r_final: Vec<f64>,
    newton_per_step: f64,
}

/// Physiological pulse, resistive outlet Q_d = p_d/R_out, communication step = internal step `dt`.
fn run(params: ArteryParams, dt: f64, t_end: f64) -> Run {
    let r_out = 90.0 * MMHG / 8.3e-5;
    let mut a = Artery::new(ArteryParams { dt_max: dt, ..params }).unwrap();
    let mut out =
        Run { ok: Ok(()), t_end: 0.0, r_mid_max: 0.0, p_mid_max: 0.0, t1_min: f64::INFINITY, r_final: vec![], newton_per_step: 0.0 };
    if let Err(e) = a.equilibrate(p_inlet(0.0), p_inlet(0.0) / r_out) {
        out.ok = Err(e.to_string());
        return out;
    }
    out.t1_min = a.axial_tension().iter().cloned().fold(f64::INFINITY, f64::min);
    let steps = (t_end / dt).round() as usize;
    for k in 1..=steps {
        let q_d = a.p_d() / r_out;
        if let Err(e) = a.advance(dt, p_inlet(k as f64 * dt), q_d) {
            out.ok = Err(e.to_string());
            break;
        }
        out.r_mid_max = out.r_mid_max.max(a.r_mid());
        out.p_mid_max = out.p_mid_max.max(a.p_mid());
        if k % 50 == 0 {
            out.t1_min = out.t1_min.min(a.axial_tension().iter().cloned().fold(f64::INFINITY, f64::min));
        }
    }
    out.t_end = a.time();
    let n = a.params().n_cells;
    out.r_final = (0..=100).map(|i| a.r()[i * n / 100]).collect();
    out.newton_per_step = a.stats().newton_iterations as f64 / a.stats().steps.max(1) as f64;
    out
}

fn maxdiff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

fn stented(ratio: f64, l_star_factor: f64, n: usize) -> ArteryParams {
    let d = ArteryParams::default();
    ArteryParams { c_s: ratio * d.c0, l_star: d.length / l_star_factor, n_cells: n, ..d }
}

/// Stented runs with the axial prestretch L* = L/1.2 converge as dx and dt shrink: every run
/// finishes with T1 > 0, and the change of the final radius profile falls with each halving of dx
/// (n = 50, 100, 200) and of dt (4e-4, 2e-4, 1e-4 s), 0.2 s of the 80-120 mmHg pulse.
#[test]
fn stent_prestretch_convergence() {
    let t_end = 0.2;
    for ratio in [10.0, 1000.0] {
        let ns = [50usize, 100, 200];
        let runs: Vec<Run> = ns.iter().map(|&n| run(stented(ratio, 1.2, n), 1e-4, t_end)).collect();
        let mut d = vec![];
        for (k, r) in runs.iter().enumerate() {
            assert!(r.ok.is_ok(), "c_s/c0 = {ratio}, n = {}: {:?}", ns[k], r.ok);
            assert!(r.t1_min > 0.0, "c_s/c0 = {ratio}, n = {}: T1 min {}", ns[k], r.t1_min);
            if k > 0 {
                d.push(maxdiff(&r.r_final, &runs[k - 1].r_final));
            }
            eprintln!(
                "c_s/c0 = {ratio}, n = {:4}, dt = 1e-4: max R_mid = {:.5} mm, max p_mid = {:.3} mmHg, min T1 = {:.2} N/m, Newton/step {:.2}, change {:?}",
                ns[k],
                r.r_mid_max * 1e3,
                r.p_mid_max / MMHG,
                r.t1_min,
                r.newton_per_step,
                d.last()
            );
        }
        // measured: 5.3e-4, 6.3e-6 m (c_s = 10 c0); 7.7e-4, 2.4e-5 m (1000 c0)
        assert!(d[1] < 0.6 * d[0], "c_s/c0 = {ratio}: dx refinement does not converge: {d:?}");
        let dts = [4e-4, 2e-4, 1e-4];
        let runs: Vec<Run> = dts.iter().map(|&dt| run(stented(ratio, 1.2, 100), dt, t_end)).collect();
        let mut d = vec![];
        for (k, r) in runs.iter().enumerate() {
            assert!(r.ok.is_ok(), "c_s/c0 = {ratio}, dt = {}: {:?}", dts[k], r.ok);
            if k > 0 {
                d.push(maxdiff(&r.r_final, &runs[k - 1].r_final));
            }
            eprintln!("c_s/c0 = {ratio}, n = 100, dt = {:.0e}: max R_mid = {:.5} mm, change {:?}", dts[k], r.r_mid_max * 1e3, d.last());
        }
        // measured: 7.1e-7, 2.5e-7 m (c_s = 10 c0); 2.3e-7, 1.5e-7 m (1000 c0: already 2e-5 R*)
        assert!(d[1] < 0.8 * d[0], "c_s/c0 = {ratio}: dt refinement does not converge: {d:?}");
    }
}

/// Stents through the whole range with the prestretch run a beat with T1 > 0 and a mid-length radius
/// that falls towards R* as c_s grows; the paper's own L* = L runs unstented but not with a stiff
/// stent (the compressed membrane, DESIGN.md section 2), and fails with a message, not a hang or NaN.
#[test]
fn stent_range_and_paper_configuration() {
    let n = 100;
    let mut last = f64::INFINITY;
    for ratio in [1.0, 1.5, 10.0, 100.0, 1000.0, 5000.0] {
        let r = run(stented(ratio, 1.2, n), 1e-4, 0.8);
        eprintln!(
            "L* = L/1.2, n = {n}, c_s/c0 = {ratio}: {:?} t = {:.4} s, max R_mid = {:.4} mm, max p_mid = {:.2} mmHg, min T1 = {:.3} N/m, Newton/step {:.2}",
            r.ok,
            r.t_end,
            r.r_mid_max * 1e3,
            r.p_mid_max / MMHG,
            r.t1_min,
            r.newton_per_step
        );
        assert!(r.ok.is_ok() && (r.t_end - 0.8).abs() < 1e-9, "c_s/c0 = {ratio} with the prestretch: {:?}", r.ok);
        assert!(r.t1_min > 0.0, "c_s/c0 = {ratio}: T1 min {}", r.t1_min);
        assert!(r.r_mid_max < last, "c_s/c0 = {ratio}: max R_mid {} not below the softer stent's {last}", r.r_mid_max);
        last = r.r_mid_max;
    }
    assert!(last < 1.02 * ArteryParams::default().r_star, "c_s = 5000 c0: nearly rigid, max R_mid {last}");
    for ratio in [1.0, 1000.0] {
        let r = run(stented(ratio, 1.0, n), 1e-4, 0.8);
        eprintln!("L* = L (paper), n = {n}, c_s/c0 = {ratio}: {:?} t = {:.4} s, min T1 = {:.3} N/m", r.ok, r.t_end, r.t1_min);
        if ratio == 1.0 {
            assert!(r.ok.is_ok(), "unstented, L* = L: {:?}", r.ok);
        } else {
            // measured: Newton fails at t = 0.127 s, T1 < 0 in the stent
            assert!(r.ok.is_err() || r.t1_min < 0.0, "stiff stent, L* = L: {:?}, T1 min {}", r.ok, r.t1_min);
            assert!(r.t1_min < 0.0, "stiff stent, L* = L: the membrane must be compressed axially, T1 min {}", r.t1_min);
        }
    }
}
