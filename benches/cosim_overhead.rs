//! FMI overhead of the `cosim` master: the coupled system at the paper's communication step
//! (1e-4 s) run through the packaged FMUs (loaded with libloading, every exchange through
//! fmi2SetReal/fmi2DoStep/fmi2GetReal) against the same Rust models called directly in one process
//! through `CoSimModel` (same Gauss-Seidel sweep, same exchanged values, no C boundary).
//!
//! `cargo bench --bench cosim_overhead` (needs `scripts/build-fmus.sh` first). Pairs benchmarked:
//! Circulation0D + Windkessel always; Circulation0D + Artery1D and Windkessel + Artery1D when
//! target/fmu/Artery1D.fmu exists (the direct side needs Artery1D in `fmus::direct_model`).
//! Environment: COSIM_BENCH_STOP (simulated seconds, default 8 for the 0D pair, 0.8 with Artery1D),
//! COSIM_BENCH_REPEAT (best of N, default 5; 1 with Artery1D).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use artery_cosim::cosim::system::SetValue;
use artery_cosim::cosim::{Algorithm, Master, RunOptions, System, SystemSpec, logging};
use artery_cosim::fmi2::direct::DirectModel;

const STEP: f64 = 1e-4;

/// The wall time of a run and the final value of every connection's source: (FMU, value reference, value).
type Outcome = (Duration, Vec<(usize, u32, f64)>);

fn fmu_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"))
        .join("fmu")
}

struct Case {
    label: &'static str,
    spec: SystemSpec,
    stop: f64,
    repeat: usize,
}

fn env_f64(k: &str) -> Option<f64> {
    std::env::var(k).ok().and_then(|v| v.parse().ok())
}

fn cases() -> Vec<Case> {
    let d = fmu_dir();
    let mut out = Vec::new();
    let mut circ_wk = SystemSpec {
        fmus: vec![("circ".into(), d.join("Circulation0D.fmu")), ("wk".into(), d.join("Windkessel.fmu"))],
        ..SystemSpec::default()
    };
    for (a, b) in [("circ.p_u", "wk.p_d"), ("wk.Q_d", "circ.Q_u"), ("wk.p_u", "circ.p_d"), ("circ.Q_d", "wk.Q_u")] {
        circ_wk.connections.push((a.into(), b.into(), "bench".into()));
    }
    let repeat = std::env::var("COSIM_BENCH_REPEAT").ok().and_then(|v| v.parse().ok());
    // The same pair with a costlier 0D step (100 internal steps per communication step instead of
    // 1): how the fixed FMI cost per step weighs against a model that does real work.
    let mut heavy = circ_wk.clone();
    heavy.sets.push(("circ.dt_max=1e-6".into(), "bench".into()));
    out.push(Case {
        label: "Circulation0D + Windkessel",
        spec: circ_wk,
        stop: env_f64("COSIM_BENCH_STOP").unwrap_or(8.0),
        repeat: repeat.unwrap_or(5),
    });
    out.push(Case {
        label: "  same, circ.dt_max=1e-6",
        spec: heavy,
        stop: env_f64("COSIM_BENCH_STOP").unwrap_or(8.0),
        repeat: repeat.unwrap_or(3),
    });
    if d.join("Artery1D.fmu").exists() {
        for (label, zero_d) in [("Circulation0D + Artery1D", "Circulation0D.fmu"), ("Windkessel + Artery1D", "Windkessel.fmu")] {
            let mut s = SystemSpec {
                fmus: vec![("circulation".into(), d.join(zero_d)), ("artery".into(), d.join("Artery1D.fmu"))],
                ..SystemSpec::default()
            };
            if zero_d == "Windkessel.fmu" {
                // explicit coupling through the Windkessel's small R_c diverges on finer grids
                // (docs/stability.md section 7): the grid where it runs
                s.sets.push(("artery.n_cells=50".into(), "bench".into()));
            }
            out.push(Case { label, spec: s, stop: env_f64("COSIM_BENCH_STOP").unwrap_or(0.8), repeat: repeat.unwrap_or(1) });
        }
    } else {
        println!("(target/fmu/Artery1D.fmu is absent: the Artery1D pairs are not benchmarked)");
    }
    out
}

/// Through the FMUs: the master's initialisation, then its Gauss-Seidel steps (timed).
fn run_fmi(case: &Case) -> Result<Outcome, String> {
    let system = System::build(&case.spec).map_err(|e| e.to_string())?;
    // held inputs: the in-process loop it is compared with holds them too
    let opts = RunOptions {
        stop: case.stop,
        step: STEP,
        algorithm: Algorithm::GaussSeidel,
        extrapolate: false,
        record: Some(vec![]),
        ..RunOptions::default()
    };
    let mut m = Master::new(system, opts).map_err(|e| e.to_string())?;
    m.initialize().map_err(|e| e.to_string())?;
    let n = ((case.stop / STEP) - 1e-9).ceil() as usize;
    let t0 = Instant::now();
    for i in 0..n {
        m.step(STEP).map_err(|e| e.to_string())?;
        m.time = (i + 1) as f64 * STEP;
    }
    let wall = t0.elapsed();
    let mut finals = Vec::new();
    for c in m.system.connections.clone() {
        let mut v = [0.0];
        m.instances[c.from].get_real(&[c.from_vr], &mut v).map_err(|e| e.to_string())?;
        finals.push((c.from, c.from_vr, v[0]));
    }
    Ok((wall, finals))
}

/// The same models in process: same initialisation order, same Gauss-Seidel sweep.
fn run_direct(case: &Case) -> Result<Option<Outcome>, String> {
    let system = System::build(&case.spec).map_err(|e| e.to_string())?;
    let mut models: Vec<Box<dyn DirectModel>> = Vec::new();
    for f in &system.fmus {
        match artery_cosim::fmus::direct_model(&f.md.model_identifier) {
            Some(m) => models.push(m),
            None => return Ok(None),
        }
    }
    for s in &system.settings {
        match s.value {
            SetValue::Real(x) => models[s.fmu].set_real(s.vr, x)?,
            SetValue::Integer(x) => models[s.fmu].set_integer(s.vr, x)?,
            SetValue::Boolean(x) => models[s.fmu].set_boolean(s.vr, x)?,
        }
    }
    let conns = system.connections.clone();
    let mut done: Vec<usize> = Vec::new();
    for &k in &system.order {
        for c in conns.iter().filter(|c| c.to == k && done.contains(&c.from)) {
            let v = models[c.from].get_real(c.from_vr)?;
            models[k].set_real(c.to_vr, v)?;
        }
        models[k].initialize(0.0)?;
        done.push(k);
    }
    let n = ((case.stop / STEP) - 1e-9).ceil() as usize;
    let t0 = Instant::now();
    for i in 0..n {
        let t = i as f64 * STEP;
        for &k in &system.order {
            for c in conns.iter().filter(|c| c.to == k) {
                let v = models[c.from].get_real(c.from_vr)?;
                models[k].set_real(c.to_vr, v)?;
            }
            models[k].do_step(t, STEP).map_err(|e| format!("{e:?}"))?;
        }
    }
    let wall = t0.elapsed();
    let mut finals = Vec::new();
    for c in &conns {
        finals.push((c.from, c.from_vr, models[c.from].get_real(c.from_vr)?));
    }
    Ok(Some((wall, finals)))
}

fn main() {
    logging::init(false, false);
    if !fmu_dir().join("Circulation0D.fmu").exists() || !fmu_dir().join("Windkessel.fmu").exists() {
        eprintln!("cosim_overhead: the FMUs are missing: run scripts/build-fmus.sh first");
        std::process::exit(1);
    }
    println!("FMI overhead of cosim, communication step {STEP} s, Gauss-Seidel (best of N runs)");
    println!(
        "{:<28} {:>8} {:>10} {:>12} {:>12} {:>12} {:>12} {:>10} {:>12}",
        "system", "sim [s]", "steps", "FMI wall [s]", "FMI RTF", "direct [s]", "direct RTF", "overhead", "per step"
    );
    for case in cases() {
        let mut best_fmi: Option<Outcome> = None;
        let mut best_direct: Option<Outcome> = None;
        let mut direct_available = true;
        for _ in 0..case.repeat.max(1) {
            match run_fmi(&case) {
                Ok(r) => {
                    if best_fmi.as_ref().is_none_or(|b| r.0 < b.0) {
                        best_fmi = Some(r)
                    }
                }
                Err(e) => {
                    println!("{:<28} FMI run failed: {e}", case.label);
                    break;
                }
            }
            match run_direct(&case) {
                Ok(Some(r)) => {
                    if best_direct.as_ref().is_none_or(|b| r.0 < b.0) {
                        best_direct = Some(r)
                    }
                }
                Ok(None) => direct_available = false,
                Err(e) => println!("{:<28} direct run failed: {e}", case.label),
            }
        }
        let Some((fmi, fmi_vals)) = best_fmi else { continue };
        let steps = ((case.stop / STEP) - 1e-9).ceil() as usize;
        let rtf = |d: Duration| case.stop / d.as_secs_f64();
        match (&best_direct, direct_available) {
            (Some((direct, dvals)), true) => {
                let overhead = fmi.as_secs_f64() / direct.as_secs_f64() - 1.0;
                let per_step = (fmi.as_secs_f64() - direct.as_secs_f64()) / steps as f64 * 1e6;
                println!(
                    "{:<28} {:>8} {:>10} {:>12.4} {:>12.1} {:>12.4} {:>12.1} {:>9.1}% {:>9.3} us",
                    case.label,
                    case.stop,
                    steps,
                    fmi.as_secs_f64(),
                    rtf(fmi),
                    direct.as_secs_f64(),
                    rtf(*direct),
                    overhead * 100.0,
                    per_step
                );
                let same = fmi_vals.iter().zip(dvals).all(|(a, b)| a.2 == b.2);
                println!("{:<28} final exchanged values of the two runs identical: {same}", "");
            }
            _ => println!(
                "{:<28} {:>8} {:>10} {:>12.4} {:>12.1}   direct: n/a (add the model to artery_cosim::fmus::direct_model)",
                case.label,
                case.stop,
                steps,
                fmi.as_secs_f64(),
                rtf(fmi)
            ),
        }
    }
    println!("target: overhead below 5 % on the paper's system (Circulation0D + Artery1D); the 0D pair costs");
    println!("well under a microsecond a step to compute, so its overhead shows the fixed cost of the FMI calls.");
}
