//! `network FILE.json --out OUT.csv [--periods N | --until-periodic TOL] [--stop T]`: runs a tree of
//! tube-law vessels (src/network.rs, docs/benchmark.md) and writes the node values of every
//! vessel at every time step of the last period (or of the whole run with --stop): columns `t`,
//! then per vessel NAME.P_in, NAME.P_mid, NAME.P_out (Pa), NAME.Q_in, NAME.Q_mid, NAME.Q_out
//! (m^3/s), NAME.r_mid, NAME.r_out (m). A JSON summary goes to stdout.
//!
//! Periodic state (`--until-periodic TOL`, needs a periodic inflow): after every period the largest
//! change of P_mid and Q_mid of every vessel against the period before, relative to each signal's
//! range, is c_k; with the decay rho = c_k/c_{k-1} the distance to the periodic state is estimated as
//! c_k rho/(1 - rho) (as `cosim run --periodic`, docs/cosim.md), and the run stops once that estimate
//! is below TOL (at least 3 periods).

use std::io::Write;
use std::time::Instant;

use artery_cosim::network::Network;
use clap::Parser;

#[derive(Parser)]
#[command(about = "Run a tree of 1D vessels (tube law, inflow, Windkessels, junctions) from a JSON network file")]
struct Args {
    /// the network file (src/network.rs NetworkSpec; docs/benchmark.md)
    file: std::path::PathBuf,
    /// output CSV
    #[arg(long)]
    out: std::path::PathBuf,
    /// run this many periods of the inflow
    #[arg(long, conflicts_with_all = ["until_periodic", "stop"])]
    periods: Option<usize>,
    /// run until the estimated distance to the periodic state is below TOL (relative to the ranges)
    #[arg(long, conflicts_with = "stop")]
    until_periodic: Option<f64>,
    /// the most periods of --until-periodic
    #[arg(long, default_value_t = 60)]
    max_periods: usize,
    /// run to this time (s) and write every step (for a non-periodic inflow: the single pulse)
    #[arg(long)]
    stop: Option<f64>,
    /// with --stop: write a row every K steps
    #[arg(long, default_value_t = 1)]
    every: usize,
    /// with --stop: the pressure profiles P(x) of the first vessel at these times (s), comma-separated
    #[arg(long, value_delimiter = ',', requires = "profiles_out")]
    profiles: Vec<f64>,
    /// with --profiles: the CSV of the profiles (columns x, P_tT for each time, T as given with one decimal)
    #[arg(long)]
    profiles_out: Option<std::path::PathBuf>,
    /// override every vessel's n_cells by this factor (grid convergence studies)
    #[arg(long)]
    refine: Option<f64>,
    /// override the time step (s)
    #[arg(long)]
    dt: Option<f64>,
}

fn row(net: &Network) -> Vec<f64> {
    let mut v = vec![net.time];
    for i in 0..net.vessels.len() {
        v.extend(net.sites(i));
    }
    v
}

fn main() {
    if let Err(e) = run() {
        eprintln!("network: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let a = Args::parse();
    let text = std::fs::read_to_string(&a.file).map_err(|e| format!("{}: {e}", a.file.display()))?;
    let mut spec: artery_cosim::network::NetworkSpec = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", a.file.display()))?;
    if let Some(f) = a.refine {
        if !(f.is_finite() && f > 0.0) {
            return Err(format!("--refine must be > 0, is {f}"));
        }
        for v in &mut spec.vessels {
            v.n_cells = ((v.n_cells as f64) * f).round().max(4.0) as usize;
        }
    }
    if let Some(dt) = a.dt {
        spec.dt = dt;
    }
    let mut net = Network::new(spec).map_err(|e| e.to_string())?;
    let dt = net.spec.dt;
    let mut header = vec!["t".to_string()];
    for v in &net.spec.vessels {
        for c in Network::SITES {
            header.push(format!("{}.{c}", v.name));
        }
    }
    let wall = Instant::now();
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut summary = serde_json::Map::new();
    let mut max_mass_defect: f64 = 0.0;
    let mut max_pressure_defect: f64 = 0.0;
    let mut track = |net: &Network| {
        for d in net.junction_mass_defects() {
            max_mass_defect = max_mass_defect.max(d.abs());
        }
        for d in net.junction_pressure_defects() {
            max_pressure_defect = max_pressure_defect.max(d.abs());
        }
    };
    let v0 = net.volume();
    if let Some(stop) = a.stop {
        let steps = (stop / dt).round() as usize;
        rows.push(row(&net));
        let at_step: Vec<usize> = a.profiles.iter().map(|t| (t / dt).round() as usize).collect();
        let mut profiles: Vec<Vec<f64>> = vec![Vec::new(); a.profiles.len()];
        for k in 1..=steps {
            net.step().map_err(|e| e.to_string())?;
            track(&net);
            if k % a.every.max(1) == 0 {
                rows.push(row(&net));
            }
            for (m, &s) in at_step.iter().enumerate() {
                if s == k {
                    profiles[m] = net.vessels[0].p().to_vec();
                }
            }
        }
        if let Some(path) = &a.profiles_out {
            if let Some((m, _)) = profiles.iter().enumerate().find(|(_, p)| p.is_empty()) {
                return Err(format!("--profiles: the time {} s is not within the run (--stop {stop})", a.profiles[m]));
            }
            let mut f = std::io::BufWriter::new(std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?);
            let names: Vec<String> = a.profiles.iter().map(|t| format!("P_t{t:.1}")).collect();
            writeln!(f, "x,{}", names.join(",")).map_err(|e| e.to_string())?;
            for (i, x) in net.vessels[0].x().iter().enumerate() {
                let vals: Vec<String> = profiles.iter().map(|p| format!("{:.12e}", p[i])).collect();
                writeln!(f, "{x:.9e},{}", vals.join(",")).map_err(|e| e.to_string())?;
            }
        }
    } else {
        let period = net.spec.inflow.period().ok_or("--periods and --until-periodic need a periodic inflow (fourier or table)")?;
        let per = (period / dt).round() as usize;
        if ((per as f64) * dt - period).abs() > 1e-9 * period {
            return Err(format!("the period {period} s is not a whole number of steps dt = {dt} s"));
        }
        let (max_p, tol) = match (a.periods, a.until_periodic) {
            (Some(p), _) => (p, None),
            (None, Some(t)) => (a.max_periods, Some(t)),
            (None, None) => return Err("give --periods N, --until-periodic TOL or --stop T".into()),
        };
        let mut prev: Option<Vec<Vec<f64>>> = None;
        let mut changes: Vec<f64> = Vec::new();
        let mut estimate = f64::NAN;
        let mut done = 0;
        for k in 0..max_p {
            let mut this = vec![row(&net)];
            for _ in 0..per {
                net.step().map_err(|e| e.to_string())?;
                track(&net);
                this.push(row(&net));
            }
            done = k + 1;
            if let Some(p) = &prev {
                // largest change of P_mid and Q_mid of every vessel relative to its range
                let mut c: f64 = 0.0;
                for vi in 0..net.vessels.len() {
                    for col in [1 + 8 * vi + 1, 1 + 8 * vi + 4] {
                        let (lo, hi) = this.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| (l.min(r[col]), h.max(r[col])));
                        let range = (hi - lo).max(1e-300);
                        for (r, q) in this.iter().zip(p) {
                            c = c.max((r[col] - q[col]).abs() / range);
                        }
                    }
                }
                changes.push(c);
                if changes.len() >= 2 {
                    let rho = c / changes[changes.len() - 2];
                    estimate = if rho < 1.0 { c * rho / (1.0 - rho) } else { f64::INFINITY };
                }
                eprintln!("period {}: largest change {c:.3e}, estimated distance to the periodic state {estimate:.3e}", k + 1);
            }
            prev = Some(this);
            if let Some(t) = tol
                && done >= 3
                && estimate <= t
            {
                break;
            }
        }
        // the rows written: the last period's
        rows = prev.unwrap_or_default();
        summary.insert("periods".into(), done.into());
        summary.insert("last_change".into(), changes.last().copied().unwrap_or(f64::NAN).into());
        summary.insert("estimated_distance_to_periodic".into(), estimate.into());
        summary.insert("period".into(), period.into());
        if let Some(t) = tol
            && !(estimate <= t)
        {
            eprintln!("network: not periodic to {t} after {done} periods (estimate {estimate:.3e})");
            summary.insert("periodic".into(), false.into());
        } else {
            summary.insert("periodic".into(), true.into());
        }
    }
    let secs = wall.elapsed().as_secs_f64();
    let mut f = std::io::BufWriter::new(std::fs::File::create(&a.out).map_err(|e| format!("{}: {e}", a.out.display()))?);
    writeln!(f, "{}", header.join(",")).map_err(|e| e.to_string())?;
    for r in &rows {
        let s: Vec<String> = r.iter().map(|v| format!("{v:.12e}")).collect();
        writeln!(f, "{}", s.join(",")).map_err(|e| e.to_string())?;
    }
    summary.insert("wall_s".into(), secs.into());
    summary.insert("steps".into(), net.steps.into());
    summary.insert("junction_evaluations".into(), net.evals.into());
    summary.insert("junction_jacobians".into(), net.jacobians.into());
    summary.insert("dt".into(), dt.into());
    summary.insert("n_cells".into(), net.spec.vessels.iter().map(|v| serde_json::Value::from(v.n_cells)).collect::<Vec<_>>().into());
    summary.insert("max_junction_mass_defect".into(), max_mass_defect.into());
    summary.insert("max_junction_pressure_defect".into(), max_pressure_defect.into());
    summary.insert("volume_change".into(), (net.volume() - v0).into());
    println!("{}", serde_json::Value::Object(summary));
    Ok(())
}
