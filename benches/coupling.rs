//! Accuracy and cost of the coupling algorithms at the communication steps FMI users pick (issue
//! 9): Circulation0D + Artery1D (n = 200 cells, the default parameters) for 4 s, every algorithm
//! at H = 1e-4 ... 1e-2 s and the adaptive step at several tolerances. Each run's error is the
//! largest |difference| over the last beat divided by the reference's peak-to-peak, for p_mid and
//! Q_u, against the iterative run at H = 1e-4 s (converged to 1e-10 a step). A run the master
//! stops (coupling-error estimate above `--max-coupling-error`, or an FMU failure) says so.
//!
//! `cargo bench --bench coupling` (needs `scripts/build-fmus.sh` first). Environment:
//! COSIM_BENCH_N (cells, default 200), COSIM_BENCH_STOP (s, default 4), COSIM_BENCH_QUICK=1 (only
//! H = 1e-3 s and the adaptive runs). The table is in docs/cosim.md.

mod support;
use support::interp;

use std::path::{Path, PathBuf};
use std::time::Instant;

use artery_cosim::cosim::{Acceleration, Algorithm, Master, RunOptions, System, SystemSpec, logging};

fn fmu_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"))
        .join("fmu")
}

fn env_f64(k: &str) -> Option<f64> {
    std::env::var(k).ok().and_then(|v| v.parse().ok())
}

#[derive(Clone)]
struct Variant {
    label: &'static str,
    algorithm: Algorithm,
    extrapolate: bool,
    acceleration: Acceleration,
    tolerance: f64,
}

struct Outcome {
    time: Vec<f64>,
    p_mid: Vec<f64>,
    q_u: Vec<f64>,
    steps: usize,
    sweeps: Option<f64>,
    wall: f64,
    failure: Option<String>,
    adaptive: Option<String>,
}

fn run(n: i64, stop: f64, h: f64, v: &Variant, adaptive: Option<f64>) -> Result<Outcome, String> {
    let d = fmu_dir();
    let spec = SystemSpec {
        fmus: vec![("circulation".into(), d.join("Circulation0D.fmu")), ("artery".into(), d.join("Artery1D.fmu"))],
        sets: vec![(format!("artery.n_cells={n}"), "bench".into())],
        ..SystemSpec::default()
    };
    let system = System::build(&spec).map_err(|e| e.to_string())?;
    let opts = RunOptions {
        stop,
        step: h,
        algorithm: v.algorithm,
        extrapolate: v.extrapolate,
        acceleration: v.acceleration,
        tolerance: v.tolerance,
        adaptive,
        min_step: if adaptive.is_some() { 1e-4 } else { 1e-6 },
        record: Some(vec!["artery.p_mid,artery.Q_u".into()]),
        ..RunOptions::default()
    };
    let mut m = Master::new(system, opts).map_err(|e| e.to_string())?;
    let mut csv: Vec<u8> = Vec::new();
    let t0 = Instant::now();
    let r = m.run(&mut csv, "memory");
    let wall = t0.elapsed().as_secs_f64();
    let text = String::from_utf8_lossy(&csv);
    let (mut time, mut p_mid, mut q_u) = (Vec::new(), Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        let f: Vec<f64> = line.split(',').filter_map(|x| x.parse().ok()).collect();
        if f.len() == 3 {
            time.push(f[0]);
            p_mid.push(f[1]);
            q_u.push(f[2]);
        }
    }
    Ok(match r {
        Ok(s) => Outcome {
            time,
            p_mid,
            q_u,
            steps: s.steps,
            sweeps: s.iterations.as_ref().map(|it| it.sweeps as f64 / s.steps.max(1) as f64),
            wall,
            failure: None,
            adaptive: s.adaptive.as_ref().map(|a| format!("{} rejected, H {:.1e} ... {:.1e} s", a.rejected, a.min_step, a.max_step)),
        },
        Err(e) => {
            let msg = e.to_string();
            let short: String = msg.chars().take(110).collect();
            let steps = time.len().saturating_sub(1);
            Outcome { time, p_mid, q_u, steps, sweeps: None, wall, failure: Some(short), adaptive: None }
        }
    })
}

/// max |a - ref| over the last beat / peak-to-peak of ref there, on the reference's time points.
fn error(reference: &Outcome, a: &Outcome, y: fn(&Outcome) -> &Vec<f64>) -> f64 {
    let t_end = *reference.time.last().unwrap_or(&0.0);
    let (mut lo, mut hi, mut worst) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for (i, &t) in reference.time.iter().enumerate() {
        if t < t_end - 0.8 - 1e-12 {
            continue;
        }
        let r = y(reference)[i];
        lo = lo.min(r);
        hi = hi.max(r);
        worst = worst.max((interp(&a.time, y(a), t) - r).abs());
    }
    worst / (hi - lo)
}

fn main() {
    logging::init(false, true);
    let d = fmu_dir();
    if !d.join("Artery1D.fmu").exists() || !d.join("Circulation0D.fmu").exists() {
        eprintln!("coupling bench: build the FMUs first (bash scripts/build-fmus.sh); looked in {}", d.display());
        std::process::exit(1);
    }
    let n = env_f64("COSIM_BENCH_N").unwrap_or(200.0) as i64;
    let stop = env_f64("COSIM_BENCH_STOP").unwrap_or(4.0);
    let quick = std::env::var("COSIM_BENCH_QUICK").is_ok_and(|v| v == "1");
    let base = RunOptions::default();
    let v = |label, algorithm, extrapolate, acceleration, tolerance| Variant { label, algorithm, extrapolate, acceleration, tolerance };
    let tol = base.tolerance;
    let variants = [
        v("gauss-seidel", Algorithm::GaussSeidel, true, Acceleration::IqnIls, tol),
        v("jacobi", Algorithm::Jacobi, true, Acceleration::IqnIls, tol),
        v("iterative (IQN-ILS)", Algorithm::Iterative, true, Acceleration::IqnIls, tol),
        v("iterative (Aitken)", Algorithm::Iterative, true, Acceleration::Aitken, tol),
        v("gauss-seidel, hold", Algorithm::GaussSeidel, false, Acceleration::IqnIls, tol),
        v("jacobi, hold", Algorithm::Jacobi, false, Acceleration::IqnIls, tol),
        v("iterative, hold, plain, 1e-10", Algorithm::Iterative, false, Acceleration::None, 1e-10),
    ];
    let reference_variant = v("reference", Algorithm::Iterative, true, Acceleration::IqnIls, 1e-10);
    println!("# coupling bench: Circulation0D + Artery1D, n = {n}, {stop} s; errors over the last beat against iterative at H = 1e-4 s");
    let reference = match run(n, stop, 1e-4, &reference_variant, None) {
        Ok(o) if o.failure.is_none() => o,
        Ok(o) => panic!("reference run failed: {}", o.failure.unwrap_or_default()),
        Err(e) => panic!("reference run: {e}"),
    };
    println!("reference: {} steps, {:.2} sweeps a step, {:.2} s wall", reference.steps, reference.sweeps.unwrap_or(1.0), reference.wall);
    println!("| H (s) | algorithm | p_mid | Q_u | exchanges | sweeps a step | wall (s) | outcome |");
    println!("|---|---|---|---|---|---|---|---|");
    let steps: &[f64] = if quick { &[1e-3] } else { &[1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2] };
    let line = |h: String, label: &str, o: &Outcome| {
        let (ep, eq) = (error(&reference, o, |o| &o.p_mid), error(&reference, o, |o| &o.q_u));
        let outcome = match (&o.failure, &o.adaptive) {
            (Some(f), _) => format!("stopped at t = {:.4} s: {f}", o.time.last().copied().unwrap_or(0.0)),
            (None, Some(a)) => format!("ok; {a}"),
            (None, None) => "ok".into(),
        };
        let (ep, eq) = if o.failure.is_some() { ("-".to_string(), "-".to_string()) } else { (format!("{ep:.1e}"), format!("{eq:.1e}")) };
        let sw = o.sweeps.map(|s| format!("{s:.2}")).unwrap_or_else(|| "1".into());
        println!("| {h} | {label} | {ep} | {eq} | {} | {sw} | {:.2} | {outcome} |", o.steps, o.wall);
    };
    for &h in steps {
        for var in &variants {
            match run(n, stop, h, var, None) {
                Ok(o) => line(format!("{h:e}"), var.label, &o),
                Err(e) => println!("| {h:e} | {} | - | - | - | - | - | {e} |", var.label),
            }
        }
    }
    for tol in [1e-2, 3e-3, 1e-3, 3e-4] {
        for var in &variants[..1] {
            let label = format!("{} --adaptive {tol:e} (H <= 2e-3 s)", var.label);
            match run(n, stop, 2e-3, var, Some(tol)) {
                Ok(o) => line("adaptive".into(), &label, &o),
                Err(e) => println!("| adaptive | {label} | - | - | - | - | - | {e} |"),
            }
        }
    }
}
