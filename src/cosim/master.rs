//! Running a [`System`]: instantiation and initialisation in dependency order, the coupling
//! algorithms (Gauss-Seidel, Jacobi, iterative with saved FMU states and an accelerator), with
//! extrapolated and interpolated inputs, a coupling-error estimate on every step (which stops a
//! fixed-step run whose estimate passes a bound, and chooses the step of an adaptive run), CSV
//! output as it goes, and the run summary. What each option buys, measured: docs/cosim.md.

use std::fmt;
use std::io::Write;
use std::time::{Duration, Instant};

use nalgebra::DVector;

use super::coupling::{Acceleration, Accelerator, Range, backward_slope};
use super::error::{CosimError, Result};
use super::fmu::Instance;
use super::md::{Causality, VarType};
use super::system::{SetValue, System};

/// How the FMUs exchange values over a communication step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Algorithm {
    /// Step the FMUs one after the other in the stepping order, each with the newest values of
    /// the FMUs before it (the paper's sequence: 0D side first, then the 1D side).
    GaussSeidel,
    /// Step every FMU with the values of the previous communication point.
    Jacobi,
    /// Repeat the step from saved FMU states until the exchanged values stop changing.
    Iterative,
}

impl Algorithm {
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::GaussSeidel => "gauss-seidel",
            Algorithm::Jacobi => "jacobi",
            Algorithm::Iterative => "iterative",
        }
    }
}

#[derive(Clone, Debug)]
pub struct RunOptions {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    pub algorithm: Algorithm,
    /// The sweep repeated by `iterative` (gauss-seidel or jacobi).
    pub sweep: Algorithm,
    /// Relative change of the exchanged values below which `iterative` stops.
    pub tolerance: f64,
    pub max_iterations: usize,
    /// How `iterative` chooses the next iterate.
    pub acceleration: Acceleration,
    /// Inputs follow a line over the step (extrapolated from the source's value and slope at the
    /// step start, or interpolated to the source's new value when it has already stepped); false:
    /// the zero-order hold (each input held at the newest value over the step).
    pub extrapolate: bool,
    /// A fixed-step run stops when a step's coupling-error estimate (relative to the signal's
    /// range, see [`Summary::coupling`]) passes this; infinity: never.
    pub max_coupling_error: f64,
    /// Adaptive communication step with this tolerance on the coupling-error estimate: `step` is
    /// then the largest step and `min_step` the smallest.
    pub adaptive: Option<f64>,
    pub min_step: f64,
    /// Variables to record (`NAME.var`); `None`: every output and every connected input.
    pub record: Option<Vec<String>>,
    /// Passed to fmi2Instantiate as loggingOn.
    pub logging_on: bool,
    /// Show a progress bar (the caller decides: only on a terminal).
    pub progress: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            start: 0.0,
            stop: 8.0,
            step: 1e-4,
            algorithm: Algorithm::GaussSeidel,
            sweep: Algorithm::GaussSeidel,
            tolerance: 1e-8,
            max_iterations: 20,
            acceleration: Acceleration::IqnIls,
            extrapolate: true,
            max_coupling_error: DEFAULT_MAX_COUPLING_ERROR,
            adaptive: None,
            min_step: 1e-6,
            record: None,
            logging_on: false,
            progress: false,
        }
    }
}

/// The default of [`RunOptions::max_coupling_error`] (docs/cosim.md: how it was chosen).
pub const DEFAULT_MAX_COUPLING_ERROR: f64 = 3e-2;
/// Communication steps before the coupling error of a signal without a declared `nominal` is
/// estimated (its range so far is its scale).
const WARM_UP_STEPS: usize = 20;
/// The adaptive step's controller: the next step is the last times SAFETY (tol/est)^(1/order),
/// at most MAX_GROWTH times the last (docs/cosim.md: the rejections measured with other values).
const SAFETY: f64 = 0.8;
const MAX_GROWTH: f64 = 1.5;
/// Steps of IQN-ILS whose columns are reused.
const IQN_REUSE: usize = 4;

/// The largest coupling-error estimate of a run: where and when.
#[derive(Clone, Debug, Default)]
pub struct CouplingStats {
    pub worst: f64,
    pub time: f64,
    pub connection: String,
}

/// Statistics of an adaptive run.
#[derive(Clone, Debug, Default)]
pub struct AdaptiveStats {
    pub accepted: usize,
    pub rejected: usize,
    pub min_step: f64,
    pub max_step: f64,
    pub tolerance: f64,
    pub at_min_step_above_tolerance: usize,
}

impl AdaptiveStats {
    /// Counts an accepted step of `h`, with the smallest and largest so far.
    fn accept(&mut self, h: f64) {
        self.accepted += 1;
        self.min_step = if self.accepted == 1 { h } else { self.min_step.min(h) };
        self.max_step = self.max_step.max(h);
    }
}

/// A step [`StepControl::trial`] chose.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Trial {
    step: f64,
    /// It ends on the stop time.
    last: bool,
    /// It may be retried shorter (rejected or discarded).
    shortenable: bool,
}

/// The adaptive step's rules, apart from the FMUs: the step to try, the step after a discard or a
/// rejection, and the next step after an accepted one (docs/cosim.md, "What a run does", item 7).
#[derive(Clone, Copy, Debug)]
struct StepControl {
    tol: f64,
    /// The order of the estimate in h: 2 with extrapolated inputs, 1 with held ones.
    order: f64,
    hmin: f64,
    hmax: f64,
}

impl StepControl {
    /// The rules of a run with `opts` at the tolerance `tol`.
    fn of(opts: &RunOptions, tol: f64) -> StepControl {
        StepControl { tol, order: if opts.extrapolate { 2.0 } else { 1.0 }, hmin: opts.min_step, hmax: opts.step }
    }

    /// The first step: a sixteenth of the largest (the first step has no history for the
    /// slopes), at least the smallest.
    fn first(&self) -> f64 {
        (self.hmax / 16.0).max(self.hmin)
    }

    /// The step to try from `h` with `remaining` left to the stop: whether it lands on the stop,
    /// and whether it may be retried shorter.
    /// - Within a relative 1e-9 of the rest, or longer: the rest.
    /// - One that would leave less than the smallest step: half the rest (two steps to the
    ///   stop, each at least the smallest), or, when the rest is shorter than two smallest steps,
    ///   the rest.
    /// - A step to the stop with less than two smallest steps left cannot be shortened (a shorter
    ///   one would leave less than the smallest), nor can one within round-off of the smallest.
    ///
    /// Each retry is then shorter than the step it replaces or cannot be retried, so that the
    /// loop of rejections ends.
    fn trial(&self, h: f64, remaining: f64) -> Trial {
        // (two smallest steps within round-off: the halves are then the smallest)
        let two_left = remaining >= 2.0 * self.hmin * (1.0 - 1e-9);
        let (step, last) = if h >= remaining * (1.0 - 1e-9) {
            (remaining, true)
        } else if remaining - h < self.hmin {
            if two_left { (0.5 * remaining, false) } else { (remaining, true) }
        } else {
            (h, false)
        };
        Trial { step, last, shortenable: self.can_shorten(step) && (two_left || !last) }
    }

    /// Whether a step of `h` is longer than the smallest step by more than round-off.
    fn can_shorten(&self, h: f64) -> bool {
        h > self.hmin * (1.0 + 1e-9)
    }

    /// SAFETY (tol/est)^(1/order), or MAX_GROWTH for an estimate of 0.
    fn factor(&self, est: f64) -> f64 {
        if est > 0.0 { SAFETY * (self.tol / est).powf(1.0 / self.order) } else { MAX_GROWTH }
    }

    /// The step after an FMU discarded a step of `h`: a quarter, at least the smallest.
    fn after_discard(&self, h: f64) -> f64 {
        (h * 0.25).max(self.hmin)
    }

    /// The step after a step of `h` was rejected for its estimate: shortened by the factor, kept
    /// within 0.1 ... 0.9, at least the smallest step.
    fn after_rejection(&self, h: f64, est: f64) -> f64 {
        (h * self.factor(est).clamp(0.1, 0.9)).max(self.hmin)
    }

    /// The step to try after an accepted step of `h`: the factor within 0.2 ... MAX_GROWTH, the
    /// step within the smallest and the largest.
    fn next(&self, h: f64, est: f64) -> f64 {
        (h * self.factor(est).clamp(0.2, MAX_GROWTH)).clamp(self.hmin, self.hmax)
    }
}

/// Iteration statistics of `iterative`.
#[derive(Clone, Debug, Default)]
pub struct IterationStats {
    pub sweeps: usize,
    pub max: usize,
    pub not_converged: usize,
    pub worst_change: f64,
}

#[derive(Clone, Debug)]
pub struct Summary {
    pub algorithm: Algorithm,
    pub steps: usize,
    pub start: f64,
    pub end: f64,
    pub step: f64,
    pub wall: Duration,
    pub busy: Vec<(String, Duration)>,
    pub iterations: Option<IterationStats>,
    /// The largest coupling-error estimate of any step: for each connected Real output, the
    /// difference between the input its consumers were given over the step and what the source
    /// then produced (for an interpolated input a quarter of the extrapolation defect, the error
    /// of a line through a parabola), over the signal's range so far ([`Range::scale`]).
    pub coupling: CouplingStats,
    pub adaptive: Option<AdaptiveStats>,
}

impl Summary {
    pub fn real_time_factor(&self) -> f64 {
        (self.end - self.start) / self.wall.as_secs_f64()
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let busy: Duration = self.busy.iter().map(|(_, d)| *d).sum();
        write!(
            f,
            "simulated {} s ({} steps of {} s, {}) in {:.3} s wall ({:.3} x real time); time in FMUs: {}; master {:.3} s",
            self.end - self.start,
            self.steps,
            self.step,
            self.algorithm.name(),
            self.wall.as_secs_f64(),
            self.real_time_factor(),
            self.busy.iter().map(|(n, d)| format!("{n} {:.3} s", d.as_secs_f64())).collect::<Vec<_>>().join(", "),
            self.wall.saturating_sub(busy).as_secs_f64()
        )?;
        if let Some(a) = &self.adaptive {
            write!(
                f,
                "; adaptive (tolerance {:e}): {} steps accepted, {} rejected, step {:.3e} ... {:.3e} s",
                a.tolerance, a.accepted, a.rejected, a.min_step, a.max_step
            )?;
            if a.at_min_step_above_tolerance > 0 {
                write!(f, ", {} steps at the smallest step above the tolerance", a.at_min_step_above_tolerance)?;
            }
        }
        write!(
            f,
            "; largest coupling-error estimate {:.2e} ({} at t = {} s)",
            self.coupling.worst,
            if self.coupling.connection.is_empty() { "-" } else { &self.coupling.connection },
            self.coupling.time
        )?;
        if let Some(it) = &self.iterations {
            write!(
                f,
                "; iterations per step: mean {:.2}, max {} ({} steps not converged, largest final change {:.3e})",
                it.sweeps as f64 / self.steps.max(1) as f64,
                it.max,
                it.not_converged,
                it.worst_change
            )?;
        }
        Ok(())
    }
}

/// Connected variables of one base type: value references, their slots in the master's value
/// table, and the buffer the C calls read or write.
struct Typed<T> {
    vrs: Vec<u32>,
    slots: Vec<usize>,
    buf: Vec<T>,
}

impl<T> Default for Typed<T> {
    fn default() -> Self {
        Typed { vrs: Vec::new(), slots: Vec::new(), buf: Vec::new() }
    }
}

impl<T: Default + Clone> Typed<T> {
    fn push(&mut self, vr: u32, slot: usize) {
        self.vrs.push(vr);
        self.slots.push(slot);
        self.buf.push(T::default());
    }
}

/// The exchange plan of one FMU: which connected outputs it owns, which inputs it takes, by type.
/// The master's value table holds every exchanged value as f64 (an Integer is exact in it, a
/// Boolean is 0 or 1).
#[derive(Default)]
struct Port {
    out_real: Typed<f64>,
    out_int: Typed<i32>,
    out_bool: Typed<i32>,
    in_real: Typed<f64>,
    /// The slopes sent with `in_real` (fmi2SetRealInputDerivatives).
    in_slope: Vec<f64>,
    /// The slopes read for `out_real` (fmi2GetRealOutputDerivatives).
    out_slope: Vec<f64>,
    in_int: Typed<i32>,
    in_bool: Typed<i32>,
    /// `canInterpolateInputs` and `maxOutputDerivativeOrder` >= 1 of the FMU.
    interpolates: bool,
    differentiates: bool,
    rec_real: (Vec<u32>, Vec<usize>, Vec<f64>),
    rec_int: (Vec<u32>, Vec<usize>, Vec<i32>),
    rec_bool: (Vec<u32>, Vec<usize>, Vec<i32>),
}

/// A system being run.
pub struct Master {
    pub system: System,
    pub instances: Vec<Instance>,
    ports: Vec<Port>,
    /// The value of every connected output, by slot.
    pub values: Vec<f64>,
    /// Per slot: its name (`FMU.output`), its type, and whether an FMU stepped before its source in
    /// a Gauss-Seidel sweep consumes it (so it is extrapolated, not interpolated).
    slot_names: Vec<String>,
    slot_real: Vec<bool>,
    slot_stale: Vec<bool>,
    /// The declared `nominal` of the slot's output (or, failing that, of an input it feeds).
    slot_nominal: Vec<Option<f64>>,
    /// Communication steps taken (the check of a signal without a declared nominal starts after
    /// [`WARM_UP_STEPS`]: its range sets the scale).
    steps_taken: usize,
    /// The values at the start of the step being taken, their slopes there, and the values one
    /// communication point earlier with the step between (for the master's own slopes).
    start: Vec<f64>,
    slope: Vec<f64>,
    back: Option<(Vec<f64>, f64)>,
    /// The end-of-step value the consumers of each slot that had not stepped yet were given.
    used_end: Vec<f64>,
    /// Has the slot's source stepped in the current sweep?
    fresh: Vec<bool>,
    range: Vec<Range>,
    accel: Accelerator,
    orders: Vec<i32>,
    coupling: CouplingStats,
    /// The estimates of the last committed steps, newest last (for the message of a stop: a
    /// growing estimate is an unstable coupling, not a large step).
    recent: std::collections::VecDeque<f64>,
    /// CSV column names (without `time`).
    pub columns: Vec<String>,
    row: Vec<f64>,
    /// Recorded Real columns whose unit is not SI: (column, factor, offset) to SI.
    si_cols: Vec<(usize, f64, f64)>,
    opts: RunOptions,
    iterations: IterationStats,
    pub time: f64,
    /// fmi2SetupExperiment without a stop time (the periodic-state search runs an open number of beats).
    open_ended: bool,
    /// Set when the system was already initialised and run (the periodic-state search): [`Master::run`]
    /// then goes on from the current time, which its rows and summary count as the start.
    continued: Option<f64>,
    /// The time written in the next row (of a continued run: counted from its start).
    row_time: f64,
}

/// The advice of a coupling error: half the step at which the estimate `est` of a step `h` would
/// equal the bound (the estimate goes as h^2 with extrapolated inputs, as h with held ones; h/10
/// when the estimate is not a positive number), and the estimate's growth over the last four steps
/// (`recent`, the estimates of the steps before) when it is 8 or more: the loop is unstable.
fn coupling_advice(h: f64, est: f64, bound: f64, extrapolate: bool, recent: &std::collections::VecDeque<f64>) -> (f64, Option<f64>) {
    let order = if extrapolate { 2.0 } else { 1.0 };
    let suggest = if est.is_finite() && est > 0.0 { 0.5 * h * (bound / est).powf(1.0 / order) } else { h / 10.0 };
    let growth = (recent.len() >= 4).then(|| recent[recent.len() - 4]).filter(|&r| r > 0.0).map(|r| est / r).filter(|&g| g >= 8.0);
    (suggest, growth)
}

/// The `--progress` bar: the thousandths of the run done, moved forward only, with the time.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    shown: u64,
    t0: f64,
    span: f64,
    /// The start of a continued run's own time: the message shows the time from there.
    shift: f64,
}

impl Progress {
    fn new(bar: Option<indicatif::ProgressBar>, t0: f64, span: f64, shift: f64) -> Progress {
        Progress { bar, shown: 0, t0, span, shift }
    }

    /// The bar on the terminal (stderr).
    fn bar() -> indicatif::ProgressBar {
        let b = indicatif::ProgressBar::new(1000);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% t = {msg} s, eta {eta}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    }

    /// Shows the master's time `time` (`done`: the end of the run).
    fn show(&mut self, time: f64, done: bool) {
        if let Some(b) = &self.bar {
            let k = if done { 1000 } else { ((time - self.t0) / self.span * 1000.0) as u64 };
            if k > self.shown {
                self.shown = k;
                b.set_position(k);
                b.set_message(format!("{:.3}", time - self.shift));
            }
        }
    }
}

/// A CSV value: the shortest text that reads back to the number, in exponent notation outside
/// [1e-4, 1e15) (0, inf and NaN as they are).
struct CsvNumber(f64);

impl fmt::Display for CsvNumber {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (v, a) = (self.0, self.0.abs());
        if a == 0.0 || (1e-4..1e15).contains(&a) || !a.is_finite() { write!(f, "{v}") } else { write!(f, "{v:e}") }
    }
}

/// Sets the Integer and Boolean inputs of a port, each to `value(slot)` (held over the step).
fn set_discrete_inputs(p: &mut Port, inst: &mut Instance, value: impl Fn(usize) -> f64) -> Result<()> {
    if !p.in_int.vrs.is_empty() {
        for (b, &s) in p.in_int.buf.iter_mut().zip(&p.in_int.slots) {
            *b = value(s) as i32;
        }
        inst.set_integer(&p.in_int.vrs, &p.in_int.buf)?;
    }
    if !p.in_bool.vrs.is_empty() {
        for (b, &s) in p.in_bool.buf.iter_mut().zip(&p.in_bool.slots) {
            *b = (value(s) != 0.0) as i32;
        }
        inst.set_boolean(&p.in_bool.vrs, &p.in_bool.buf)?;
    }
    Ok(())
}

/// The fixed steps of `step` from `start` to `stop`: their number and the last one's length
/// (shorter when the span is not a whole number of steps; a whole number within round-off when a
/// relative 1e-9 from one).
fn steps_of(start: f64, stop: f64, step: f64) -> Result<(usize, f64)> {
    let span = stop - start;
    if !(step > 0.0) || !step.is_finite() {
        return Err(CosimError::Config(format!("--step must be a positive number, is {step}")));
    }
    if !(span > 0.0) || !span.is_finite() {
        return Err(CosimError::Config(format!("--stop ({stop}) must be after the start time ({start})")));
    }
    // relative tolerance: a span one rounding error longer than n steps is n steps
    let n = (span / step * (1.0 - 1e-9)).ceil().max(1.0) as usize;
    let last = stop - (start + (n - 1) as f64 * step);
    // within round-off of a whole number of steps: every step has the same size
    let last = if (last - step).abs() <= 1e-9 * step { step } else { last };
    Ok((n, last))
}

impl Master {
    /// Resolves the recorded variables and the exchange plan, and instantiates every FMU.
    pub fn new(system: System, opts: RunOptions) -> Result<Master> {
        if opts.algorithm == Algorithm::Iterative {
            if opts.sweep == Algorithm::Iterative {
                return Err(CosimError::Config("the sweep of --algorithm iterative is gauss-seidel or jacobi".into()));
            }
            for (i, f) in system.fmus.iter().enumerate() {
                if !f.md.can_get_and_set_fmu_state {
                    return Err(CosimError::Config(format!(
                        "--algorithm iterative needs fmi2GetFMUstate/fmi2SetFMUstate, but {} ({}) declares canGetAndSetFMUstate=\"false\"",
                        system.names[i], f.md.model_identifier
                    )));
                }
            }
            if !(opts.tolerance > 0.0) || opts.max_iterations < 2 {
                return Err(CosimError::Config("--tolerance must be > 0 and --max-iterations at least 2".into()));
            }
        }
        steps_of(opts.start, opts.stop, opts.step)?;
        let n = system.fmus.len();
        let mut ports: Vec<Port> = (0..n).map(|_| Port::default()).collect();
        // one slot per connected output (value references are unique per type only)
        let mut slots: Vec<(usize, u32, VarType)> = Vec::new();
        for c in &system.connections {
            let s = match slots.iter().position(|&x| x == (c.from, c.from_vr, c.ty)) {
                Some(s) => s,
                None => {
                    slots.push((c.from, c.from_vr, c.ty));
                    let p = &mut ports[c.from];
                    match c.ty {
                        VarType::Integer => p.out_int.push(c.from_vr, slots.len() - 1),
                        VarType::Boolean => p.out_bool.push(c.from_vr, slots.len() - 1),
                        _ => p.out_real.push(c.from_vr, slots.len() - 1),
                    }
                    slots.len() - 1
                }
            };
            let p = &mut ports[c.to];
            match c.ty {
                VarType::Integer => p.in_int.push(c.to_vr, s),
                VarType::Boolean => p.in_bool.push(c.to_vr, s),
                _ => p.in_real.push(c.to_vr, s),
            }
        }

        // Recorded variables.
        let mut refs: Vec<String> = Vec::new();
        match &opts.record {
            Some(list) => {
                for item in list {
                    refs.extend(item.split(',').map(str::trim).filter(|s| !s.is_empty()).map(str::to_string));
                }
            }
            None => {
                for (i, f) in system.fmus.iter().enumerate() {
                    for v in f.md.with_causality(Causality::Output) {
                        refs.push(format!("{}.{}", system.names[i], v.name));
                    }
                    for v in f.md.with_causality(Causality::Input) {
                        if system.connections.iter().any(|c| c.to == i && c.to_var == v.name) {
                            refs.push(format!("{}.{}", system.names[i], v.name));
                        }
                    }
                }
            }
        }
        let mut columns = Vec::new();
        let mut si_cols = Vec::new();
        for r in &refs {
            let (i, v) = system.lookup(r, "--record")?;
            if columns.contains(r) {
                continue;
            }
            let col = columns.len();
            let p = &mut ports[i];
            match v.ty {
                VarType::Real => {
                    p.rec_real.0.push(v.value_reference);
                    p.rec_real.1.push(col);
                    let (f, o) = system.fmus[i].md.to_si(v.unit.as_deref());
                    if (f, o) != (1.0, 0.0) {
                        si_cols.push((col, f, o));
                    }
                }
                VarType::Integer | VarType::Enumeration => {
                    p.rec_int.0.push(v.value_reference);
                    p.rec_int.1.push(col);
                }
                VarType::Boolean => {
                    p.rec_bool.0.push(v.value_reference);
                    p.rec_bool.1.push(col);
                }
                VarType::String => {
                    return Err(CosimError::Config(format!("--record: {r} is a String variable; only numbers can be recorded")));
                }
            }
            columns.push(r.clone());
        }
        for p in ports.iter_mut() {
            p.rec_real.2 = vec![0.0; p.rec_real.0.len()];
            p.rec_int.2 = vec![0; p.rec_int.0.len()];
            p.rec_bool.2 = vec![0; p.rec_bool.0.len()];
        }

        let mut instances = Vec::new();
        for (i, f) in system.fmus.iter().enumerate() {
            instances.push(Instance::new(f.clone(), &system.names[i], opts.logging_on)?);
        }
        let nslots = slots.len();
        for (p, f) in ports.iter_mut().zip(&system.fmus) {
            p.interpolates = f.md.can_interpolate_inputs;
            p.differentiates = f.md.max_output_derivative_order >= 1;
            p.in_slope = vec![0.0; p.in_real.vrs.len()];
            p.out_slope = vec![0.0; p.out_real.vrs.len()];
        }
        if let Some(tol) = opts.adaptive {
            if !(tol > 0.0) || !tol.is_finite() {
                return Err(CosimError::Config(format!("--adaptive: the tolerance must be a positive number, is {tol}")));
            }
            if !(opts.min_step > 0.0) || opts.min_step > opts.step {
                return Err(CosimError::Config(format!(
                    "--min-step must be > 0 and at most --step ({} s), is {}",
                    opts.step, opts.min_step
                )));
            }
            for (i, f) in system.fmus.iter().enumerate() {
                if !f.md.can_get_and_set_fmu_state {
                    return Err(CosimError::Config(format!(
                        "--adaptive rejects steps by restoring saved FMU states, but {} ({}) declares canGetAndSetFMUstate=\"false\"",
                        system.names[i], f.md.model_identifier
                    )));
                }
            }
        }
        if !(opts.max_coupling_error > 0.0) {
            return Err(CosimError::Config(format!("--max-coupling-error must be > 0 (inf: no check), is {}", opts.max_coupling_error)));
        }
        // slot names, and which slots a Gauss-Seidel sweep extrapolates (consumer before source)
        let pos = |k: usize| system.order.iter().position(|&o| o == k).unwrap_or(usize::MAX);
        let mut slot_names = Vec::with_capacity(nslots);
        let mut slot_stale = vec![false; nslots];
        for (s, &(from, vr, ty)) in slots.iter().enumerate() {
            let c = system.connections.iter().find(|c| (c.from, c.from_vr, c.ty) == (from, vr, ty));
            slot_names.push(c.map(|c| format!("{}.{}", system.names[c.from], c.from_var)).unwrap_or_default());
            slot_stale[s] = system.connections.iter().any(|c| (c.from, c.from_vr, c.ty) == (from, vr, ty) && pos(c.to) <= pos(from));
        }
        let nominal_of = |i: usize, vr: u32| {
            system.fmus[i].md.variables.iter().find(|v| v.ty == VarType::Real && v.value_reference == vr).and_then(|v| v.nominal)
        };
        let slot_nominal = slots
            .iter()
            .map(|&(from, vr, ty)| {
                nominal_of(from, vr).or_else(|| {
                    system
                        .connections
                        .iter()
                        .filter(|c| (c.from, c.from_vr, c.ty) == (from, vr, ty))
                        .find_map(|c| nominal_of(c.to, c.to_vr))
                })
            })
            .collect();
        let slot_real = slots.iter().map(|&(_, _, ty)| !matches!(ty, VarType::Integer | VarType::Boolean)).collect();
        Ok(Master {
            row: vec![0.0; columns.len()],
            si_cols,
            system,
            instances,
            ports,
            values: vec![0.0; nslots],
            slot_names,
            slot_real,
            slot_stale,
            slot_nominal,
            steps_taken: 0,
            start: vec![0.0; nslots],
            slope: vec![0.0; nslots],
            back: None,
            used_end: vec![0.0; nslots],
            fresh: vec![false; nslots],
            range: vec![Range::new(0.0); nslots],
            accel: Accelerator::new(opts.acceleration, IQN_REUSE),
            orders: Vec::new(),
            coupling: CouplingStats::default(),
            recent: std::collections::VecDeque::with_capacity(8),
            columns,
            time: opts.start,
            opts,
            iterations: IterationStats::default(),
            open_ended: false,
            continued: None,
            row_time: 0.0,
        })
    }

    /// Sets every input of FMU `k` for the step of `h` from the slot table: an input whose source
    /// has stepped in this sweep (`fresh`) goes to the source's new value at the step end; one whose
    /// source has not gets `iterate` (the iterative algorithm's guess of the end value) or the
    /// prediction (the value at the step start plus slope times `h`, or the held value). With
    /// `extrapolate` an FMU that interpolates inputs gets the value at the step start and the slope
    /// to that end value (fmi2SetRealInputDerivatives); one that does not gets the mean of the two
    /// (the value of the line at mid-step: the same integral over the step). Without
    /// `extrapolate` every input gets the end value, held (the zero-order hold).
    fn set_inputs_for_step(&mut self, k: usize, h: f64, iterate: Option<&[f64]>) -> Result<()> {
        let zoh = !self.opts.extrapolate;
        let p = &mut self.ports[k];
        let inst = &mut self.instances[k];
        let interp = p.interpolates && !zoh;
        for ((b, sl), &s) in p.in_real.buf.iter_mut().zip(p.in_slope.iter_mut()).zip(&p.in_real.slots) {
            let end = if self.fresh[s] {
                self.values[s]
            } else {
                let e = match iterate {
                    Some(x) => x[s],
                    None if zoh => self.start[s],
                    None => self.start[s] + self.slope[s] * h,
                };
                self.used_end[s] = e;
                e
            };
            if zoh {
                *b = end;
            } else if interp {
                *b = self.start[s];
                *sl = (end - self.start[s]) / h;
            } else {
                *b = 0.5 * (self.start[s] + end);
            }
        }
        inst.set_real(&p.in_real.vrs, &p.in_real.buf)?;
        if interp {
            inst.set_real_input_slopes(&p.in_real.vrs, &p.in_slope, &mut self.orders)?;
        }
        let (fresh, values, start) = (&self.fresh, &self.values, &self.start);
        set_discrete_inputs(p, inst, |s| if fresh[s] { values[s] } else { iterate.map_or(start[s], |x| x[s]) })
    }

    /// The `--input` tables of FMU `k` for the step from `t` by `h`, by the rule of the connected
    /// inputs: an FMU that interpolates inputs gets the value at `t` and the slope to the value at
    /// t + h; one that does not gets the mean of the two (extrapolation on) or the value at `t`
    /// (zero-order hold).
    fn set_signals(&mut self, k: usize, t: f64, h: f64) -> Result<()> {
        if !self.system.signals.iter().any(|g| g.fmu == k) {
            return Ok(());
        }
        let zoh = !self.opts.extrapolate;
        let interp = self.ports[k].interpolates && !zoh;
        let (mut vrs, mut vals, mut slopes) = (Vec::new(), Vec::new(), Vec::new());
        for g in self.system.signals.iter().filter(|g| g.fmu == k) {
            let (a, b) = (g.at(t), g.at(t + h));
            vrs.push(g.vr);
            vals.push(if zoh || interp { a } else { 0.5 * (a + b) });
            slopes.push((b - a) / h);
        }
        let inst = &mut self.instances[k];
        inst.set_real(&vrs, &vals)?;
        if interp {
            inst.set_real_input_slopes(&vrs, &slopes, &mut self.orders)?;
        }
        Ok(())
    }

    /// Sets every input of FMU `k` to the slot values `src`, held (initialisation).
    fn set_inputs(&mut self, k: usize, src: &[f64]) -> Result<()> {
        let p = &mut self.ports[k];
        let inst = &mut self.instances[k];
        for (b, &s) in p.in_real.buf.iter_mut().zip(&p.in_real.slots) {
            *b = src[s];
        }
        inst.set_real(&p.in_real.vrs, &p.in_real.buf)?;
        set_discrete_inputs(p, inst, |s| src[s])
    }

    /// The slopes of the connected Real outputs at the current time: the FMU's own
    /// (fmi2GetRealOutputDerivatives) where it gives them, else the backward difference over the
    /// last communication points (`h`: the step just taken; 0 at the start).
    fn update_slopes(&mut self, h: f64) -> Result<()> {
        for k in 0..self.instances.len() {
            let p = &mut self.ports[k];
            if p.differentiates {
                self.instances[k].get_real_output_slopes(&p.out_real.vrs, &mut p.out_slope, &mut self.orders)?;
                for (&d, &s) in p.out_slope.iter().zip(&p.out_real.slots) {
                    self.slope[s] = d;
                }
            } else {
                for &s in &p.out_real.slots {
                    self.slope[s] = if h > 0.0 {
                        let back = self.back.as_ref().map(|(b, hb)| (b[s], *hb));
                        backward_slope(self.values[s], Some((self.start[s], h)), back)
                    } else {
                        0.0
                    };
                }
            }
        }
        Ok(())
    }

    fn get_outputs(&mut self, k: usize) -> Result<()> {
        let p = &mut self.ports[k];
        let inst = &mut self.instances[k];
        inst.get_real(&p.out_real.vrs, &mut p.out_real.buf)?;
        for (&v, &s) in p.out_real.buf.iter().zip(&p.out_real.slots) {
            self.values[s] = v;
        }
        if !p.out_int.vrs.is_empty() {
            inst.get_integer(&p.out_int.vrs, &mut p.out_int.buf)?;
            for (&v, &s) in p.out_int.buf.iter().zip(&p.out_int.slots) {
                self.values[s] = v as f64;
            }
        }
        if !p.out_bool.vrs.is_empty() {
            inst.get_boolean(&p.out_bool.vrs, &mut p.out_bool.buf)?;
            for (&v, &s) in p.out_bool.buf.iter().zip(&p.out_bool.slots) {
                self.values[s] = if v != 0 { 1.0 } else { 0.0 };
            }
        }
        Ok(())
    }

    /// The slot of a connection's source output.
    fn slot_of(&self, c: &super::system::Connection) -> Option<usize> {
        let p = &self.ports[c.from];
        let t = match c.ty {
            VarType::Integer => &p.out_int.vrs,
            VarType::Boolean => &p.out_bool.vrs,
            _ => &p.out_real.vrs,
        };
        let j = t.iter().position(|&v| v == c.from_vr)?;
        Some(match c.ty {
            VarType::Integer => p.out_int.slots[j],
            VarType::Boolean => p.out_bool.slots[j],
            _ => p.out_real.slots[j],
        })
    }

    /// Applies the system's settings (`--set`, the .ssd's values) to every FMU, or to FMU `only`.
    fn apply_settings(&mut self, only: Option<usize>) -> Result<()> {
        for s in self.system.settings.clone() {
            if only.is_some_and(|k| k != s.fmu) {
                continue;
            }
            let inst = &mut self.instances[s.fmu];
            match s.value {
                SetValue::Real(x) => inst.set_real(&[s.vr], &[x]),
                SetValue::Integer(x) => inst.set_integer(&[s.vr], &[x]),
                SetValue::Boolean(x) => inst.set_boolean(&[s.vr], &[x as i32]),
            }
            .map_err(|e| match e {
                CosimError::Call { message, .. } => {
                    CosimError::Config(format!("--set {}.{}: the FMU refused the value: {message}", self.system.names[s.fmu], s.var))
                }
                e => e,
            })?;
        }
        Ok(())
    }

    /// Instantiated -> setupExperiment -> start values and parameters -> initialisation mode, where
    /// the connected start values are propagated in the stepping order (each FMU's inputs from the
    /// outputs of the FMUs initialised before it, read in initialisation mode), then once more for
    /// the inputs whose source came later in the order -> exit -> the initial
    /// exchange (every connected input set from its source's output).
    pub fn initialize(&mut self) -> Result<()> {
        let (start, stop) = (self.opts.start, (!self.open_ended).then_some(self.opts.stop));
        for inst in self.instances.iter_mut() {
            inst.setup_experiment(start, stop)?;
        }
        self.apply_settings(None)?;
        // the `--input` tables at the start time
        for g in &self.system.signals {
            self.instances[g.fmu].set_real(&[g.vr], &[g.at(start)])?;
        }
        for inst in self.instances.iter_mut() {
            inst.enter_initialization_mode()?;
        }
        let order = self.system.order.clone();
        let mut done: Vec<usize> = Vec::new();
        // two passes: the first in the stepping order (each FMU gets the outputs of those before
        // it); the second gives each FMU stepped before one of its sources that source's
        // initialisation-mode output (the inputs it had only start values for), so that e.g. with
        // `--order artery,circulation` the segment is equilibrated at x3(0), not at its own start
        // value (p_u = 95 mmHg against x3 = 79 mmHg rang at Q_u 423/-236 ml/s in beat 0:
        // docs/stability.md section 7). Inputs already set in the first pass are not set again.
        let mut earlier: Vec<Vec<usize>> = vec![Vec::new(); self.instances.len()];
        for pass in 0..2 {
            for &k in &order {
                let wanted = |c: &super::system::Connection| {
                    c.to == k && if pass == 0 { done.contains(&c.from) } else { !earlier[k].contains(&c.from) }
                };
                if pass == 1 && !self.system.connections.iter().any(wanted) {
                    continue;
                }
                // inputs whose source is already initialised, by type
                let (mut real, mut int, mut boolean) = ((Vec::new(), Vec::new()), (Vec::new(), Vec::new()), (Vec::new(), Vec::new()));
                for c in self.system.connections.iter().filter(|c| wanted(c)) {
                    if let Some(s) = self.slot_of(c) {
                        let x = self.values[s];
                        match c.ty {
                            VarType::Integer => (int.0.push(c.to_vr), int.1.push(x as i32)),
                            VarType::Boolean => (boolean.0.push(c.to_vr), boolean.1.push((x != 0.0) as i32)),
                            _ => (real.0.push(c.to_vr), real.1.push(x)),
                        };
                    }
                }
                let inst = &mut self.instances[k];
                inst.set_real(&real.0, &real.1)?;
                inst.set_integer(&int.0, &int.1)?;
                inst.set_boolean(&boolean.0, &boolean.1)?;
                self.get_outputs(k)?;
                if pass == 0 {
                    earlier[k] = done.clone();
                    done.push(k);
                }
            }
        }
        for &k in &order {
            self.instances[k].exit_initialization_mode()?;
        }
        // the initial exchange: every connected input gets its source's value after initialisation
        // (the FMUs initialised first in the order had only start values), so that the t = 0 row
        // shows what each FMU holds; the first step sets the same values again
        self.read_and_hand_over()?;
        for (r, &v) in self.range.iter_mut().zip(&self.values) {
            *r = Range::new(v);
        }
        self.start.copy_from_slice(&self.values);
        self.back = None;
        self.update_slopes(0.0)?;
        self.time = start;
        Ok(())
    }

    /// Runs without a stop time given to the FMUs (fmi2SetupExperiment with stopTimeDefined false):
    /// for a search that runs an open number of beats. Call before [`Master::initialize`].
    pub fn set_open_ended(&mut self) {
        self.open_ended = true;
    }

    /// Marks the system as initialised and run up to now: [`Master::run`] goes on from the current
    /// time (its rows and summary count it as the start time) instead of initialising.
    pub fn continue_from_here(&mut self) {
        self.continued = Some(self.time - self.opts.start);
        for inst in self.instances.iter_mut() {
            inst.busy = Duration::ZERO;
        }
        // the summary is of the run from here
        self.coupling = CouplingStats::default();
        self.iterations = IterationStats::default();
        self.recent.clear();
    }

    /// Restarts FMU `k` at the current time while the others go on: a fresh instance
    /// (fmi2Instantiate), fmi2SetupExperiment from now, the system's settings of it and then the
    /// Real values `values` (value reference, value), initialisation with its inputs held at the
    /// current exchanged values, and its outputs and slopes read again (the periodic-state search
    /// restarts the FMU of the restartable states from a new state so: [`super::periodic`]).
    pub fn restart(&mut self, k: usize, values: &[(u32, f64)]) -> Result<()> {
        let t = self.time;
        let fresh = Instance::new(self.system.fmus[k].clone(), &self.system.names[k], self.opts.logging_on)?;
        let old = std::mem::replace(&mut self.instances[k], fresh);
        self.instances[k].busy = old.busy;
        drop(old);
        let stop = (!self.open_ended).then_some(self.opts.stop);
        self.instances[k].setup_experiment(t, stop)?;
        self.apply_settings(Some(k))?;
        for &(vr, v) in values {
            self.instances[k].set_real(&[vr], &[v])?;
        }
        self.instances[k].enter_initialization_mode()?;
        let values = std::mem::take(&mut self.values);
        let r = self.set_inputs(k, &values);
        self.values = values;
        r?;
        self.instances[k].exit_initialization_mode()?;
        self.get_outputs(k)?;
        // the exchange of the restarted FMU's new outputs with the others
        let values = std::mem::take(&mut self.values);
        let r = (0..self.instances.len()).filter(|&j| j != k).try_for_each(|j| self.set_inputs(j, &values));
        self.values = values;
        r?;
        self.start.copy_from_slice(&self.values);
        self.back = None;
        self.update_slopes(0.0)
    }

    /// Every FMU's outputs read, then every connected input set to its source's value.
    fn read_and_hand_over(&mut self) -> Result<()> {
        for k in 0..self.instances.len() {
            self.get_outputs(k)?;
        }
        let values = std::mem::take(&mut self.values);
        let r = (0..self.instances.len()).try_for_each(|k| self.set_inputs(k, &values));
        self.values = values;
        r
    }

    /// Reads every FMU's outputs again and hands them to the inputs (held), with the slopes at the
    /// current time: after an FMU's state was replaced between steps (fmi2SetFMUstate).
    pub fn refresh(&mut self) -> Result<()> {
        self.read_and_hand_over()?;
        self.start.copy_from_slice(&self.values);
        self.back = None;
        self.update_slopes(0.0)
    }

    /// One sweep over the FMUs from `t` by `h`: Gauss-Seidel (each FMU with the newest values of
    /// those stepped before it) or Jacobi (every FMU with the values at `t`); see
    /// [`Master::set_inputs_for_step`] for what each input gets.
    fn sweep(&mut self, kind: Algorithm, t: f64, h: f64, iterate: Option<&[f64]>) -> Result<()> {
        let order = std::mem::take(&mut self.system.order);
        self.fresh.iter_mut().for_each(|f| *f = false);
        let r = (|| {
            if kind == Algorithm::Jacobi {
                for &k in &order {
                    let t0 = Instant::now();
                    let r = self.set_inputs_for_step(k, h, iterate).and_then(|_| self.set_signals(k, t, h));
                    self.instances[k].busy += t0.elapsed();
                    r?;
                }
                for &k in &order {
                    let t0 = Instant::now();
                    self.instances[k].do_step(t, h)?;
                    self.instances[k].busy += t0.elapsed();
                }
                for &k in &order {
                    let t0 = Instant::now();
                    self.get_outputs(k)?;
                    self.instances[k].busy += t0.elapsed();
                }
            } else {
                for &k in &order {
                    let t0 = Instant::now();
                    self.set_inputs_for_step(k, h, iterate)?;
                    self.set_signals(k, t, h)?;
                    self.instances[k].do_step(t, h)?;
                    self.get_outputs(k)?;
                    self.instances[k].busy += t0.elapsed();
                    for &s in &self.ports[k].out_real.slots {
                        self.fresh[s] = true;
                    }
                    for &s in self.ports[k].out_int.slots.iter().chain(&self.ports[k].out_bool.slots) {
                        self.fresh[s] = true;
                    }
                }
            }
            Ok(())
        })();
        self.system.order = order;
        r
    }

    /// The slots a sweep of `kind` gives a guess of (the consumer steps before the source):
    /// every slot for Jacobi.
    fn guessed(&self, kind: Algorithm, s: usize) -> bool {
        kind == Algorithm::Jacobi || self.slot_stale[s]
    }

    /// The iterative algorithm: sweeps from saved FMU states until the end-of-step values the
    /// sweep was given and those it produced agree within `tolerance` (relative to each signal's
    /// range), the next guess chosen by the accelerator. Returns the final residual.
    fn iterate(&mut self, t: f64, h: f64) -> Result<f64> {
        for inst in self.instances.iter_mut() {
            inst.save_state()?;
        }
        let kind = self.opts.sweep;
        let n = self.values.len();
        let idx: Vec<usize> = (0..n).filter(|&s| self.slot_real[s] && self.guessed(kind, s)).collect();
        let scale: Vec<f64> =
            idx.iter().map(|&s| self.range[s].scale_with(self.slot_nominal[s])).map(|c| if c > 0.0 { c } else { 1.0 }).collect();
        // the first guess: the prediction (extrapolated, or held)
        let mut guess: Vec<f64> = (0..n)
            .map(|s| if self.opts.extrapolate && self.slot_real[s] { self.start[s] + self.slope[s] * h } else { self.start[s] })
            .collect();
        self.accel.new_step();
        let mut sweeps = 0;
        let residual = loop {
            if sweeps > 0 {
                for inst in self.instances.iter_mut() {
                    inst.restore_state()?;
                }
            }
            self.sweep(kind, t, h, Some(&guess))?;
            sweeps += 1;
            let mut res = 0.0f64;
            for (&s, &c) in idx.iter().zip(&scale) {
                res = res.max((self.values[s] - guess[s]).abs() / c);
            }
            if res <= self.opts.tolerance || sweeps >= self.opts.max_iterations || !res.is_finite() {
                break res;
            }
            let x = DVector::from_iterator(idx.len(), idx.iter().zip(&scale).map(|(&s, &c)| guess[s] / c));
            let hx = DVector::from_iterator(idx.len(), idx.iter().zip(&scale).map(|(&s, &c)| self.values[s] / c));
            let next = self.accel.next(&x, &hx);
            for ((&s, &c), v) in idx.iter().zip(&scale).zip(next.iter()) {
                guess[s] = v * c;
            }
            // discrete slots: the plain fixed point
            for ((g, &v), &real) in guess.iter_mut().zip(&self.values).zip(&self.slot_real) {
                if !real {
                    *g = v;
                }
            }
        };
        let it = &mut self.iterations;
        it.sweeps += sweeps;
        it.max = it.max.max(sweeps);
        if !(residual <= self.opts.tolerance) {
            if it.not_converged == 0 {
                log::warn!(target: "cosim", "iterative: the step from t = {t} s did not converge in {sweeps} sweeps (residual {residual:.3e} of the signals' range > {:.1e}); going on", self.opts.tolerance);
            }
            it.not_converged += 1;
        }
        it.worst_change = it.worst_change.max(if residual.is_finite() { residual } else { f64::INFINITY });
        Ok(residual)
    }

    /// One communication step from the current time by `h`, without moving the master's clock:
    /// the sweep(s), then the slopes at the new point and the step's coupling-error estimate,
    /// returned as (estimate, slot). [`Master::advance`] commits the step.
    pub fn try_step(&mut self, h: f64) -> Result<(f64, usize)> {
        let t = self.time;
        self.start.copy_from_slice(&self.values);
        let old_slope = self.slope.clone();
        let (kind, residual) = match self.opts.algorithm {
            Algorithm::GaussSeidel => (Some(Algorithm::GaussSeidel), 0.0),
            Algorithm::Jacobi => (Some(Algorithm::Jacobi), 0.0),
            Algorithm::Iterative => (None, self.iterate(t, h)?),
        };
        if let Some(k) = kind {
            self.sweep(k, t, h, None)?;
        }
        for (r, &v) in self.range.iter_mut().zip(&self.values) {
            r.add(v);
        }
        // the estimate, by slot: a guessed (extrapolated or held) end value against what came; an
        // interpolated one (or the converged iterate) by a quarter of the extrapolation defect
        let zoh = !self.opts.extrapolate;
        let (mut est, mut worst) = (0.0f64, usize::MAX);
        for (s, &old) in old_slope.iter().enumerate() {
            if !self.slot_real[s] {
                continue;
            }
            let v = self.values[s];
            let defect = if zoh {
                (v - self.start[s]).abs()
            } else if kind.is_some_and(|k| self.guessed(k, s)) {
                (v - self.used_end[s]).abs()
            } else {
                0.25 * (v - (self.start[s] + old * h)).abs()
            };
            // a signal without a declared nominal gets its scale from its range: not in the first steps
            if self.slot_nominal[s].is_none() && self.steps_taken < WARM_UP_STEPS {
                continue;
            }
            let c = self.range[s].scale_with(self.slot_nominal[s]);
            let e = if c > 0.0 { defect / c } else { 0.0 };
            let e = if e.is_nan() { f64::INFINITY } else { e };
            if e > est || worst == usize::MAX {
                est = est.max(e);
                worst = s;
            }
        }
        let est = est.max(if residual.is_finite() { residual } else { f64::INFINITY });
        self.update_slopes(h)?;
        Ok((est, worst))
    }

    /// Commits a step taken by [`Master::try_step`]: the values at its start become the history
    /// of the master's own slopes, and the clock moves to `t_end`.
    fn commit(&mut self, h: f64, t_end: f64, est: f64, worst: usize) {
        match &mut self.back {
            Some((b, hb)) => {
                b.copy_from_slice(&self.start);
                *hb = h;
            }
            None => self.back = Some((self.start.clone(), h)),
        }
        self.steps_taken += 1;
        if self.recent.len() == 8 {
            self.recent.pop_front();
        }
        self.recent.push_back(est);
        if est > self.coupling.worst || self.coupling.connection.is_empty() && worst != usize::MAX {
            self.coupling.worst = self.coupling.worst.max(est);
            // (a continued run counts from its own start: the time of the row the step starts at)
            self.coupling.time = if self.continued.is_some() { self.row_time } else { self.time };
            self.coupling.connection = self.slot_names.get(worst).cloned().unwrap_or_default();
        }
        self.time = t_end;
    }

    /// The error of a step whose estimate passed `--max-coupling-error`.
    fn coupling_error(&self, h: f64, est: f64, worst: usize) -> CosimError {
        let name = self.slot_names.get(worst).cloned().unwrap_or_default();
        let consumers: Vec<String> = self
            .system
            .connections
            .iter()
            .filter(|c| format!("{}.{}", self.system.names[c.from], c.from_var) == name)
            .map(|c| format!("{}.{}", self.system.names[c.to], c.to_var))
            .collect();
        let bound = self.opts.max_coupling_error;
        let (suggest, growth) = coupling_advice(h, est, bound, self.opts.extrapolate, &self.recent);
        let advice = if let Some(g) = growth {
            format!(
                "It grew x{g:.0} over the last four steps: the coupled loop is unstable with this algorithm (a smaller step may not help); `--algorithm iterative` solves each step's coupling, or try a step of about {suggest:.1e} s"
            )
        } else {
            format!("A step of about {suggest:.1e} s (`--step`), `--algorithm iterative` or `--adaptive TOL` would do")
        };
        CosimError::Coupling(format!(
            "the coupling error estimate of the connection {name} -> {} in the step from t = {} s by {h} s is {est:.3e} of the signal's range, above --max-coupling-error {bound:e}: the inputs its consumers were given over the step differ from what {name} then produced. {advice}; `--max-coupling-error inf` turns this check off. The results up to t = {} s are written.",
            consumers.join(", "),
            self.time,
            self.time
        ))
    }

    /// One communication step from the current time by `h` (fixed-step runs): stops with
    /// [`CosimError::Coupling`] when the estimate passes `max_coupling_error`.
    pub fn step(&mut self, h: f64) -> Result<()> {
        let (est, worst) = self.try_step(h)?;
        if est > self.opts.max_coupling_error {
            return Err(self.coupling_error(h, est, worst));
        }
        let t_end = self.time + h;
        self.commit(h, t_end, est, worst);
        Ok(())
    }

    /// Saves every FMU's state and the master's exchange tables (adaptive steps; one save point at
    /// a time: the FMUs keep one saved state each).
    pub fn save(&mut self) -> Result<Saved> {
        for inst in self.instances.iter_mut() {
            inst.save_state()?;
        }
        Ok(Saved { values: self.values.clone(), slope: self.slope.clone(), range: self.range.clone(), time: self.time })
    }

    /// As [`Master::save`], for every FMU but those in `skip`, with the time (the periodic-state
    /// search: the FMUs it restarts are re-instantiated, so their saved states would be gone).
    pub fn save_except(&mut self, skip: &[usize]) -> Result<Saved> {
        for (k, inst) in self.instances.iter_mut().enumerate() {
            if !skip.contains(&k) {
                inst.save_state()?;
            }
        }
        Ok(Saved { values: self.values.clone(), slope: self.slope.clone(), range: self.range.clone(), time: self.time })
    }

    /// Restores what [`Master::save_except`] saved (the FMUs in `skip` are left as they are) and
    /// the time.
    pub fn restore_except(&mut self, s: &Saved, skip: &[usize]) -> Result<()> {
        for (k, inst) in self.instances.iter_mut().enumerate() {
            if !skip.contains(&k) {
                inst.restore_state()?;
                inst.time = s.time;
            }
        }
        self.values.copy_from_slice(&s.values);
        self.slope.copy_from_slice(&s.slope);
        self.range.clone_from(&s.range);
        self.time = s.time;
        Ok(())
    }

    /// Restores what [`Master::save`] saved: the FMUs bit for bit, and the master's tables.
    pub fn restore(&mut self, s: &Saved) -> Result<()> {
        for inst in self.instances.iter_mut() {
            inst.restore_state()?;
        }
        self.values.copy_from_slice(&s.values);
        self.slope.copy_from_slice(&s.slope);
        self.range.clone_from(&s.range);
        Ok(())
    }

    /// A step of an adaptive run from the current time, at most `h` and at most to `stop`:
    /// retried shorter (FMU states restored) while the estimate is above the tolerance and the
    /// step above `min_step`. Returns the step taken and the next step to try.
    fn adaptive_step(&mut self, h: f64, stop: f64, stats: &mut AdaptiveStats) -> Result<(f64, f64)> {
        let ctl = StepControl::of(&self.opts, stats.tolerance);
        let mut h = h.clamp(ctl.hmin, ctl.hmax);
        loop {
            let Trial { step: h_try, last, shortenable } = ctl.trial(h, stop - self.time);
            let saved = self.save()?;
            let (est, worst) = match self.try_step(h_try) {
                Ok(r) => r,
                // an FMU that could not complete the step (fmi2Discard): undo, and try a quarter
                Err(CosimError::Call { status, message, instance, .. }) if status == "fmi2Discard" && shortenable => {
                    self.restore(&saved)?;
                    stats.rejected += 1;
                    log::warn!(target: "cosim", "{instance} discarded the step from t = {} s by {h_try} s ({message}); retried shorter", self.time);
                    h = ctl.after_discard(h_try);
                    continue;
                }
                Err(e) => return Err(e),
            };
            if est > ctl.tol && shortenable {
                self.restore(&saved)?;
                stats.rejected += 1;
                h = ctl.after_rejection(h_try, est);
                continue;
            }
            if est > ctl.tol {
                if est > self.opts.max_coupling_error {
                    return Err(self.coupling_error(h_try, est, worst));
                }
                stats.at_min_step_above_tolerance += 1;
            }
            let t_end = if last { stop } else { self.time + h_try };
            self.commit(h_try, t_end, est, worst);
            stats.accept(h_try);
            return Ok((h_try, ctl.next(h_try, est)));
        }
    }

    /// Runs from the current time to `stop` without writing anything: fixed steps of `step` (the
    /// last one shorter when `stop` is not a whole number of steps away) or, with `adaptive`,
    /// adaptive steps; `each` is called after every step. Returns the steps taken. (The beats of
    /// the periodic-state search: [`super::periodic`].)
    pub fn advance_to(&mut self, stop: f64, mut each: impl FnMut(&mut Master) -> Result<()>) -> Result<usize> {
        let t0 = self.time;
        let mut steps = 0usize;
        if let Some(tolerance) = self.opts.adaptive {
            let mut stats = AdaptiveStats { tolerance, ..AdaptiveStats::default() };
            let mut h = StepControl::of(&self.opts, tolerance).first();
            while self.time < stop {
                let (_, next) = self.adaptive_step(h, stop, &mut stats)?;
                h = next;
                steps += 1;
                each(self)?;
            }
        } else {
            let h = self.opts.step;
            let (n, last) = steps_of(t0, stop, h)?;
            for i in 0..n {
                self.step(if i + 1 == n { last } else { h })?;
                self.time = if i + 1 == n { stop } else { t0 + (i + 1) as f64 * h };
                steps += 1;
                each(self)?;
            }
        }
        Ok(steps)
    }

    /// The recorded variables (in [`Master::columns`] order, SI) at the current communication point.
    pub fn sample(&mut self) -> Result<&[f64]> {
        self.read_row()?;
        Ok(&self.row)
    }

    /// The options of the run.
    pub fn options(&self) -> &RunOptions {
        &self.opts
    }

    fn read_row(&mut self) -> Result<()> {
        for k in 0..self.instances.len() {
            let p = &mut self.ports[k];
            let inst = &mut self.instances[k];
            inst.get_real(&p.rec_real.0, &mut p.rec_real.2)?;
            for (&v, &c) in p.rec_real.2.iter().zip(&p.rec_real.1) {
                self.row[c] = v;
            }
            inst.get_integer(&p.rec_int.0, &mut p.rec_int.2)?;
            for (&v, &c) in p.rec_int.2.iter().zip(&p.rec_int.1) {
                self.row[c] = v as f64;
            }
            inst.get_boolean(&p.rec_bool.0, &mut p.rec_bool.2)?;
            for (&v, &c) in p.rec_bool.2.iter().zip(&p.rec_bool.1) {
                self.row[c] = if v != 0 { 1.0 } else { 0.0 };
            }
        }
        for &(c, f, o) in &self.si_cols {
            self.row[c] = f * self.row[c] + o;
        }
        Ok(())
    }

    fn write_row(&self, out: &mut dyn Write) -> std::io::Result<()> {
        write!(out, "{}", self.row_time)?;
        for &v in &self.row {
            write!(out, ",{}", CsvNumber(v))?;
        }
        writeln!(out)
    }

    /// Initialises, runs to the stop time and writes the CSV to `out` as it goes (rows are
    /// flushed when the run ends, successfully or not).
    pub fn run(&mut self, out: &mut dyn Write, out_name: &str) -> Result<Summary> {
        let t_wall = Instant::now();
        let io = |e: std::io::Error| CosimError::Io { path: out_name.into(), message: format!("cannot write the results: {e}") };
        let mut adaptive = self.opts.adaptive.map(|tolerance| AdaptiveStats { tolerance, ..AdaptiveStats::default() });
        let result = (|| {
            let (n, last_h) = steps_of(self.opts.start, self.opts.stop, self.opts.step)?;
            write!(out, "time").map_err(io)?;
            for c in &self.columns {
                write!(out, ",{c}").map_err(io)?;
            }
            writeln!(out).map_err(io)?;
            if self.continued.is_none() {
                self.initialize()?;
            }
            let shift = self.continued.unwrap_or(0.0);
            self.row_time = self.opts.start;
            self.read_row()?;
            self.write_row(out).map_err(io)?;
            let t0 = self.opts.start + shift;
            let mut progress = Progress::new(self.opts.progress.then(Progress::bar), t0, self.opts.stop - self.opts.start, shift);
            let mut steps = 0usize;
            if let Some(stats) = adaptive.as_mut() {
                let mut h = StepControl::of(&self.opts, stats.tolerance).first();
                while self.time < self.opts.stop + shift {
                    let (_, next) = self.adaptive_step(h, self.opts.stop + shift, stats)?;
                    h = next;
                    steps += 1;
                    self.row_time = if self.time >= self.opts.stop + shift { self.opts.stop } else { self.time - shift };
                    self.read_row()?;
                    self.write_row(out).map_err(io)?;
                    progress.show(self.time, false);
                }
            } else {
                for i in 0..n {
                    let h = if i + 1 == n { last_h } else { self.opts.step };
                    self.step(h)?;
                    self.time = if i + 1 == n { self.opts.stop + shift } else { t0 + (i + 1) as f64 * self.opts.step };
                    self.row_time = if i + 1 == n { self.opts.stop } else { self.opts.start + (i + 1) as f64 * self.opts.step };
                    steps += 1;
                    self.read_row()?;
                    self.write_row(out).map_err(io)?;
                    if i % 64 == 0 {
                        progress.show(self.time, false);
                    }
                }
            }
            progress.show(self.time, true);
            if let Some(b) = progress.bar {
                b.finish_and_clear();
            }
            for inst in self.instances.iter_mut() {
                inst.terminate()?;
            }
            Ok(steps)
        })();
        let flushed = out.flush();
        let n = result?;
        flushed.map_err(io)?;
        Ok(Summary {
            algorithm: self.opts.algorithm,
            steps: n,
            start: self.opts.start,
            end: if self.continued.is_some() { self.row_time } else { self.time },
            step: self.opts.step,
            wall: t_wall.elapsed(),
            busy: self.instances.iter().map(|i| (i.name.clone(), i.busy)).collect(),
            iterations: (self.opts.algorithm == Algorithm::Iterative).then(|| self.iterations.clone()),
            coupling: self.coupling.clone(),
            adaptive,
        })
    }
}

/// What [`Master::save`] keeps besides the FMU states.
pub struct Saved {
    values: Vec<f64>,
    slope: Vec<f64>,
    range: Vec<Range>,
    time: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::VecDeque;

    /// The summary line that `cosim run` prints: every figure in its place, the real-time factor
    /// the simulated span over the wall time, the master's time the wall time less the FMUs'.
    #[test]
    fn summary_reports_the_run_with_its_real_time_factor() {
        let mut s = Summary {
            algorithm: Algorithm::Iterative,
            steps: 200,
            start: 1.0,
            end: 3.0,
            step: 0.01,
            wall: Duration::from_millis(4000),
            busy: vec![("heart".into(), Duration::from_millis(1000)), ("aorta".into(), Duration::from_millis(2500))],
            iterations: Some(IterationStats { sweeps: 500, max: 7, not_converged: 2, worst_change: 1.5e-3 }),
            coupling: CouplingStats { worst: 2.5e-4, time: 2.25, connection: "aorta.p_u".into() },
            adaptive: Some(AdaptiveStats {
                accepted: 200,
                rejected: 3,
                min_step: 1e-4,
                max_step: 2e-2,
                tolerance: 1e-3,
                at_min_step_above_tolerance: 1,
            }),
        };
        assert_eq!(s.real_time_factor(), 0.5);
        assert_eq!(
            s.to_string(),
            "simulated 2 s (200 steps of 0.01 s, iterative) in 4.000 s wall (0.500 x real time); time in FMUs: \
             heart 1.000 s, aorta 2.500 s; master 0.500 s; adaptive (tolerance 1e-3): 200 steps accepted, 3 rejected, \
             step 1.000e-4 ... 2.000e-2 s, 1 steps at the smallest step above the tolerance; largest coupling-error \
             estimate 2.50e-4 (aorta.p_u at t = 2.25 s); iterations per step: mean 2.50, max 7 (2 steps not converged, \
             largest final change 1.500e-3)"
        );
        // no step ended at the smallest step above the tolerance: that part is left out
        s.adaptive.as_mut().unwrap().at_min_step_above_tolerance = 0;
        assert!(s.to_string().contains("step 1.000e-4 ... 2.000e-2 s; largest coupling-error"), "{s}");
        s.algorithm = Algorithm::GaussSeidel;
        s.wall = Duration::from_millis(500);
        s.iterations = None;
        s.adaptive = None;
        s.coupling = CouplingStats::default();
        assert_eq!(s.real_time_factor(), 4.0);
        assert_eq!(
            s.to_string(),
            "simulated 2 s (200 steps of 0.01 s, gauss-seidel) in 0.500 s wall (4.000 x real time); time in FMUs: \
             heart 1.000 s, aorta 2.500 s; master 0.000 s; largest coupling-error estimate 0.00e0 (- at t = 0 s)"
        );
        assert_eq!(Algorithm::Jacobi.name(), "jacobi");
    }

    /// A run's steps: ceil(span/step) steps, the last one the remainder, and a remainder within
    /// round-off (1e-9 of a step) of a whole step is a whole step; a span within round-off of n
    /// steps is n steps. Times away from 0, so that the span is stop - start.
    #[test]
    fn steps_of_counts_whole_steps_and_the_remainder() {
        let steps = steps_of;
        let close = |(n, last): (usize, f64), n_want: usize, last_want: f64| n == n_want && (last - last_want).abs() <= 1e-14;
        // whole steps, the last one snapped to the step (0.3 - 0.2 = 0.09999999999999998)
        assert_eq!(steps(0.0, 0.3, 0.1).unwrap(), (3, 0.1));
        assert_eq!(steps(1.0, 3.0, 0.01).unwrap(), (200, 0.01));
        assert_eq!(steps(2.0, 2.3, 0.1).unwrap(), (3, 0.1));
        // a remainder
        assert!(close(steps(1.0, 1.25, 0.1).unwrap(), 3, 0.05));
        assert!(close(steps(1.0, 1.05, 0.1).unwrap(), 1, 0.05));
        assert!(close(steps(2.0, 3.0 + 1e-6, 0.1).unwrap(), 11, 1e-6));
        // a remainder 5e-8 of a step short of a whole one is kept (1e-9 is the round-off bound)
        let (n, last) = steps(0.0, 0.3 - 5e-9, 0.1).unwrap();
        assert_eq!(n, 3);
        assert!((last - (0.1 - 5e-9)).abs() <= 1e-15, "{last}");
        // refusals, each naming the option
        for step in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            let e = steps(0.0, 1.0, step).unwrap_err().to_string();
            assert!(e.contains("--step must be a positive number"), "step {step}: {e}");
        }
        for stop in [1.0, 0.5, f64::NAN, f64::INFINITY] {
            let e = steps(1.0, stop, 0.1).unwrap_err().to_string();
            assert!(e.contains(&format!("--stop ({stop}) must be after the start time (1)")), "stop {stop}: {e}");
        }
    }

    /// The coupling error's advice: half the step at which the estimate would meet the bound,
    /// h (bound/est)^(1/2) / 2 extrapolated and h (bound/est) / 2 held, h/10 for an estimate that is
    /// not a positive number, and the growth over the last four steps once it is 8 or more.
    #[test]
    fn coupling_advice_suggests_a_step_and_names_a_growing_loop() {
        let none = VecDeque::new();
        assert_eq!(coupling_advice(1e-3, 4e-3, 1e-3, true, &none), (2.5e-4, None));
        assert_eq!(coupling_advice(1e-3, 4e-3, 1e-3, false, &none), (1.25e-4, None));
        for est in [0.0, f64::INFINITY, f64::NAN] {
            assert_eq!(coupling_advice(1e-3, est, 1e-3, true, &none).0, 1e-4, "est {est}");
        }
        let recent: VecDeque<f64> = [1e-4, 2e-4, 4e-4, 8e-4].into();
        assert_eq!(coupling_advice(1e-3, 8e-4, 1e-3, true, &recent).1, Some(8.0));
        assert_eq!(coupling_advice(1e-3, 7.9e-4, 1e-3, true, &recent).1, None);
        // four steps back from the newest of eight
        let recent: VecDeque<f64> = [9.0, 9.0, 9.0, 9.0, 1e-4, 9.0, 9.0, 9.0].into();
        assert_eq!(coupling_advice(1e-3, 1e-3, 1e-3, true, &recent).1, Some(10.0));
        // fewer than four steps, or a zero estimate four steps back: no growth to tell
        let recent: VecDeque<f64> = [1e-6, 1e-6, 1e-6].into();
        assert_eq!(coupling_advice(1e-3, 1.0, 1e-3, true, &recent).1, None);
        let recent: VecDeque<f64> = [0.0, 1e-6, 1e-6, 1e-6].into();
        assert_eq!(coupling_advice(1e-3, 1.0, 1e-3, true, &recent).1, None);
    }

    /// CSV values: plain notation in [1e-4, 1e15), exponent notation outside it, and every one
    /// reads back to the same number.
    #[test]
    fn csv_numbers_are_short_and_read_back_exactly() {
        for (v, text) in [
            (0.0, "0"),
            (123.5, "123.5"),
            (-0.0001, "-0.0001"),
            (2.5e-5, "2.5e-5"),
            (-7e-12, "-7e-12"),
            (999999999999999.9, "999999999999999.9"),
            (1e15, "1e15"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
            (f64::NAN, "NaN"),
        ] {
            assert_eq!(CsvNumber(v).to_string(), text, "{v}");
            let back: f64 = text.parse().unwrap();
            assert!(back == v || v.is_nan() && back.is_nan(), "{text} reads back as {back}");
        }
    }

    /// The adaptive step's rules, each at its thresholds: landing on the stop (within a relative
    /// 1e-9, or leaving less than the smallest step), shortening only above the smallest step
    /// beyond round-off, the controller's factor 0.8 (tol/est)^(1/order) and its limits.
    #[test]
    fn the_adaptive_step_control_lands_on_the_stop_and_keeps_its_limits() {
        let ctl = StepControl { tol: 1e-3, order: 2.0, hmin: 1e-5, hmax: 1e-2 };
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * b.abs();
        let t = |step: f64, last: bool, shortenable: bool| Trial { step, last, shortenable };
        // a step well before the stop is tried as it is
        assert_eq!(ctl.trial(1e-3, 0.5), t(1e-3, false, true));
        // longer than the rest, or the rest exactly: to the stop
        assert_eq!(ctl.trial(0.5, 0.3), t(0.3, true, true));
        assert_eq!(ctl.trial(0.01, 0.01), t(0.01, true, true));
        // leaving less than the smallest step (5e-6 < 1e-5): half the rest; leaving 2e-5: as it is
        assert_eq!(ctl.trial(1e-3 - 5e-6, 1e-3), t(5e-4, false, true));
        assert_eq!(ctl.trial(1e-3 - 2e-5, 1e-3), t(1e-3 - 2e-5, false, true));
        // leaving exactly the smallest step is a step of its own (0.75 - 0.5 = 0.25, exact)
        let wide = StepControl { hmin: 0.25, ..ctl };
        assert_eq!(wide.trial(0.5, 0.75), t(0.5, false, true));
        // within a relative 1e-9 of the rest, with a smallest step too small to decide it
        let fine = StepControl { hmin: 1e-12, ..ctl };
        assert_eq!(fine.trial(1.0 - 5e-10, 1.0), t(1.0, true, true));
        assert_eq!(fine.trial(1.0 - 2e-9, 1.0), t(1.0 - 2e-9, false, true));
        // less than two smallest steps left: the rest, not to be shortened; two left exactly: the
        // rest, or half of it, each may be
        assert_eq!(ctl.trial(1e-5, 1.5e-5), t(1.5e-5, true, false));
        assert_eq!(ctl.trial(1e-3, 1.5e-5), t(1.5e-5, true, false));
        assert_eq!(ctl.trial(1e-3, 2e-5), t(2e-5, true, true));
        assert_eq!(ctl.trial(1.5e-5, 2e-5), t(1e-5, false, false));
        // two smallest steps within round-off (the time as a sum of steps): halves
        let same = StepControl { hmin: 1e-3, hmax: 1e-3, ..ctl };
        let rest = 0.02 - (0..18).fold(0.0, |t, _| t + 1e-3);
        assert!(rest < 2e-3);
        assert_eq!(same.trial(1e-3, rest), t(0.5 * rest, false, false));
        // the smallest step itself is not shortened
        assert_eq!(ctl.trial(1e-5, 0.5), t(1e-5, false, false));
        // every chain of retries ends: each retry shorter than the step before, down to one that
        // cannot be shortened (rejections at factors 0.1 ... 0.9, and discards), from every
        // distance to the stop in smallest steps
        for (hmin, hmax) in [(1e-5, 1e-2), (1e-3, 1e-3), (1e-4, 1.5e-4)] {
            let c = StepControl { hmin, hmax, ..ctl };
            for rest in [0.3, 0.9, 1.0, 1.2, 1.5, 1.9, 1.999999, 2.0, 2.1, 2.5, 3.0, 7.7, 1e3].map(|k| k * hmin) {
                for f in [0.1, 0.5, 0.9, 0.95, 0.25] {
                    // the estimate at which the factor is f (f > 0.9: clamped to 0.9)
                    let est = c.tol * (SAFETY / f) * (SAFETY / f);
                    let mut h = hmax;
                    let mut tried = Vec::new();
                    loop {
                        let tr = c.trial(h, rest);
                        assert!(tr.step > 0.0 && tr.step <= rest * (1.0 + 1e-15), "{tr:?} with {rest} left");
                        assert!(tried.last().is_none_or(|&p: &f64| tr.step < p), "{tried:?} then {tr:?}: not shorter");
                        tried.push(tr.step);
                        assert!(tried.len() < 100, "no end: {tried:?}");
                        if !tr.shortenable {
                            break;
                        }
                        h = if f == 0.25 { c.after_discard(tr.step) } else { c.after_rejection(tr.step, est) };
                    }
                    let end = *tried.last().unwrap();
                    assert!(end >= hmin * (1.0 - 1e-9) || end == rest, "ends at {end} (hmin {hmin}, {rest} left)");
                }
            }
        }
        // shortened only above the smallest step by more than round-off
        assert!(!ctl.can_shorten(1e-5));
        assert!(!ctl.can_shorten(1e-5 * (1.0 + 1e-9)));
        assert!(!ctl.can_shorten(1e-5 * (1.0 + 5e-10)));
        assert!(ctl.can_shorten(1e-5 * (1.0 + 2e-9)));
        assert!(ctl.can_shorten(2e-5));
        // the factor: 0.8 at the tolerance, 0.8 (1/4)^(1/2) = 0.4 at four times it, 0.2 with
        // held inputs (order 1), the largest growth for an estimate of 0
        assert!(close(ctl.factor(1e-3), 0.8));
        assert!(close(ctl.factor(4e-3), 0.4));
        assert!(close(ctl.factor(2.5e-4), 1.6));
        assert!(close(StepControl { order: 1.0, ..ctl }.factor(4e-3), 0.2));
        assert_eq!(ctl.factor(0.0), MAX_GROWTH);
        // a discarded step: a quarter, at least the smallest
        assert!(close(ctl.after_discard(4e-4), 1e-4));
        assert_eq!(ctl.after_discard(2e-5), 1e-5);
        // a rejected step: by the factor, at least a tenth, at least the smallest
        assert!(close(ctl.after_rejection(1e-3, 4e-3), 4e-4));
        assert!(close(ctl.after_rejection(1e-3, 1.0), 1e-4));
        assert_eq!(ctl.after_rejection(2e-5, 1.0), 1e-5);
        // the next step: by the factor within 0.2 ... 1.5, within the smallest and the largest
        assert!(close(ctl.next(1e-3, 1e-3), 8e-4));
        assert!(close(ctl.next(1e-3, 4e-3), 4e-4));
        assert!(close(ctl.next(1e-3, 1.0), 2e-4));
        assert!(close(ctl.next(1e-3, 2.5e-4), 1.5e-3));
        assert!(close(ctl.next(1e-3, 0.0), 1.5e-3));
        assert_eq!(ctl.next(9e-3, 0.0), 1e-2);
        assert_eq!(ctl.next(2e-5, 1.0), 1e-5);
        // the first step: a sixteenth of the largest, at least the smallest
        assert!(close(ctl.first(), 6.25e-4));
        assert_eq!(StepControl { hmin: 1e-3, ..ctl }.first(), 1e-3);
        // from the options: the order from the extrapolation, the limits from the steps
        let o = RunOptions { step: 2e-3, min_step: 1e-6, ..RunOptions::default() };
        let c = StepControl::of(&o, 1e-4);
        assert_eq!((c.tol, c.order, c.hmin, c.hmax), (1e-4, 2.0, 1e-6, 2e-3));
        assert_eq!(StepControl::of(&RunOptions { extrapolate: false, ..o }, 1e-4).order, 1.0);
    }

    /// An adaptive run's counts: the accepted steps with the smallest and the largest.
    #[test]
    fn adaptive_stats_count_the_accepted_steps_and_their_range() {
        let mut s = AdaptiveStats { tolerance: 1e-3, ..AdaptiveStats::default() };
        s.accept(2e-3);
        assert_eq!((s.accepted, s.min_step, s.max_step), (1, 2e-3, 2e-3));
        s.accept(1e-3);
        s.accept(3e-3);
        assert_eq!((s.accepted, s.min_step, s.max_step), (3, 1e-3, 3e-3));
        assert_eq!((s.rejected, s.at_min_step_above_tolerance, s.tolerance), (0, 0, 1e-3));
    }

    /// The progress bar's position: thousandths of the span from t0, forward only; the message is
    /// the time less the continued run's shift; 1000 at the end.
    #[test]
    fn the_progress_bar_moves_forward_with_the_time() {
        let b = indicatif::ProgressBar::with_draw_target(Some(1000), indicatif::ProgressDrawTarget::hidden());
        let mut p = Progress::new(Some(b.clone()), 2.0, 4.0, 1.0);
        p.show(3.0, false);
        assert_eq!((b.position(), b.message()), (250, "2.000".to_string()));
        p.show(2.5, false);
        assert_eq!((b.position(), b.message()), (250, "2.000".to_string()), "not backwards");
        // within the same thousandth: neither moves (nor is drawn again)
        p.show(3.003, false);
        assert_eq!((b.position(), b.message()), (250, "2.000".to_string()));
        p.show(5.0, false);
        assert_eq!((b.position(), b.message()), (750, "4.000".to_string()));
        p.show(5.0, true);
        assert_eq!((b.position(), b.message()), (1000, "4.000".to_string()));
        // without a bar (no --progress): nothing to show
        Progress::new(None, 0.0, 1.0, 0.0).show(0.5, false);
    }
}
