//! Work-precision of the default coupled case (issue 10, item 3): Circulation0D + Artery1D with the
//! default parameters, error of the last beat's mid-length waveforms against a converged periodic
//! reference, against the wall time of the run that produced them, for fixed grids (n cells, internal
//! step dt = communication step H) and for error-controlled internal steps (rtol) at a larger
//! communication step. As SciML's work-precision diagrams: each row is one setting, its error and its
//! cost.
//!
//! Error: max over the last beat of |y - y_ref| / peak-to-peak of y_ref, on the reference's time
//! points (the run resampled linearly), for p_mid, R_mid, u_mid and Q_u. The reference: n = 1600,
//! dt = H = 2.5e-5 s, run until its beat-to-beat change is below 1e-6 (cached in
//! target/work-precision/; its beat-to-beat change is printed). Each run is its own whole job: the
//! beats it needs to be periodic (plain stepping: WP_BEATS beats, default 10, the default run's
//! length) and the wall time of all of them; the table prints the run's own last beat-to-beat change,
//! which bounds how far its last beat is from its periodic state.
//!
//! `cargo bench --bench work_precision` (needs `scripts/build-fmus.sh` first; about 15 min with the
//! reference, which is cached). Environment: WP_QUICK=1 (a few rows), WP_BEATS (beats a run),
//! WP_REF_N, WP_REF_DT, WP_REF_BEATS (the reference), WP_FIXED (n:dt,n:dt,... instead of the grid),
//! WP_RTOL (n:H:rtol,... instead of the tolerance rows). The table and the figure: docs/results.md.

mod support;
use support::interp;

use std::path::{Path, PathBuf};
use std::time::Instant;

use artery_cosim::cosim::accuracy;
use artery_cosim::cosim::{Master, PeriodicOptions, RunOptions, System, SystemSpec, find_periodic, logging};

const PERIOD: f64 = 0.8;
const SIGNALS: [&str; 4] = ["artery.p_mid", "artery.R_mid", "artery.u_mid", "artery.Q_u"];

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"))
}

fn env_f64(k: &str) -> Option<f64> {
    std::env::var(k).ok().and_then(|v| v.parse().ok())
}

/// One setting of the coupled run.
#[derive(Clone, Debug)]
struct Case {
    n: i64,
    /// communication step (s)
    h: f64,
    /// the segment's dt_max (s)
    dt_max: f64,
    /// the segment's rtol (0: fixed internal steps of dt_max)
    rtol: f64,
    /// plain beats (when `periodic` is None), or the beats recorded after the periodic search
    beats: usize,
    /// run to the periodic state first (`--periodic TOL` on p_mid, R_mid, u_mid, Q_u)
    periodic: Option<f64>,
    /// `cosim run --accuracy TOL` (the setting, periodic search on p_mid and R_mid to TOL/3)
    accuracy: Option<f64>,
    /// the periodic search with Anderson(4) on the whole state (cosim run --periodic's default)
    accelerate: bool,
}

impl Case {
    fn label(&self) -> String {
        if let Some(t) = self.accuracy {
            return format!(
                "--accuracy {t:.0e} (n = {}, dt = {:.1e} s, H = {:.1e} s{})",
                self.n,
                self.dt_max,
                self.h,
                if self.rtol > 0.0 { format!(", rtol = {:.0e}", self.rtol) } else { String::new() }
            );
        }
        if self.rtol > 0.0 {
            format!("n = {}, rtol = {:.0e}, H = {:.0e} s", self.n, self.rtol, self.h)
        } else {
            format!("n = {}, dt = H = {:.1e} s", self.n, self.h)
        }
    }
}

/// A run's recorded time and the four signals.
struct Outcome {
    time: Vec<f64>,
    y: [Vec<f64>; 4],
    wall: f64,
    failure: Option<String>,
    /// beats run in all (the periodic search's included)
    beats_run: usize,
    /// the periodic search's estimated distance to the periodic state
    distance: Option<f64>,
}

fn run(c: &Case) -> Outcome {
    let d = target_dir().join("fmu");
    let mut sets = vec![format!("artery.n_cells={}", c.n), format!("artery.dt_max={:e}", c.dt_max)];
    if c.rtol > 0.0 {
        sets.push(format!("artery.rtol={:e}", c.rtol));
    }
    let spec = SystemSpec {
        fmus: vec![("circulation".into(), d.join("Circulation0D.fmu")), ("artery".into(), d.join("Artery1D.fmu"))],
        sets: sets.into_iter().map(|s| (s, "bench".to_string())).collect(),
        ..SystemSpec::default()
    };
    let fail = |e: String| Outcome { time: vec![], y: Default::default(), wall: 0.0, failure: Some(e), beats_run: 0, distance: None };
    let system = match System::build(&spec) {
        Ok(s) => s,
        Err(e) => return fail(e.to_string()),
    };
    let opts = RunOptions { stop: c.beats as f64 * PERIOD, step: c.h, record: Some(vec![SIGNALS.join(",")]), ..RunOptions::default() };
    let t0 = Instant::now();
    let mut m = match Master::new(system, opts) {
        Ok(m) => m,
        Err(e) => return fail(e.to_string()),
    };
    let mut extra = (0, None);
    if let Some(tol) = c.periodic {
        let p = PeriodicOptions {
            tolerance: tol,
            max_beats: 200,
            monitor: Some(if c.accuracy.is_some() {
                SIGNALS[..2].iter().map(|s| s.to_string()).collect()
            } else {
                SIGNALS.iter().map(|s| s.to_string()).collect()
            }),
            depth: if c.accelerate { artery_cosim::cosim::periodic::CLI_DEFAULT_DEPTH } else { 0 },
            whole_state_auto: c.accelerate,
            ..PeriodicOptions::default()
        };
        match find_periodic(&mut m, &p) {
            Ok(r) => extra = (r.evaluations + 1, Some(r.distance)),
            Err(e) => return fail(e.to_string().chars().take(100).collect()),
        }
    }
    let mut csv: Vec<u8> = Vec::new();
    let r = m.run(&mut csv, "memory");
    let wall = t0.elapsed().as_secs_f64();
    let mut o = parse(&String::from_utf8_lossy(&csv));
    o.wall = wall;
    o.beats_run = c.beats + extra.0;
    o.distance = extra.1;
    if let Err(e) = r {
        o.failure = Some(e.to_string().chars().take(100).collect());
    }
    o
}

fn parse(text: &str) -> Outcome {
    let mut o = Outcome { time: vec![], y: Default::default(), wall: 0.0, failure: None, beats_run: 0, distance: None };
    for line in text.lines().skip(1) {
        let f: Vec<f64> = line.split(',').filter_map(|x| x.parse().ok()).collect();
        if f.len() == 5 {
            o.time.push(f[0]);
            for k in 0..4 {
                o.y[k].push(f[k + 1]);
            }
        }
    }
    o
}

fn write_csv(o: &Outcome, path: &Path) {
    let mut s = format!("time,{}\n", SIGNALS.join(","));
    for i in 0..o.time.len() {
        s.push_str(&format!("{:e},{:e},{:e},{:e},{:e}\n", o.time[i], o.y[0][i], o.y[1][i], o.y[2][i], o.y[3][i]));
    }
    std::fs::write(path, s).expect("write the reference");
}

/// max |a - b| / peak-to-peak of b over b's beat [t_b, t_b + PERIOD], a's beat starting at t_a
/// (each signal).
fn beat_error(a: &Outcome, t_a: f64, b: &Outcome, t_b: f64) -> [f64; 4] {
    let mut out = [0.0; 4];
    for (k, e) in out.iter_mut().enumerate() {
        let (mut lo, mut hi, mut worst) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        for (i, &t) in b.time.iter().enumerate() {
            if t < t_b - 1e-9 || t > t_b + PERIOD + 1e-9 {
                continue;
            }
            let r = b.y[k][i];
            lo = lo.min(r);
            hi = hi.max(r);
            worst = worst.max((interp(&a.time, &a.y[k], t - t_b + t_a) - r).abs());
        }
        *e = worst / (hi - lo);
    }
    out
}

fn last_beat_start(o: &Outcome) -> f64 {
    let t_end = o.time.last().copied().unwrap_or(0.0);
    ((t_end / PERIOD).round() - 1.0) * PERIOD
}

/// The run's own beat-to-beat change: its last beat against the one before (max over the signals).
fn beat_change(o: &Outcome) -> f64 {
    let t = last_beat_start(o);
    beat_error(o, t - PERIOD, o, t).into_iter().fold(0.0, f64::max)
}

/// The last beat-to-beat change and the estimated distance of the last beat to the periodic state:
/// with changes decaying by a factor rho a beat (the last two changes), the distance is
/// change rho/(1 - rho); infinite when the changes do not decay, NaN with fewer than three beats.
fn periodicity(o: &Outcome) -> (f64, f64) {
    let t = last_beat_start(o);
    let change = |back: f64| beat_error(o, t - (back + 1.0) * PERIOD, o, t - back * PERIOD).into_iter().fold(0.0, f64::max);
    let c0 = change(0.0);
    if o.time.first().copied().unwrap_or(0.0) > t - 2.0 * PERIOD + 1e-6 {
        return (c0, f64::NAN);
    }
    let rho = c0 / change(1.0);
    println!("  (beat-to-beat changes of the last beats: {:.2e}, {:.2e}, {:.2e}; rho = {rho:.3})", change(2.0), change(1.0), c0);
    (c0, if rho < 1.0 { c0 * rho / (1.0 - rho) } else { f64::INFINITY })
}

fn reference() -> Outcome {
    let n = env_f64("WP_REF_N").unwrap_or(1600.0) as i64;
    let dt = env_f64("WP_REF_DT").unwrap_or(2.5e-5);
    // WP_REF_PERIODIC = TOL (default 1e-6): the periodic search (Anderson(4) on the whole state)
    // to an estimated distance TOL, then 4 beats recorded; 0: WP_REF_BEATS plain beats
    let periodic = env_f64("WP_REF_PERIODIC").unwrap_or(1e-6);
    let (periodic, beats) = if periodic > 0.0 { (Some(periodic), 4) } else { (None, env_f64("WP_REF_BEATS").unwrap_or(60.0) as usize) };
    let dir = target_dir().join("work-precision");
    std::fs::create_dir_all(&dir).expect("target/work-precision");
    let path = match periodic {
        Some(t) => dir.join(format!("reference-n{n}-dt{dt:e}-periodic{t:e}.csv")),
        None => dir.join(format!("reference-n{n}-dt{dt:e}-beats{beats}.csv")),
    };
    let case = Case { n, h: dt, dt_max: dt, rtol: 0.0, beats, periodic, accuracy: None, accelerate: true };
    let o = if let Ok(text) = std::fs::read_to_string(&path) {
        println!("reference {} ({beats} beats): cached in {}", case.label(), path.display());
        parse(&text)
    } else {
        println!("reference {} ({beats} beats): running (cached afterwards in {})", case.label(), path.display());
        let o = run(&case);
        if let Some(f) = &o.failure {
            panic!("reference run failed: {f}");
        }
        println!(
            "reference: {:.1} s wall, {} beats{}",
            o.wall,
            o.beats_run,
            o.distance.map(|d| format!(", periodic search's distance estimate {d:.2e}")).unwrap_or_default()
        );
        // keep the last four beats (three beat-to-beat changes: the decay rate per beat)
        let t0 = last_beat_start(&o) - 3.0 * PERIOD - 1e-9;
        let keep: Vec<usize> = (0..o.time.len()).filter(|&i| o.time[i] >= t0).collect();
        let cut = Outcome {
            time: keep.iter().map(|&i| o.time[i]).collect(),
            y: std::array::from_fn(|k| keep.iter().map(|&i| o.y[k][i]).collect()),
            wall: o.wall,
            failure: None,
            beats_run: o.beats_run,
            distance: None,
        };
        write_csv(&cut, &path);
        cut
    };
    let (change, distance) = periodicity(&o);
    println!(
        "reference beat-to-beat change (max over p_mid, R_mid, u_mid, Q_u): {change:.2e}; estimated distance to the periodic state {distance:.2e}{}",
        if distance > 1e-6 { "  ** not periodic to 1e-6 **" } else { "" }
    );
    o
}

fn parse_list(var: &str) -> Option<Vec<Vec<f64>>> {
    let v = std::env::var(var).ok()?;
    Some(v.split(',').map(|item| item.split(':').filter_map(|x| x.parse().ok()).collect::<Vec<f64>>()).filter(|v| !v.is_empty()).collect())
}

fn main() {
    logging::init(false, true);
    let d = target_dir().join("fmu");
    if !d.join("Artery1D.fmu").exists() || !d.join("Circulation0D.fmu").exists() {
        eprintln!("work_precision bench: build the FMUs first (bash scripts/build-fmus.sh); looked in {}", d.display());
        std::process::exit(1);
    }
    let quick = std::env::var("WP_QUICK").is_ok_and(|v| v == "1");
    // WP_PERIODIC = TOL: every run goes to its periodic state first (estimated distance < TOL),
    // then records one beat; else WP_BEATS plain beats
    let periodic = env_f64("WP_PERIODIC");
    let beats = if periodic.is_some() { 1 } else { env_f64("WP_BEATS").unwrap_or(10.0) as usize };
    let reference = reference();
    let t_ref = last_beat_start(&reference);
    let mut cases = Vec::new();
    match parse_list("WP_FIXED") {
        Some(l) => cases.extend(l.iter().map(|v| Case {
            n: v[0] as i64,
            h: v[1],
            dt_max: v[1],
            rtol: 0.0,
            beats,
            periodic,
            accuracy: None,
            accelerate: false,
        })),
        None => {
            let ns: &[i64] = if quick { &[50, 100, 200] } else { &[50, 100, 200, 400, 800, 1600] };
            let dts: &[f64] = if quick { &[1e-4, 4e-4] } else { &[5e-5, 1e-4, 2e-4, 4e-4, 8e-4] };
            for &n in ns {
                for &dt in dts {
                    cases.push(Case { n, h: dt, dt_max: dt, rtol: 0.0, beats, periodic, accuracy: None, accelerate: false });
                }
            }
        }
    }
    match parse_list("WP_RTOL") {
        Some(l) => cases.extend(l.iter().map(|v| Case {
            n: v[0] as i64,
            h: v[1],
            dt_max: v[1],
            rtol: v[2],
            beats,
            periodic,
            accuracy: None,
            accelerate: false,
        })),
        None => {
            let ns: &[i64] = if quick { &[100] } else { &[100, 400] };
            let tols: &[f64] = if quick { &[1e-6, 1e-8] } else { &[1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9] };
            for &n in ns {
                for &rtol in tols {
                    cases.push(Case { n, h: 1e-3, dt_max: 1e-3, rtol, beats, periodic, accuracy: None, accelerate: false });
                }
            }
        }
    }
    // `cosim run --accuracy TOL`: the chosen setting, end to end (WP_ACCURACY=0: none)
    if std::env::var("WP_ACCURACY").map(|v| v != "0").unwrap_or(true) {
        for tol in [1e-2, 1e-3, 3e-4, 1e-4, 3e-5] {
            let s = accuracy::choose(tol).expect("a measured setting");
            cases.push(Case {
                n: s.n_cells,
                h: s.step,
                dt_max: s.dt_max,
                rtol: s.rtol,
                beats: 2,
                periodic: Some(tol * accuracy::PERIODIC_SHARE),
                accuracy: Some(tol),
                accelerate: false,
            });
        }
    }
    match periodic {
        Some(t) => println!(
            "# work-precision: Circulation0D + Artery1D, default parameters, each run to its periodic state (--periodic {t:e}) and one beat more (gauss-seidel, extrapolated inputs)"
        ),
        None => println!(
            "# work-precision: Circulation0D + Artery1D, default parameters, {beats} beats a run (gauss-seidel, extrapolated inputs)"
        ),
    }
    println!("# error: max |y - y_ref| over the last beat / peak-to-peak of y_ref; x real time = simulated s / wall s; 0D side included");
    println!("| setting | p_mid | R_mid | u_mid | Q_u | own beat-to-beat change | beats | wall (s) | x real time | wall a beat (s) |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for c in &cases {
        let o = run(c);
        if let Some(f) = &o.failure {
            println!("| {} | - | - | - | - | - | - | {:.2} | failed: {f} | |", c.label(), o.wall);
            continue;
        }
        let e = beat_error(&o, last_beat_start(&o), &reference, t_ref);
        if let Some(t) = c.accuracy {
            let ok = e[0] <= t && e[1] <= t && e[2] <= 10.0 * t && e[3] <= 10.0 * t;
            println!(
                "  --accuracy {t:e}: {} (p_mid, R_mid <= {t:e}; u_mid, Q_u <= {:e})",
                if ok { "met" } else { "** NOT MET **" },
                10.0 * t
            );
        }
        let beats_run = o.beats_run.max(1) as f64;
        println!(
            "| {} | {:.1e} | {:.1e} | {:.1e} | {:.1e} | {} | {} | {:.2} | {:.1} | {:.3} |",
            c.label(),
            e[0],
            e[1],
            e[2],
            e[3],
            match o.distance {
                Some(d) => format!("periodic, distance {d:.1e}"),
                None => format!("{:.1e}", beat_change(&o)),
            },
            o.beats_run,
            o.wall,
            beats_run * PERIOD / o.wall,
            o.wall / beats_run
        );
    }
}
