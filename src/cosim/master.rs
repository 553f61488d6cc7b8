//! Running a [`System`]: instantiation and initialisation in dependency order, the coupling
//! algorithms (Gauss-Seidel, Jacobi, iterative with saved FMU states), CSV output as it goes, and
//! the run summary.

use std::fmt;
use std::io::Write;
use std::time::{Duration, Instant};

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
            tolerance: 1e-10,
            max_iterations: 20,
            record: None,
            logging_on: false,
            progress: false,
        }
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
    in_int: Typed<i32>,
    in_bool: Typed<i32>,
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
    last: Vec<f64>,
    nominal: Vec<f64>,
    /// CSV column names (without `time`).
    pub columns: Vec<String>,
    row: Vec<f64>,
    /// Recorded Real columns whose unit is not SI: (column, factor, offset) to SI.
    si_cols: Vec<(usize, f64, f64)>,
    opts: RunOptions,
    iterations: IterationStats,
    pub time: f64,
}

fn steps_of(opts: &RunOptions) -> Result<(usize, f64)> {
    let span = opts.stop - opts.start;
    if !(opts.step > 0.0) || !opts.step.is_finite() {
        return Err(CosimError::Config(format!("--step must be a positive number, is {}", opts.step)));
    }
    if !(span > 0.0) || !span.is_finite() {
        return Err(CosimError::Config(format!("--stop ({}) must be after the start time ({})", opts.stop, opts.start)));
    }
    // relative tolerance: a span one rounding error longer than n steps is n steps
    let n = (span / opts.step * (1.0 - 1e-9)).ceil().max(1.0) as usize;
    let last = opts.stop - (opts.start + (n - 1) as f64 * opts.step);
    // within round-off of a whole number of steps: every step has the same size
    let last = if (last - opts.step).abs() <= 1e-9 * opts.step { opts.step } else { last };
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
        steps_of(&opts)?;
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
        Ok(Master {
            row: vec![0.0; columns.len()],
            si_cols,
            system,
            instances,
            ports,
            values: vec![0.0; nslots],
            last: vec![0.0; nslots],
            nominal: vec![0.0; nslots],
            columns,
            time: opts.start,
            opts,
            iterations: IterationStats::default(),
        })
    }

    fn set_inputs(&mut self, k: usize, src: &[f64]) -> Result<()> {
        let p = &mut self.ports[k];
        let inst = &mut self.instances[k];
        for (b, &s) in p.in_real.buf.iter_mut().zip(&p.in_real.slots) {
            *b = src[s];
        }
        inst.set_real(&p.in_real.vrs, &p.in_real.buf)?;
        if !p.in_int.vrs.is_empty() {
            for (b, &s) in p.in_int.buf.iter_mut().zip(&p.in_int.slots) {
                *b = src[s] as i32;
            }
            inst.set_integer(&p.in_int.vrs, &p.in_int.buf)?;
        }
        if !p.in_bool.vrs.is_empty() {
            for (b, &s) in p.in_bool.buf.iter_mut().zip(&p.in_bool.slots) {
                *b = (src[s] != 0.0) as i32;
            }
            inst.set_boolean(&p.in_bool.vrs, &p.in_bool.buf)?;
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

    /// Instantiated -> setupExperiment -> start values and parameters -> initialisation mode, where
    /// the connected start values are propagated in the stepping order (each FMU's inputs from the
    /// outputs of the FMUs initialised before it, read in initialisation mode), then once more for
    /// the inputs whose source came later in the order -> exit -> the initial
    /// exchange (every connected input set from its source's output).
    pub fn initialize(&mut self) -> Result<()> {
        let (start, stop) = (self.opts.start, self.opts.stop);
        for inst in self.instances.iter_mut() {
            inst.setup_experiment(start, Some(stop))?;
        }
        for s in self.system.settings.clone() {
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
        for k in 0..self.instances.len() {
            self.get_outputs(k)?;
        }
        // the initial exchange: every connected input gets its source's value after initialisation
        // (the FMUs initialised first in the order had only start values), so that the t = 0 row
        // shows what each FMU holds; the first step sets the same values again
        let values = std::mem::take(&mut self.values);
        let r = (0..self.instances.len()).try_for_each(|k| self.set_inputs(k, &values));
        self.values = values;
        r?;
        for (n, v) in self.nominal.iter_mut().zip(&self.values) {
            *n = v.abs();
        }
        self.time = start;
        Ok(())
    }

    fn sweep(&mut self, kind: Algorithm, t: f64, h: f64) -> Result<()> {
        let order = std::mem::take(&mut self.system.order);
        let r = (|| {
            if kind == Algorithm::Jacobi {
                let snapshot = std::mem::take(&mut self.values);
                for &k in &order {
                    let t0 = Instant::now();
                    let r = self.set_inputs(k, &snapshot);
                    self.instances[k].busy += t0.elapsed();
                    if r.is_err() {
                        self.values = snapshot;
                        return r;
                    }
                }
                self.values = snapshot;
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
                    let values = std::mem::take(&mut self.values);
                    let r = self.set_inputs(k, &values);
                    self.values = values;
                    r?;
                    self.instances[k].do_step(t, h)?;
                    self.get_outputs(k)?;
                    self.instances[k].busy += t0.elapsed();
                }
            }
            Ok(())
        })();
        self.system.order = order;
        r
    }

    fn iterate(&mut self, t: f64, h: f64) -> Result<()> {
        for inst in self.instances.iter_mut() {
            inst.save_state()?;
        }
        let sweep = self.opts.sweep;
        self.sweep(sweep, t, h)?;
        let mut sweeps = 1;
        let mut change = f64::INFINITY;
        while sweeps < self.opts.max_iterations {
            self.last.copy_from_slice(&self.values);
            for inst in self.instances.iter_mut() {
                inst.restore_state()?;
            }
            self.sweep(sweep, t, h)?;
            sweeps += 1;
            change = 0.0;
            for ((v, l), n) in self.values.iter().zip(&self.last).zip(&self.nominal) {
                let scale = v.abs().max(l.abs()).max(*n);
                let d = (v - l).abs();
                change = change.max(if scale > 0.0 { d / scale } else { d });
            }
            if change <= self.opts.tolerance {
                break;
            }
        }
        if self.values.is_empty() {
            change = 0.0;
        }
        for (n, v) in self.nominal.iter_mut().zip(&self.values) {
            *n = n.max(v.abs());
        }
        let it = &mut self.iterations;
        it.sweeps += sweeps;
        it.max = it.max.max(sweeps);
        if change > self.opts.tolerance {
            if it.not_converged == 0 {
                log::warn!(target: "cosim", "iterative: the step from t = {t} s did not converge in {sweeps} iterations (relative change {change:.3e} > {:.1e}); going on", self.opts.tolerance);
            }
            it.not_converged += 1;
        }
        it.worst_change = it.worst_change.max(if change.is_finite() { change } else { 0.0 });
        Ok(())
    }

    /// One communication step from the current time by `h`.
    pub fn step(&mut self, h: f64) -> Result<()> {
        let t = self.time;
        match self.opts.algorithm {
            Algorithm::GaussSeidel => self.sweep(Algorithm::GaussSeidel, t, h)?,
            Algorithm::Jacobi => self.sweep(Algorithm::Jacobi, t, h)?,
            Algorithm::Iterative => self.iterate(t, h)?,
        }
        Ok(())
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
        write!(out, "{}", self.time)?;
        for &v in &self.row {
            // shortest round-trip text; exponent notation outside [1e-4, 1e15)
            let a = v.abs();
            if a == 0.0 || (1e-4..1e15).contains(&a) || !a.is_finite() {
                write!(out, ",{v}")?;
            } else {
                write!(out, ",{v:e}")?;
            }
        }
        writeln!(out)
    }

    /// Initialises, runs to the stop time and writes the CSV to `out` as it goes (rows are
    /// flushed when the run ends, successfully or not).
    pub fn run(&mut self, out: &mut dyn Write, out_name: &str) -> Result<Summary> {
        let t_wall = Instant::now();
        let io = |e: std::io::Error| CosimError::Io { path: out_name.into(), message: format!("cannot write the results: {e}") };
        let result = (|| {
            let (n, last_h) = steps_of(&self.opts)?;
            write!(out, "time").map_err(io)?;
            for c in &self.columns {
                write!(out, ",{c}").map_err(io)?;
            }
            writeln!(out).map_err(io)?;
            self.initialize()?;
            self.read_row()?;
            self.write_row(out).map_err(io)?;
            let bar = if self.opts.progress {
                let b = indicatif::ProgressBar::new(n as u64);
                b.set_style(
                    indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% t = {msg} s, eta {eta}")
                        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                );
                Some(b)
            } else {
                None
            };
            let every = (n / 200).max(1);
            for i in 0..n {
                let h = if i + 1 == n { last_h } else { self.opts.step };
                self.step(h)?;
                self.time = if i + 1 == n { self.opts.stop } else { self.opts.start + (i + 1) as f64 * self.opts.step };
                self.read_row()?;
                self.write_row(out).map_err(io)?;
                if let Some(b) = &bar
                    && ((i + 1) % every == 0 || i + 1 == n)
                {
                    b.set_position((i + 1) as u64);
                    b.set_message(format!("{:.3}", self.time));
                }
            }
            if let Some(b) = bar {
                b.finish_and_clear();
            }
            for inst in self.instances.iter_mut() {
                inst.terminate()?;
            }
            Ok(n)
        })();
        let flushed = out.flush();
        let n = result?;
        flushed.map_err(io)?;
        Ok(Summary {
            algorithm: self.opts.algorithm,
            steps: n,
            start: self.opts.start,
            end: self.time,
            step: self.opts.step,
            wall: t_wall.elapsed(),
            busy: self.instances.iter().map(|i| (i.name.clone(), i.busy)).collect(),
            iterations: (self.opts.algorithm == Algorithm::Iterative).then(|| self.iterations.clone()),
        })
    }
}
