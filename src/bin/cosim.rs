//! `cosim`: a small FMI 2.0 co-simulation master.
//!
//! ```text
//! cosim run NAME=PATH.fmu [NAME=PATH.fmu ...] [--connect A.x=B.y ...] [--ssd FILE.ssd|FILE.ssp]
//!           [--set NAME.var=value ...] [--input NAME.var=FILE.csv ... [--input-period T]]
//!           [--stop T] [--step H]
//!           [--algorithm gauss-seidel|jacobi|iterative] [--no-extrapolation]
//!           [--acceleration none|aitken|iqn-ils] [--max-coupling-error E]
//!           [--adaptive TOL [--min-step H]] [--record NAME.var,...] [--out FILE.csv]
//!           [--write-ssp FILE.ssp]
//!           [--periodic TOL [--period T] [--periodic-depth M] [--periodic-max-beats N]
//!            [--periodic-state FMU.param=FMU.var ...] [--periodic-monitor NAME.var,...]
//!            [--periodic-restart-all] [--periodic-whole-state off|auto|on]]
//!           [--accuracy TOL]
//! cosim info PATH.fmu
//! cosim accuracy TOL
//! ```
//! With no FMU arguments (and no --ssd) `cosim run` runs the multiscale system
//! `circulation=target/fmu/Circulation0D.fmu artery=target/fmu/Artery1D.fmu`.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use artery_cosim::cosim::accuracy;
use artery_cosim::cosim::periodic::{CLI_DEFAULT_DEPTH, DEFAULT_MAX_BEATS};
use artery_cosim::cosim::{
    Acceleration, Algorithm, CosimError, DEFAULT_MAX_COUPLING_ERROR, Master, PeriodicOptions, RunOptions, System, SystemSpec,
    find_periodic, logging,
};
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "cosim", version, about = "Run FMI 2.0 co-simulation FMUs together (Gauss-Seidel, Jacobi or iterative coupling)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum WholeState {
    Off,
    Auto,
    On,
}

#[derive(Subcommand)]
enum Command {
    /// Load, connect and run a system of FMUs; writes CSV (SI units) of the recorded variables.
    Run(Box<RunArgs>),
    /// Print the variables of an FMU (name, causality, type, unit, start).
    Info {
        /// The .fmu file.
        fmu: PathBuf,
    },
    /// Print, as one JSON object, the setting `run --accuracy TOL` uses (n_cells, dt_max, step,
    /// rtol, periodic tolerance, the measured errors): for scripts that build their own runs.
    Accuracy {
        /// The accuracy (>= 3e-5).
        tol: f64,
    },
}

#[derive(clap::Args)]
struct RunArgs {
    /// FMUs as NAME=PATH.fmu. Default: circulation=target/fmu/Circulation0D.fmu artery=target/fmu/Artery1D.fmu
    #[arg(value_name = "NAME=PATH.fmu")]
    fmus: Vec<String>,
    /// Connect an output to an input, A.x=B.y (either order). Without any, each input is connected
    /// to the output of the same name of another FMU.
    #[arg(long = "connect", value_name = "A.x=B.y")]
    connect: Vec<String>,
    /// An SSP 1.0 system: a bare .ssd or an .ssp archive (components, connections, parameter values).
    #[arg(long, visible_alias = "ssp", value_name = "FILE")]
    ssd: Option<PathBuf>,
    /// Write the system this run uses (its FMUs, connections, values set, start, stop and step) as
    /// an SSP 1.0 archive, before running.
    #[arg(long, value_name = "FILE.ssp")]
    write_ssp: Option<PathBuf>,
    /// Set a parameter or start value before initialisation, NAME.var=value (SI units).
    #[arg(long = "set", value_name = "NAME.var=value")]
    set: Vec<String>,
    /// Feed a Real input from a table file, NAME.var=FILE.csv: a header line, then time,value rows
    /// (SI), linear between them (repeatable).
    #[arg(long = "input", value_name = "NAME.var=FILE.csv")]
    input: Vec<String>,
    /// With --input: repeat the tables with this period (s); without, each holds its last value.
    #[arg(long, value_name = "T", requires = "input")]
    input_period: Option<f64>,
    /// Stop time in s (default: 10 beats of 0.8 s; with --accuracy 2 beats of the periodic state).
    #[arg(long)]
    stop: Option<f64>,
    /// Communication step in s (default: the paper's 1e-4 s); with --adaptive the largest step.
    #[arg(long)]
    step: Option<f64>,
    /// Choose the segment's grid and stepping, the communication step and the periodic-state search
    /// for this accuracy of the last beats' mid-length waveforms against the periodic steady state
    /// (max |error| / peak-to-peak of p_mid and R_mid; 10 TOL for u_mid and Q_u), from the
    /// work-precision measurements of the default system (docs/results.md); TOL >= 3e-5.
    #[arg(long, value_name = "TOL")]
    accuracy: Option<f64>,
    /// Coupling algorithm.
    #[arg(long, value_enum, default_value_t = Algorithm::GaussSeidel)]
    algorithm: Algorithm,
    /// Hold every input at the newest value over a step (zero-order hold) instead of following a
    /// line: extrapolated from the source's value and slope, or interpolated to its new value.
    #[arg(long)]
    no_extrapolation: bool,
    /// Stop a fixed-step run when a step's coupling-error estimate (relative to the signal's range)
    /// passes this; `inf`: never.
    #[arg(long, default_value_t = DEFAULT_MAX_COUPLING_ERROR, value_name = "E")]
    max_coupling_error: f64,
    /// Adaptive communication step: each step chosen so that its coupling-error estimate stays
    /// below TOL, between --min-step and --step; a step above it is rejected (FMU states restored)
    /// and retried shorter.
    #[arg(long, value_name = "TOL")]
    adaptive: Option<f64>,
    /// With --adaptive: the smallest communication step, s.
    #[arg(long, default_value_t = 1e-6, value_name = "H")]
    min_step: f64,
    /// iterative: how the next guess is chosen (interface quasi-Newton IQN-ILS, Aitken relaxation,
    /// or the plain fixed point).
    #[arg(long, value_enum, default_value_t = Acceleration::IqnIls)]
    acceleration: Acceleration,
    /// Variables to record, NAME.var,... (repeatable). Default: every output and connected input.
    #[arg(long, value_name = "NAME.var,...")]
    record: Vec<String>,
    /// CSV output file; `-` for standard output.
    #[arg(long, default_value = "cosim.csv", value_name = "FILE.csv")]
    out: String,
    /// Stepping order of a Gauss-Seidel sweep, NAME,NAME,... (default: follows the connections,
    /// a cycle broken by the order the FMUs were given in).
    #[arg(long, value_name = "NAME,...", value_delimiter = ',')]
    order: Option<Vec<String>>,
    /// iterative: residual of the exchanged values (relative to each signal's range) at which a
    /// step has converged.
    #[arg(long, default_value_t = 1e-8)]
    tolerance: f64,
    /// iterative: the most sweeps of one step.
    #[arg(long, default_value_t = 20)]
    max_iterations: usize,
    /// iterative: the sweep that is repeated.
    #[arg(long, value_enum, default_value_t = Algorithm::GaussSeidel)]
    sweep: Algorithm,
    /// Start the run from the periodic steady state: beats until the restartable states (x = G(x),
    /// G the beat map) repeat to TOL (relative to their ranges) and the monitored variables are
    /// within TOL of their periodic state (the distance estimated from the decay of their
    /// beat-to-beat changes), plain or with Anderson acceleration (--periodic-depth); then the run
    /// goes from there to --stop as usual, its time counted from 0.
    #[arg(long, value_name = "TOL")]
    periodic: Option<f64>,
    /// With --periodic: the period, s (default: the parameter t_c of an FMU of the system).
    #[arg(long, value_name = "T")]
    period: Option<f64>,
    /// With --periodic: Anderson depth on the restartable states and, by --periodic-whole-state,
    /// the whole state of the FMUs that go on (0: plain beats; the default 4 with the whole state
    /// measured 21-75 % faster for the artery system than plain beats, docs/cosim.md).
    /// [default: 4; with --accuracy 0, measured faster for its coarse grids and loose tolerances]
    #[arg(long, value_name = "M")]
    periodic_depth: Option<usize>,
    /// With --periodic: the most beats of the search (then an error).
    #[arg(long, default_value_t = DEFAULT_MAX_BEATS, value_name = "N")]
    periodic_max_beats: usize,
    /// With --periodic: a restartable state, FMU.param=FMU.var (repeatable; default: every Real
    /// parameter NAME_0 with a Real output or local NAME of the same FMU).
    #[arg(long, value_name = "FMU.param=FMU.var")]
    periodic_state: Vec<String>,
    /// With --periodic: the variables whose estimated distance to their periodic state must be
    /// below TOL (default: the recorded Real ones).
    #[arg(long, value_name = "NAME.var,...")]
    periodic_monitor: Vec<String>,
    /// With --periodic: restart every FMU at each beat start (the others take their initial state
    /// again), not only those holding the restartable states.
    #[arg(long)]
    periodic_restart_all: bool,
    /// With --periodic and --periodic-depth > 0: extrapolate the whole state of the FMUs that go on
    /// too (their serialised FMU state; only this crate's FMUs, whose layout the master knows):
    /// `auto` those it can read, `on` all (an error for another FMU), `off` none.
    #[arg(long, value_enum, default_value_t = WholeState::Auto)]
    periodic_whole_state: WholeState,
    /// Turn the FMUs' debug logging on and print all their messages.
    #[arg(short, long)]
    verbose: bool,
    /// Print only errors (no warnings, no summary).
    #[arg(short, long)]
    quiet: bool,
}

fn parse_fmu_arg(s: &str) -> Result<(String, PathBuf), CosimError> {
    match s.split_once('=') {
        Some((n, p)) if !n.is_empty() && !p.is_empty() => Ok((n.to_string(), PathBuf::from(p))),
        _ => Err(CosimError::Config(format!("`{s}` is not of the form NAME=PATH.fmu"))),
    }
}

fn run(a: RunArgs) -> Result<(), CosimError> {
    logging::init(a.verbose, a.quiet);
    let mut spec = SystemSpec::default();
    for f in &a.fmus {
        spec.fmus.push(parse_fmu_arg(f)?);
    }
    if let Some(ssd) = &a.ssd {
        spec.add_ssd(ssd)?;
    }
    if spec.fmus.is_empty() {
        spec.fmus.push(("circulation".into(), PathBuf::from("target/fmu/Circulation0D.fmu")));
        spec.fmus.push(("artery".into(), PathBuf::from("target/fmu/Artery1D.fmu")));
    }
    for c in &a.connect {
        let (x, y) = c.split_once('=').ok_or_else(|| CosimError::Config(format!("--connect {c}: expected A.x=B.y")))?;
        spec.connections.push((x.trim().to_string(), y.trim().to_string(), "--connect".into()));
    }
    for s in &a.set {
        spec.sets.push((s.clone(), "--set".into()));
    }
    spec.inputs = a.input.clone();
    spec.input_period = a.input_period;
    spec.order = a.order.clone();
    let mut a = a;
    if let Some(tol) = a.accuracy {
        apply_accuracy(&mut a, &mut spec, tol)?;
    }
    let (stop, step) = (a.stop.unwrap_or(8.0), a.step.unwrap_or(1e-4));

    let system = System::build(&spec)?;
    if !a.quiet {
        for w in &system.warnings {
            eprintln!("cosim: warning: {w}");
        }
    }
    let opts = RunOptions {
        start: 0.0,
        stop,
        step,
        algorithm: a.algorithm,
        sweep: a.sweep,
        tolerance: a.tolerance,
        max_iterations: a.max_iterations,
        acceleration: a.acceleration,
        extrapolate: !a.no_extrapolation,
        max_coupling_error: a.max_coupling_error,
        adaptive: a.adaptive,
        min_step: a.min_step,
        record: if a.record.is_empty() { None } else { Some(a.record.clone()) },
        logging_on: a.verbose,
        progress: std::io::stderr().is_terminal() && !a.quiet,
    };
    let no_periodic = |o: &str| CosimError::Config(format!("{o} is an option of --periodic, which is not given"));
    if a.periodic.is_none() {
        for (given, o) in [
            (a.period.is_some(), "--period"),
            (!a.periodic_state.is_empty(), "--periodic-state"),
            (!a.periodic_monitor.is_empty(), "--periodic-monitor"),
        ] {
            if given {
                return Err(no_periodic(o));
            }
        }
    }
    if let Some(p) = &a.write_ssp {
        artery_cosim::cosim::ssd::write_ssp(&system, 0.0, stop, step, p)?;
        if !a.quiet {
            eprintln!("cosim: wrote the system to {}", p.display());
        }
    }
    let mut master = Master::new(system, opts)?;
    if let Some(tolerance) = a.periodic {
        let p = PeriodicOptions {
            tolerance,
            period: a.period,
            max_beats: a.periodic_max_beats,
            depth: a.periodic_depth.unwrap_or(CLI_DEFAULT_DEPTH),
            states: a.periodic_state.clone(),
            monitor: if a.periodic_monitor.is_empty() { None } else { Some(a.periodic_monitor.clone()) },
            restart_all: a.periodic_restart_all,
            whole_state: a.periodic_whole_state == WholeState::On,
            whole_state_auto: a.periodic_whole_state == WholeState::Auto,
        };
        let report = find_periodic(&mut master, &p)?;
        if !a.quiet {
            let line = format!("cosim: {report}");
            if a.out == "-" { eprintln!("{line}") } else { println!("{line}") }
        }
    }
    let to_stdout = a.out == "-";
    let mut out: Box<dyn Write> = if to_stdout {
        Box::new(std::io::BufWriter::new(std::io::stdout().lock()))
    } else {
        let f = std::fs::File::create(&a.out)
            .map_err(|e| CosimError::Io { path: PathBuf::from(&a.out), message: format!("cannot create the output file: {e}") })?;
        Box::new(std::io::BufWriter::new(f))
    };
    let summary = master.run(&mut *out, &a.out)?;
    if !a.quiet {
        let line = format!("cosim: {summary}");
        if to_stdout { eprintln!("{line}") } else { println!("{line}; results in {}", a.out) }
    }
    Ok(())
}

/// `--accuracy TOL`: the setting of [`accuracy::choose`] applied to the run's arguments (refusing
/// what would contradict it), reported on standard error.
fn apply_accuracy(a: &mut RunArgs, spec: &mut SystemSpec, tol: f64) -> Result<(), CosimError> {
    let conflict = |what: &str| CosimError::Config(format!("--accuracy chooses {what} itself: give one or the other"));
    if !a.fmus.is_empty() || a.ssd.is_some() {
        return Err(CosimError::Config(
            "--accuracy is measured for the default system (Circulation0D + Artery1D): it takes no FMU arguments and no --ssd".into(),
        ));
    }
    if a.step.is_some() {
        return Err(conflict("the communication step (--step)"));
    }
    if a.periodic.is_some() {
        return Err(conflict("the periodic-state search (--periodic)"));
    }
    if a.adaptive.is_some() {
        return Err(conflict("the communication step (--adaptive)"));
    }
    for s in &a.set {
        let name = s.split('=').next().unwrap_or("").trim();
        if ["artery.n_cells", "artery.dt_max", "artery.rtol", "artery.atol"].contains(&name) {
            return Err(conflict(&format!("the segment's grid and stepping ({name})")));
        }
    }
    let s = accuracy::choose(tol).map_err(CosimError::Config)?;
    spec.sets.push((format!("artery.n_cells={}", s.n_cells), "--accuracy".into()));
    spec.sets.push((format!("artery.dt_max={:e}", s.dt_max), "--accuracy".into()));
    if s.rtol > 0.0 {
        spec.sets.push((format!("artery.rtol={:e}", s.rtol), "--accuracy".into()));
    }
    a.step = Some(s.step);
    let periodic = tol * accuracy::PERIODIC_SHARE;
    a.periodic = Some(periodic);
    if a.periodic_monitor.is_empty() {
        a.periodic_monitor = vec!["artery.p_mid,artery.R_mid".into()];
    }
    // plain beats: on these coarse grids (heavily damped) and loose tolerances Anderson takes more
    // beats (--accuracy 1e-4: 18 against 12, 1e-3: 11 against 10)
    if a.periodic_depth.is_none() {
        a.periodic_depth = Some(0);
    }
    if a.stop.is_none() {
        a.stop = Some(2.0 * 0.8);
    }
    if !a.quiet {
        let e = s.expected(tol);
        let stepping = if s.rtol > 0.0 {
            format!("error-controlled internal steps, rtol = {:e}, dt_max = {:e} s", s.rtol, s.dt_max)
        } else {
            format!("fixed internal steps of {:e} s", s.dt_max)
        };
        eprintln!(
            "cosim: --accuracy {tol:e}: n_cells = {}, {stepping}, communication step {:e} s, the periodic state to {periodic:.1e} (p_mid, R_mid); measured for this setting: p_mid {:.1e}, R_mid {:.1e}, u_mid {:.1e}, Q_u {:.1e} of their peak-to-peak (docs/results.md)",
            s.n_cells, s.step, e[0], e[1], e[2], e[3]
        );
        if !a.set.is_empty() {
            eprintln!(
                "cosim: warning: --accuracy was measured for the default parameters; with --set {} it is not guaranteed",
                a.set.join(" --set ")
            );
        }
    }
    Ok(())
}

fn accuracy_json(tol: f64) -> Result<(), CosimError> {
    let s = accuracy::choose(tol).map_err(CosimError::Config)?;
    let e = s.expected(tol);
    println!(
        "{{\"accuracy\": {tol:e}, \"n_cells\": {}, \"dt_max\": {:e}, \"step\": {:e}, \"rtol\": {:e}, \"periodic\": {:e}, \"periodic_monitor\": [\"artery.p_mid\", \"artery.R_mid\"], \"expected\": {{\"p_mid\": {:e}, \"R_mid\": {:e}, \"u_mid\": {:e}, \"Q_u\": {:e}}}}}",
        s.n_cells,
        s.dt_max,
        s.step,
        s.rtol,
        tol * accuracy::PERIODIC_SHARE,
        e[0],
        e[1],
        e[2],
        e[3]
    );
    Ok(())
}

fn info(path: PathBuf) -> Result<(), CosimError> {
    let fmu = artery_cosim::cosim::fmu::Fmu::load(&path)?;
    let md = &fmu.md;
    println!("{} (FMI {}, modelIdentifier {}, GUID {})", md.model_name, md.fmi_version, md.model_identifier, md.guid);
    for v in &md.variables {
        println!(
            "  {:<12} {:<11} {:<8} {:<10} start={}",
            v.name,
            v.causality.as_str(),
            v.ty.as_str(),
            v.unit.as_deref().unwrap_or("-"),
            v.start.as_deref().unwrap_or("-")
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Run(a) => run(*a),
        Command::Info { fmu } => info(fmu),
        Command::Accuracy { tol } => accuracy_json(tol),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("cosim: error: {e}");
            ExitCode::FAILURE
        }
    }
}
