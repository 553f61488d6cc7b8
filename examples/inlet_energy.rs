//! Growth of the segment's acoustic ringing with a mean through-flow (docs/artery-numerics.md,
//! "Stability of the coupled system"). Constant inlet pressure p0 plus a short pulse, constant outlet
//! flow Q0 (a closed end carrying the mean flow): the exact continuum problem with a static-pressure
//! inlet gains acoustic energy at the rate 2 u0 / L (amplitude u0 / L) whatever the grid.
//! Prints the amplitude growth rate of p_d fitted over 0.2-1.2 s.
//! usage: [CS=c_s/c0] [MU=mu (Pa s)] [SIGMA=m] [ETA_W=s] [XS=m] [DUMP=1] [T_END=s] [SERIES=file.csv] cargo run --release --example inlet_energy -- [n] [dt] [L*/L] [Q0 ml/s...]
use artery_cosim::artery::{Artery, ArteryParams};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(200);
    let dt: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(1e-4);
    let ls: f64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(1.0);
    let qs: Vec<f64> =
        if args.len() > 4 { args[4..].iter().map(|s| s.parse().unwrap()).collect() } else { vec![-100.0, 0.0, 50.0, 100.0, 200.0] };
    let p0 = 95.0 * artery_cosim::units::MMHG;
    for q0 in qs {
        let q = q0 * 1e-6;
        // optional stent: CS=c_s/c0 in the environment
        let cs: f64 = std::env::var("CS").ok().map(|v| v.parse().unwrap()).unwrap_or(1.0);
        let mu: f64 = std::env::var("MU").ok().map(|v| v.parse().unwrap()).unwrap_or(0.0);
        // SIGMA=stent half-length (m), default 0.01
        let sigma: f64 = std::env::var("SIGMA").ok().map(|v| v.parse().unwrap()).unwrap_or(0.01);
        // ETA_W=wall viscosity (s), default 0; XS=stent centre (m), default 0.04
        let eta_w: f64 = std::env::var("ETA_W").ok().map(|v| v.parse().unwrap()).unwrap_or(0.0);
        let x_star: f64 = std::env::var("XS").ok().map(|v| v.parse().unwrap()).unwrap_or(0.04);
        let prm =
            ArteryParams { n_cells: n, dt_max: dt, l_star: 0.08 * ls, c_s: 200.0 * cs, mu, sigma, eta_w, x_star, ..Default::default() };
        let mut a = Artery::new(prm).unwrap();
        a.equilibrate(p0, q).unwrap();
        let r0 = a.r()[0];
        let u0 = q / (std::f64::consts::PI * r0 * r0);
        let (c, _) = a.params().laplace_wave_speed(p0).unwrap(); // of the unstented wall
        let pd0 = a.p_d();
        let (p_init, u_init) = (a.p().to_vec(), a.u().to_vec());
        let t_end: f64 = std::env::var("T_END").ok().map(|v| v.parse().unwrap()).unwrap_or(1.2);
        let steps = (t_end / dt).round() as usize;
        let win = (0.1 / dt).round() as usize;
        let mut amps = Vec::new();
        let mut amax: f64 = 0.0;
        let mut ok = true;
        // SERIES=file: write t, p_mid, p_d, u_mid per step (for spectra)
        let mut series = std::env::var("SERIES").ok().map(|p| std::io::BufWriter::new(std::fs::File::create(p).unwrap()));
        for k in 1..=steps {
            let t = k as f64 * dt;
            let pu = if t < 0.01 { p0 + 20.0 * (std::f64::consts::PI * t / 0.01).sin().powi(2) } else { p0 };
            if let Err(e) = a.advance(dt, pu, q) {
                println!("Q0 {q0} ml/s: failed at {t}: {e}");
                ok = false;
                break;
            }
            amax = amax.max((a.p_d() - pd0).abs());
            if let Some(w) = series.as_mut() {
                use std::io::Write;
                writeln!(w, "{t},{},{},{}", a.p_mid(), a.p_d(), a.u_mid()).unwrap();
            }
            if k % win == 0 {
                amps.push(amax);
                amax = 0.0;
            }
        }
        if !ok {
            continue;
        }
        // DUMP=1: the final perturbation profile (x, p - p(0), u - u(0), R) every n/40 nodes
        if std::env::var("DUMP").is_ok() {
            for i in (0..=n).step_by((n / 40).max(1)) {
                println!(
                    "  x {:.4} dp {:+9.3} Pa du {:+.5} m/s R {:.3} mm",
                    a.x()[i],
                    a.p()[i] - p_init[i],
                    a.u()[i] - u_init[i],
                    a.r()[i] * 1e3
                );
            }
        }
        // least-squares slope of ln(amplitude) over windows 2..12 (0.2-1.2 s)
        if std::env::var("T_END").is_ok() {
            let every: Vec<String> = amps.iter().step_by(5).map(|v| format!("{v:.1}")).collect();
            println!("  amplitude every 0.5 s (Pa): {}", every.join(" "));
        }
        let pts: Vec<(f64, f64)> = amps.iter().enumerate().skip(2).map(|(i, &v)| ((i as f64 + 0.5) * 0.1, v.ln())).collect();
        let m = pts.len() as f64;
        let (sx, sy) = pts.iter().fold((0.0, 0.0), |s, p| (s.0 + p.0, s.1 + p.1));
        let (mx, my) = (sx / m, sy / m);
        let slope = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>() / pts.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
        println!(
            "c_s/c0 {cs} n {n} dt {dt:e} L*/L {ls} Q0 {q0:7.1} ml/s u0 {u0:.4} m/s M {:.4}: growth {slope:+.3} 1/s (u0/L = {:+.3}); amp 0.2 s {:.3} Pa, 1.2 s {:.3} Pa",
            u0 / c,
            u0 / 0.08,
            amps[1],
            amps[amps.len() - 1]
        );
    }
}
