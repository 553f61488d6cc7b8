//! The outlet junction under explicit coupling (issue 14, docs/stability.md section 7): a small
//! pressure pulse on the prestressed segment (10 kPa, L = L* = 0.6 m) with a resistive partner
//! Q_d = (p_d - p0)/(k Z_c) computed from the last p_d (explicit, as cosim and fmpy couple), for
//! several cells, steps and k. Prints the largest |p_d - p0| over the last quarter of the run
//! against the pulse amplitude (a stable loop: the pulse is absorbed, the ratio is small), or the
//! solver failure.
//!
//! usage: cargo run --release --example outlet_explicit -- [--n 150,600,2400] [--dt 1e-4,2.5e-5,1e-5] [--k 0.5,1,2] [--t 0.3]
use artery_cosim::artery::{Artery, ArteryParams};
use std::f64::consts::PI;

fn list(s: &str) -> Vec<f64> {
    s.split(',').map(|v| v.trim().parse().unwrap()).collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get = |k: &str, d: &str| args.iter().position(|a| a == k).map(|i| args[i + 1].clone()).unwrap_or_else(|| d.to_string());
    let ns = list(&get("--n", "150,600,2400"));
    let dts = list(&get("--dt", "1e-4,2.5e-5,1e-5"));
    let ks = list(&get("--k", "0.5,1,2"));
    let t_end: f64 = get("--t", "0.3").parse().unwrap();
    let (p0, amp, tau) = (10_000.0, 50.0, 0.03);
    println!("n  dt (s)  c dt/dx  k  max|p_d - p0| late / amplitude");
    for &n in &ns {
        for &dt in &dts {
            for &k in &ks {
                let params = ArteryParams { length: 0.6, l_star: 0.6, n_cells: n as usize, x_star: 0.3, dt_max: dt, ..Default::default() };
                let (c, _) = params.laplace_wave_speed(p0).unwrap();
                let cdx = c * dt / (0.6 / n);
                let mut a = Artery::new(params).unwrap();
                a.equilibrate(p0, 0.0).unwrap();
                let r0 = a.r()[0];
                let z = k * a.params().rho * c / (PI * r0 * r0);
                let steps = (t_end / dt).round() as usize;
                let mut late = 0.0f64;
                let mut fail = None;
                for s in 1..=steps {
                    let t = s as f64 * dt;
                    let pin = if t < tau { p0 + amp * (PI * t / tau).sin().powi(2) } else { p0 };
                    let q_d = (a.p_d() - p0) / z;
                    if let Err(e) = a.advance(dt, pin, q_d) {
                        fail = Some(format!("fails at t = {t:.4} s: {}", e.to_string().chars().take(60).collect::<String>()));
                        break;
                    }
                    if s > 3 * steps / 4 {
                        late = late.max((a.p_d() - p0).abs());
                    }
                }
                match fail {
                    Some(f) => println!("{n} {dt:e} {cdx:.3} {k} {f}"),
                    None => println!("{n} {dt:e} {cdx:.3} {k} {:.3e}", late / amp),
                }
            }
        }
    }
}
