//! Stent experiments behind docs/artery-numerics.md (ignored by default: they print figures).
//! Run: `cargo test --release --test artery_experiments -- --ignored --nocapture --test-threads=1`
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

/// Stented runs with the axial prestretch L* = L/1.2 converge as dx and dt shrink.
#[test]
#[ignore]
fn stent_prestretch_convergence() {
    let t_end = 0.4;
    for ratio in [10.0, 1000.0] {
        eprintln!("c_s/c0 = {ratio}, L* = L/1.2, pulse 80-120 mmHg, 0.4 s:");
        let ns = [100usize, 200, 400, 800];
        let runs: Vec<Run> = ns.iter().map(|&n| run(stented(ratio, 1.2, n), 1e-4, t_end)).collect();
        for (k, r) in runs.iter().enumerate() {
            eprintln!(
                "  n = {:4}, dt = 1e-4: {:?} t = {:.3} s, max R_mid = {:.5} mm, max p_mid = {:.3} mmHg, min T1 = {:.2} N/m, Newton/step {:.2}{}",
                ns[k],
                r.ok.as_ref().map(|_| "ok"),
                r.t_end,
                r.r_mid_max * 1e3,
                r.p_mid_max / MMHG,
                r.t1_min,
                r.newton_per_step,
                if k > 0 { format!(", |R(t_end) - R(n/2)| = {:.3e} m", maxdiff(&r.r_final, &runs[k - 1].r_final)) } else { String::new() }
            );
        }
        let dts = [4e-4, 2e-4, 1e-4, 5e-5];
        let runs: Vec<Run> = dts.iter().map(|&dt| run(stented(ratio, 1.2, 200), dt, t_end)).collect();
        for (k, r) in runs.iter().enumerate() {
            eprintln!(
                "  n = 200, dt = {:.0e}: {:?} max R_mid = {:.5} mm, max p_mid = {:.3} mmHg{}",
                dts[k],
                r.ok.as_ref().map(|_| "ok"),
                r.r_mid_max * 1e3,
                r.p_mid_max / MMHG,
                if k > 0 { format!(", |R(t_end) - R(2 dt)| = {:.3e} m", maxdiff(&r.r_final, &runs[k - 1].r_final)) } else { String::new() }
            );
        }
    }
}

/// Stents through the whole range with the prestretch, and the paper's own L* = L configuration.
#[test]
#[ignore]
fn stent_range_and_paper_configuration() {
    for (factor, label) in [(1.2, "L* = L/1.2"), (1.0, "L* = L (paper)")] {
        for &n in &[200usize, 800] {
            for ratio in [1.0, 1.5, 10.0, 100.0, 1000.0, 5000.0] {
                let r = run(stented(ratio, factor, n), 1e-4, 0.8);
                eprintln!(
                    "{label}, n = {n}, c_s/c0 = {ratio}: {} t = {:.4} s, max R_mid = {:.4} mm, max p_mid = {:.2} mmHg, min T1 (static and every 5 ms) = {:.3} N/m, Newton/step {:.2}",
                    match &r.ok {
                        Ok(()) => "ok".to_string(),
                        Err(e) => format!("FAILED ({})", e.chars().take(160).collect::<String>()),
                    },
                    r.t_end,
                    r.r_mid_max * 1e3,
                    r.p_mid_max / MMHG,
                    r.t1_min,
                    r.newton_per_step
                );
            }
        }
    }
}
