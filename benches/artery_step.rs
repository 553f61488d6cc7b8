//! Benchmark of the 1D arterial segment alone: cost of one internal step, Newton iterations per step
//! and the real-time factor (simulated seconds per wall-clock second, one core) for
//! n = 100 ... 1600 at dt = 1e-4 s. Driven by a physiological-looking inlet pressure pulse
//! (80 + 40 sin^2 mmHg during 0.3 s of every 0.8 s) and a resistive outlet Q_d = p_d / R_out.
//! Run: `cargo bench --bench artery_step` (optional argument: simulated seconds per case, default 0.8).
use artery_cosim::artery::{Artery, ArteryParams};
use std::time::Instant;

use artery_cosim::units::MMHG;

fn p_inlet(t: f64) -> f64 {
    let tc = t % 0.8;
    let pulse = if tc < 0.3 { (std::f64::consts::PI * tc / 0.3).sin().powi(2) } else { 0.0 };
    (80.0 + 40.0 * pulse) * MMHG
}

fn main() {
    let t_end: f64 = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(0.8);
    let r_out = 90.0 * MMHG / 8.3e-5; // Pa s / m^3: 90 mmHg mean at about 5 l/min
    let dt = 1e-4;
    println!(
        "artery_step: dt = {dt} s, simulated {t_end} s per case, inlet 80 + 40 sin^2 mmHg (0.3 s of 0.8 s), Q_d = p_d/R_out, R_out = {r_out:.3e} Pa s/m^3"
    );
    println!(
        "{:>6} {:>10} {:>12} {:>10} {:>10} {:>9} {:>12} {:>12}",
        "n", "steps", "us/step", "us/step/n", "Newton/st", "Jac/step", "real-time x", "R_mid max mm"
    );
    for &n in &[100usize, 200, 400, 800, 1600] {
        let params = ArteryParams { n_cells: n, dt_max: dt, ..ArteryParams::default() };
        let mut a = Artery::new(params).expect("parameters");
        a.equilibrate(p_inlet(0.0), p_inlet(0.0) / r_out).expect("equilibrate");
        let s0 = a.stats();
        let steps = (t_end / dt).round() as usize;
        let mut rmax: f64 = 0.0;
        let start = Instant::now();
        for k in 0..steps {
            let t = (k + 1) as f64 * dt;
            let q_d = a.p_d() / r_out;
            if let Err(e) = a.advance(dt, p_inlet(t), q_d) {
                println!("n = {n}: {e}");
                break;
            }
            rmax = rmax.max(a.r_mid());
        }
        let wall = start.elapsed().as_secs_f64();
        let st = a.stats();
        let nsteps = (st.steps - s0.steps) as f64;
        let us = wall / nsteps * 1e6;
        println!(
            "{:>6} {:>10} {:>12.1} {:>10.3} {:>10.2} {:>9.3} {:>12.2} {:>12.4}",
            n,
            nsteps,
            us,
            us / n as f64,
            (st.newton_iterations - s0.newton_iterations) as f64 / nsteps,
            (st.jacobians - s0.jacobians) as f64 / nsteps,
            a.time() / wall,
            rmax * 1e3
        );
    }
}
