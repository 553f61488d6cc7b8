//! The periodic steady state of a system driven with a period T (the beating heart), reached by
//! Anderson acceleration of the beat map instead of by stepping beat after beat.
//!
//! The beat map G takes the restartable states x (values of initial-value parameters, e.g.
//! Circulation0D's x1_0..x12_0, read back through the variables x1..x12) at a beat start to their
//! values one period later. The FMUs that hold the states are restarted from x (a fresh instance,
//! every setting, then x), the others (the 1D segment, whose state the master cannot set) go on
//! from where they are. (Restarting the segment too, at its static equilibrium, makes a map whose
//! fixed point is not periodic: the beat after it differs by 14 % of u_mid's range at n = 100,
//! the segment's own start-up transient: docs/cosim.md, "The periodic state".)
//!
//! A restartable state is a Real parameter `NAME_0` and a Real variable `NAME` (output or local) of
//! the same FMU (the convention), or an explicit `FMU.param=FMU.var` pair (`--periodic-state`).

use std::collections::VecDeque;
use std::fmt;
use std::time::{Duration, Instant};

use nalgebra::{DMatrix, DVector};

use super::error::{CosimError, Result};
use super::master::Master;
use super::md::{Causality, VarType};
use super::system::{SetValue, System};

/// Anderson acceleration (type II, undamped) of a fixed-point iteration x = G(x), on variables
/// already scaled: the next iterate is the combination of the last `depth` + 1 images G(x_i) whose
/// residuals G(x_i) - x_i combine to the smallest (least squares, SVD with small singular values
/// cut). Safeguard: when a residual's largest component is larger than the one before, the history
/// is dropped and the plain step G(x) is taken (a restart).
pub struct Anderson {
    depth: usize,
    /// Residuals f_i = G(x_i) - x_i and images g_i = G(x_i), newest last.
    f: VecDeque<DVector<f64>>,
    g: VecDeque<DVector<f64>>,
    last_norm: f64,
    /// Steps that used the history (not plain).
    pub accelerated: usize,
    /// Restarts of the safeguard.
    pub restarts: usize,
}

impl Anderson {
    /// `depth` = 0: the plain iteration x <- G(x).
    pub fn new(depth: usize) -> Anderson {
        Anderson { depth, f: VecDeque::new(), g: VecDeque::new(), last_norm: f64::INFINITY, accelerated: 0, restarts: 0 }
    }

    /// Drops the history (the next step is plain).
    pub fn reset(&mut self) {
        self.f.clear();
        self.g.clear();
        self.last_norm = f64::INFINITY;
    }

    /// The next iterate from x_k and g_k = G(x_k).
    pub fn next(&mut self, x: &[f64], g: &[f64]) -> Vec<f64> {
        let g = DVector::from_column_slice(g);
        let f = &g - DVector::from_column_slice(x);
        let norm = f.amax();
        if self.f.front().is_some_and(|h| h.len() != f.len()) {
            // another dimension (a state that grew a field): a new history
            self.reset();
        }
        if norm > SAFEGUARD_GROWTH * self.last_norm && self.depth > 0 {
            self.reset();
            self.restarts += 1;
        }
        self.last_norm = norm;
        self.f.push_back(f);
        self.g.push_back(g);
        while self.f.len() > self.depth + 1 {
            self.f.pop_front();
            self.g.pop_front();
        }
        let m = self.f.len() - 1;
        let newest_g = self.g[m].clone();
        if m == 0 {
            return newest_g.as_slice().to_vec();
        }
        let n = newest_g.len();
        let mut df = DMatrix::zeros(n, m);
        let mut dg = DMatrix::zeros(n, m);
        for j in 0..m {
            df.set_column(j, &(&self.f[j + 1] - &self.f[j]));
            dg.set_column(j, &(&self.g[j + 1] - &self.g[j]));
        }
        let svd = df.svd(true, true);
        let cut = 1e-12 * svd.singular_values.max();
        match svd.solve(&self.f[m], cut) {
            Ok(gamma) if gamma.iter().all(|v| v.is_finite()) => {
                self.accelerated += 1;
                (newest_g - dg * gamma).as_slice().to_vec()
            }
            _ => {
                self.reset();
                self.restarts += 1;
                newest_g.as_slice().to_vec()
            }
        }
    }
}

/// The safeguard of [`Anderson`]: a residual this many times the one before drops the history.
const SAFEGUARD_GROWTH: f64 = 2.0;

/// A restartable state: the parameter `param` of FMU `fmu` sets it, the variable `var` reads it.
#[derive(Clone, Debug)]
pub struct RestartState {
    pub fmu: usize,
    /// `FMU.var`, for messages.
    pub name: String,
    pub param: String,
    pub param_vr: u32,
    pub var_vr: u32,
}

/// The restartable states of `system`: the pairs `explicit` (`FMU.param=FMU.var`, the parameter
/// first) when given, else by the convention (a Real parameter `NAME_0` and a Real output or local
/// `NAME` of the same FMU).
pub fn restartable_states(system: &System, explicit: &[String]) -> Result<Vec<RestartState>> {
    let mut out = Vec::new();
    if explicit.is_empty() {
        for (i, f) in system.fmus.iter().enumerate() {
            for p in f.md.with_causality(Causality::Parameter).filter(|p| p.ty == VarType::Real) {
                let Some(stem) = p.name.strip_suffix("_0") else { continue };
                let var =
                    f.md.variables
                        .iter()
                        .find(|v| v.name == stem && v.ty == VarType::Real && matches!(v.causality, Causality::Local | Causality::Output));
                if let Some(v) = var {
                    out.push(RestartState {
                        fmu: i,
                        name: format!("{}.{}", system.names[i], v.name),
                        param: p.name.clone(),
                        param_vr: p.value_reference,
                        var_vr: v.value_reference,
                    });
                }
            }
        }
        if out.is_empty() {
            return Err(CosimError::Config(format!(
                "--periodic: no restartable state found: no FMU of the system ({}) has a Real parameter NAME_0 with a Real output or local variable NAME; name the pairs with --periodic-state FMU.param=FMU.var",
                system.names.join(", ")
            )));
        }
        return Ok(out);
    }
    for item in explicit.iter().flat_map(|s| s.split(',')).map(str::trim).filter(|s| !s.is_empty()) {
        let (p, v) = item.split_once('=').ok_or_else(|| {
            CosimError::Config(format!(
                "--periodic-state {item}: expected FMU.param=FMU.var (the parameter that sets the state, then the variable that shows it)"
            ))
        })?;
        let context = format!("--periodic-state {item}");
        let (pi, pv) = system.lookup(p.trim(), &context)?;
        let (vi, vv) = system.lookup(v.trim(), &context)?;
        if pv.causality != Causality::Parameter || pv.ty != VarType::Real {
            return Err(CosimError::Config(format!(
                "{context}: {} is a {} {:?} variable; the first of the pair must be a Real parameter (it restarts the state)",
                p.trim(),
                pv.causality.as_str(),
                pv.ty
            )));
        }
        if vv.ty != VarType::Real || vv.causality == Causality::Parameter || vv.causality == Causality::Input {
            return Err(CosimError::Config(format!(
                "{context}: {} is a {} {:?} variable; the second of the pair must be a Real output or local (it shows the state)",
                v.trim(),
                vv.causality.as_str(),
                vv.ty
            )));
        }
        if pi != vi {
            return Err(CosimError::Config(format!(
                "{context}: the parameter and the variable are of different FMUs; a state is restarted in the FMU that shows it"
            )));
        }
        out.push(RestartState {
            fmu: vi,
            name: v.trim().to_string(),
            param: pv.name.clone(),
            param_vr: pv.value_reference,
            var_vr: vv.value_reference,
        });
    }
    Ok(out)
}

/// The value a Real parameter has in a run of `system`: the last setting of it, else its start value.
fn parameter_value(system: &System, fmu: usize, vr: u32, name: &str) -> Option<f64> {
    if let Some(SetValue::Real(x)) =
        system.settings.iter().rev().find(|s| s.fmu == fmu && s.vr == vr && matches!(s.value, SetValue::Real(_))).map(|s| s.value)
    {
        return Some(x);
    }
    system.fmus[fmu].md.variable(name).and_then(|v| v.start.as_deref()).and_then(|s| s.trim().parse::<f64>().ok())
}

/// The period of the system: a Real parameter `t_c` of one of its FMUs (as set, else its start).
pub fn period_of(system: &System) -> Option<f64> {
    system.fmus.iter().enumerate().find_map(|(i, f)| {
        let v = f.md.variable("t_c").filter(|v| v.causality == Causality::Parameter && v.ty == VarType::Real)?;
        parameter_value(system, i, v.value_reference, "t_c")
    })
}

/// Options of the periodic-state search.
#[derive(Clone, Debug)]
pub struct PeriodicOptions {
    /// Converged when max |G(x) - x| / scale < tolerance and the estimated distance of the
    /// monitored variables to their periodic state ([`distance_to_periodic`], from their changes,
    /// max |difference| / peak-to-peak, against the beat before) is below it (or a change is below
    /// a hundredth of it).
    pub tolerance: f64,
    /// The period, s; `None`: a parameter `t_c` of the system.
    pub period: Option<f64>,
    /// The most beat-map evaluations.
    pub max_beats: usize,
    /// Anderson depth (0: the plain iteration of the beat map, which is plain time stepping).
    pub depth: usize,
    /// Explicit restartable states (`FMU.param=FMU.var`); empty: the convention.
    pub states: Vec<String>,
    /// Variables whose beat-to-beat change is measured (`NAME.var`, Real); `None`: the run's
    /// recorded Real variables.
    pub monitor: Option<Vec<String>>,
    /// Restart every FMU at every beat start, not only those of the restartable states (the
    /// others then take their initial state again: the segment its static equilibrium). Measured
    /// worse for the artery system (docs/cosim.md); for FMUs whose whole state is restartable.
    pub restart_all: bool,
    /// Extrapolate the whole state of the FMUs that go on too (their serialised FMU state, read
    /// and edited by the master: only for this crate's FMUs, [`super::statevec`]), not only the
    /// restartable states.
    pub whole_state: bool,
    /// With `depth` > 0 and not `whole_state`: extrapolate the whole state of those FMUs that go
    /// on whose state the master can read ([`super::statevec::readable`]), the others go on
    /// unextrapolated (the CLI's default: measured faster for the artery system, docs/cosim.md).
    pub whole_state_auto: bool,
}

impl Default for PeriodicOptions {
    fn default() -> Self {
        PeriodicOptions {
            tolerance: 1e-5,
            period: None,
            max_beats: DEFAULT_MAX_BEATS,
            depth: DEFAULT_DEPTH,
            states: Vec::new(),
            monitor: None,
            restart_all: false,
            whole_state: false,
            whole_state_auto: false,
        }
    }
}

/// Defaults of [`PeriodicOptions`].
pub const DEFAULT_MAX_BEATS: usize = 60;
/// 0: plain beats, the library's default (Anderson on the 0D state alone excites the segment's
/// slow modes, which it cannot reach, and is slower for the artery system: docs/cosim.md, "The
/// periodic state").
pub const DEFAULT_DEPTH: usize = 0;
/// The depth of `cosim run --periodic`, with the whole state of the FMUs whose state the master can
/// read ([`PeriodicOptions::whole_state_auto`]): measured faster than plain beats at every grid
/// tried (docs/cosim.md).
pub const CLI_DEFAULT_DEPTH: usize = 4;

/// The result of the search.
#[derive(Clone, Debug)]
pub struct PeriodicReport {
    pub period: f64,
    /// Beat-map evaluations (beats run before the check beat).
    pub evaluations: usize,
    /// Wall time of the search, the check beat included.
    pub wall: Duration,
    /// max |G(x) - x| / scale at the last evaluation, and the state it is largest for.
    pub residual: f64,
    pub worst_state: String,
    /// The residual of every evaluation.
    pub history: Vec<f64>,
    /// The change of every beat against the one before (max over the monitored variables of
    /// max |difference| / peak-to-peak); the first is the first evaluation's against nothing (NaN).
    /// For depth 0 this is the plain beat-to-beat change.
    pub changes: Vec<f64>,
    pub accelerated: usize,
    pub restarts: usize,
    /// Accelerated beats the system could not take (a refused state, a discarded step, the coupling
    /// check), undone and replaced by the plain beat.
    pub failed: usize,
    /// The states where the run goes on from (after the check beat), (`FMU.var`, value), and
    /// the scale of each (its range over the first beat, at least a thousandth of its magnitude).
    pub states: Vec<(String, f64)>,
    pub scales: Vec<f64>,
    /// The check: one plain beat after the last evaluation against that evaluation's beat (max
    /// over the monitored variables of max |difference| / peak-to-peak), and the variable it is
    /// largest for.
    pub beat_change: f64,
    pub beat_change_var: String,
    /// The estimated distance of the last evaluated beat to the periodic state (max over the
    /// monitored variables, relative to their peak-to-peak): [`distance_to_periodic`].
    pub distance: f64,
}

/// The distance of the last beat to the periodic state estimated from the beat-to-beat changes
/// c_k (relative, max over the monitored variables): when they decay geometrically, c_k = rho
/// c_{k-1}, the remaining changes add up to c_k rho/(1 - rho). rho is the larger of the last two
/// ratios (at least three changes needed); infinite while the changes do not decay. The check
/// against this rather than against c_k itself matters when rho is near 1: at rho = 0.92 (the
/// default case at n = 1600, dt = 2.5e-5 s) a change of 1e-6 means 1.1e-5 from the periodic state.
pub fn distance_to_periodic(changes: &[f64]) -> f64 {
    let c: Vec<f64> = changes.iter().copied().filter(|v| v.is_finite()).collect();
    if c.len() < 3 {
        return f64::INFINITY;
    }
    let k = c.len() - 1;
    let rho = (c[k] / c[k - 1]).max(c[k - 1] / c[k - 2]);
    if rho < 1.0 { c[k] * rho / (1.0 - rho) } else { f64::INFINITY }
}

impl fmt::Display for PeriodicReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "periodic state (period {} s): {} beat-map evaluations ({} accelerated, {} restarts{}) and a check beat in {:.3} s wall; residual {:.2e} ({}); estimated distance to the periodic state {:.2e}; the check beat changed by {:.2e} ({})",
            self.period,
            self.evaluations,
            self.accelerated,
            self.restarts,
            if self.failed > 0 { format!(", {} refused", self.failed) } else { String::new() },
            self.wall.as_secs_f64(),
            self.residual,
            self.worst_state,
            self.distance,
            self.beat_change,
            self.beat_change_var
        )
    }
}

/// The monitored variables of one beat: times from the beat start and values, by sample.
#[derive(Default)]
struct Trace {
    t: Vec<f64>,
    v: Vec<Vec<f64>>,
}

impl Trace {
    fn push(&mut self, t: f64, v: &[f64]) {
        self.t.push(t);
        self.v.push(v.to_vec());
    }

    /// The value of column `j` at `t` (linear between samples).
    fn at(&self, j: usize, t: f64) -> f64 {
        if self.t.len() < 2 {
            return self.v[0][j];
        }
        let k = self.t.partition_point(|&s| s < t).clamp(1, self.t.len() - 1);
        let (t0, t1) = (self.t[k - 1], self.t[k]);
        let w = if t1 > t0 { ((t - t0) / (t1 - t0)).clamp(0.0, 1.0) } else { 1.0 };
        self.v[k - 1][j] * (1.0 - w) + self.v[k][j] * w
    }
}

/// max over the columns of max |b - a| / peak-to-peak of b, and the column it is largest for.
fn beat_change(a: &Trace, b: &Trace) -> (f64, usize) {
    let ncol = b.v.first().map_or(0, Vec::len);
    let mut worst = (0.0f64, 0usize);
    for j in 0..ncol {
        let (lo, hi) = b.v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| (l.min(r[j]), h.max(r[j])));
        // (a signal constant to round-off, like a conserved volume, is measured against a
        // millionth of its magnitude, not against its round-off)
        let ptp = (hi - lo).max(1e-6 * hi.abs().max(lo.abs()));
        let d = b.t.iter().zip(&b.v).map(|(&t, r)| (r[j] - a.at(j, t)).abs()).fold(0.0, f64::max);
        let c = if ptp > 0.0 {
            d / ptp
        } else if d > 0.0 {
            f64::INFINITY
        } else {
            0.0
        };
        let c = if c.is_nan() { f64::INFINITY } else { c };
        if c > worst.0 {
            worst = (c, j);
        }
    }
    worst
}

/// What the search reads: the states and the monitored variables, by FMU.
struct Probe {
    states: Vec<RestartState>,
    /// (FMU, value reference) of each monitored variable, and its name.
    monitor: Vec<(usize, u32)>,
    monitor_names: Vec<String>,
    buf: Vec<f64>,
}

impl Probe {
    fn read_states(&self, m: &mut Master, out: &mut [f64]) -> Result<()> {
        for (st, o) in self.states.iter().zip(out.iter_mut()) {
            let mut v = [0.0];
            m.instances[st.fmu].get_real(&[st.var_vr], &mut v)?;
            *o = v[0];
        }
        Ok(())
    }

    fn read_monitor(&mut self, m: &mut Master) -> Result<()> {
        for (&(k, vr), o) in self.monitor.iter().zip(self.buf.iter_mut()) {
            let mut v = [0.0];
            m.instances[k].get_real(&[vr], &mut v)?;
            *o = v[0];
        }
        Ok(())
    }

    /// One beat of `period` from the current time, plain.
    fn beat(&mut self, m: &mut Master, period: f64) -> Result<BeatRun> {
        let n = self.states.len();
        let mut now = vec![0.0; n];
        self.read_states(m, &mut now)?;
        let (mut lo, mut hi) = (now.clone(), now.clone());
        let mut trace = Trace::default();
        self.read_monitor(m)?;
        trace.push(0.0, &self.buf);
        let t0 = m.time;
        m.advance_to(t0 + period, |m| {
            self.read_states(m, &mut now)?;
            for i in 0..n {
                lo[i] = lo[i].min(now[i]);
                hi[i] = hi[i].max(now[i]);
            }
            self.read_monitor(m)?;
            trace.push(m.time - t0, &self.buf);
            Ok(())
        })?;
        Ok(BeatRun { trace, lo, hi, end: now })
    }
}

/// What a beat shows: the monitored trace, the states' range (lo, hi) and the states at its end.
struct BeatRun {
    trace: Trace,
    lo: Vec<f64>,
    hi: Vec<f64>,
    end: Vec<f64>,
}

/// Restarts the FMUs of the restartable states from `x` (the others go on), or, with `all`, every
/// FMU (in the stepping order).
fn restart_from(m: &mut Master, states: &[RestartState], x: &[f64], all: bool) -> Result<()> {
    let mut fmus: Vec<usize> = states.iter().map(|s| s.fmu).collect();
    fmus.dedup();
    if all {
        let order = m.system.order.clone();
        fmus.sort_by_key(|k| order.iter().position(|o| o == k));
        for k in order {
            if !fmus.contains(&k) {
                fmus.push(k);
            }
        }
    }
    for k in fmus {
        let values: Vec<(u32, f64)> = states.iter().zip(x).filter(|(s, _)| s.fmu == k).map(|(s, &v)| (s.param_vr, v)).collect();
        m.restart(k, &values)?;
    }
    Ok(())
}

/// The numbers of the serialised states of the FMUs `which` (`--periodic-whole-state`), one layout each.
fn snapshot(m: &mut Master, which: &[usize]) -> Result<Vec<super::statevec::Layout>> {
    which
        .iter()
        .map(|&k| {
            let bytes = m.instances[k].serialized_state()?;
            let md = &m.system.fmus[k].md;
            match super::statevec::decode(&md.model_identifier, &md.guid, &bytes) {
                Some(Ok(l)) => Ok(l),
                Some(Err(e)) => {
                    Err(CosimError::Config(format!("--periodic-whole-state: the state of {} cannot be read: {e}", m.system.names[k])))
                }
                None => Err(CosimError::Config(format!(
                    "--periodic-whole-state: {} ({}) is not an FMU of this crate: the master cannot read its state",
                    m.system.names[k], md.model_identifier
                ))),
            }
        })
        .collect()
}

fn numbers(layouts: &[super::statevec::Layout]) -> Vec<f64> {
    layouts.iter().flat_map(|l| l.values()).collect()
}

/// Runs `master` (not initialised yet) into its periodic steady state and leaves it there, marked
/// so that [`Master::run`] goes on from it (its rows count time from there).
///
/// The beat map: from the restartable states x at a beat start, the FMUs that hold them are
/// restarted from x (fresh instances, every setting, then x) while the others (the segment) go on
/// from where they are, and the system runs one period; G(x) are the states at its end. The first
/// beat starts from the system's own initial state (a normal initialisation). Anderson
/// acceleration on x scaled by each state's range over the first beat, depth `p.depth`, with a
/// restart (the plain step, which is plain time stepping: nothing restarted) when the residual
/// grows. Converged at max |G(x) - x| / scale < `p.tolerance`; then one plain beat more measures
/// what is left ([`PeriodicReport::beat_change`]).
pub fn find_periodic(master: &mut Master, p: &PeriodicOptions) -> Result<PeriodicReport> {
    let wall = Instant::now();
    if !(p.tolerance > 0.0) || !p.tolerance.is_finite() {
        return Err(CosimError::Config(format!("--periodic: the tolerance must be a positive number, is {}", p.tolerance)));
    }
    let period = match p.period {
        Some(t) => t,
        None => period_of(&master.system).ok_or_else(|| {
            CosimError::Config("--periodic needs the period: no FMU of the system has a Real parameter t_c; give it with --period T".into())
        })?,
    };
    if !(period > 0.0) || !period.is_finite() {
        return Err(CosimError::Config(format!("--period must be a positive number of seconds, is {period}")));
    }
    if p.max_beats < 2 {
        return Err(CosimError::Config(format!("--periodic-max-beats must be at least 2, is {}", p.max_beats)));
    }
    let states = restartable_states(&master.system, &p.states)?;
    let refs: Vec<String> = match &p.monitor {
        Some(list) => list.iter().flat_map(|s| s.split(',')).map(str::trim).filter(|s| !s.is_empty()).map(str::to_string).collect(),
        None => master.columns.clone(),
    };
    let (mut monitor, mut monitor_names) = (Vec::new(), Vec::new());
    for r in &refs {
        let (k, v) = master.system.lookup(r, "--periodic-monitor")?;
        if v.ty != VarType::Real {
            if p.monitor.is_some() {
                return Err(CosimError::Config(format!("--periodic-monitor: {r} is a {:?} variable; only Real ones are compared", v.ty)));
            }
            continue;
        }
        monitor.push((k, v.value_reference));
        monitor_names.push(r.clone());
    }
    let mut probe = Probe { buf: vec![0.0; monitor.len()], states, monitor, monitor_names };
    let n = probe.states.len();
    // the FMUs restarted at a beat start, and whether the others can be put back (saved FMU
    // states; an adaptive or iterative run uses the one save slot for its own steps)
    let mut restarted: Vec<usize> = probe.states.iter().map(|s| s.fmu).collect();
    restarted.dedup();
    let undoable = !p.restart_all
        && master.options().adaptive.is_none()
        && master.options().algorithm != super::master::Algorithm::Iterative
        && (0..master.instances.len()).all(|k| restarted.contains(&k) || master.system.fmus[k].md.can_get_and_set_fmu_state);

    master.set_open_ended();
    master.initialize()?;
    let mut x = vec![0.0; n];
    probe.read_states(master, &mut x)?;
    // --periodic-whole-state: the FMUs that go on, their numbers at the beat start
    let going_on = (0..master.instances.len()).filter(|k| !restarted.contains(k));
    let others: Vec<usize> = if p.restart_all || p.depth == 0 {
        Vec::new()
    } else if p.whole_state {
        going_on.collect()
    } else if p.whole_state_auto {
        going_on
            .filter(|&k| super::statevec::readable(&master.system.fmus[k].md.model_identifier, &master.system.fmus[k].md.guid))
            .collect()
    } else {
        Vec::new()
    };
    let mut y = numbers(&snapshot(master, &others)?);
    let mut acc = Anderson::new(p.depth);
    let (mut history, mut changes) = (Vec::new(), Vec::new());
    let mut failed = 0usize;
    let BeatRun { mut trace, lo, hi, end: mut g } = probe.beat(master, period)?;
    let mut layouts = snapshot(master, &others)?;
    let mut gy = numbers(&layouts);
    changes.push(f64::NAN);
    let mut evaluations = 1usize;
    let scales: Vec<f64> = (0..n)
        .map(|i| {
            let s = (hi[i] - lo[i]).max(1e-3 * hi[i].abs().max(lo[i].abs()));
            if s > 0.0 && s.is_finite() { s } else { 1.0 }
        })
        .collect();
    // the whole-state numbers: scaled by the largest magnitude of their run of adjacent numbers (a vector)
    let ny = gy.len();
    let mut yscale = vec![1.0; ny];
    let mut base = 0;
    for l in &layouts {
        for (s0, c) in l.groups() {
            let m = gy[base + s0..base + s0 + c].iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let m = if m > 0.0 && m.is_finite() { m } else { 1.0 };
            yscale[base + s0..base + s0 + c].iter_mut().for_each(|v| *v = m);
        }
        base += l.offsets.len();
    }

    loop {
        let mut worst = (0.0f64, 0usize);
        for i in 0..n {
            let r = ((g[i] - x[i]) / scales[i]).abs();
            let r = if r.is_nan() { f64::INFINITY } else { r };
            if r > worst.0 {
                worst = (r, i);
            }
        }
        let res = worst.0;
        history.push(res);
        log::info!(target: "cosim", "periodic: beat {evaluations}: residual {res:.3e} ({}), change {:.3e}", probe.states[worst.1].name, changes.last().copied().unwrap_or(f64::NAN));
        // converged: the states repeat, and so do the monitored variables (the segment's own slow
        // modes show only in these)
        let change = changes.last().copied().unwrap_or(f64::NAN);
        let distance = distance_to_periodic(&changes);
        if res < p.tolerance && (distance < p.tolerance || change < 1e-2 * p.tolerance) {
            let BeatRun { trace: check, end, .. } = probe.beat(master, period)?;
            let (change, j) = beat_change(&trace, &check);
            master.continue_from_here();
            return Ok(PeriodicReport {
                period,
                evaluations,
                wall: wall.elapsed(),
                residual: res,
                worst_state: probe.states[worst.1].name.clone(),
                history,
                changes,
                accelerated: acc.accelerated,
                restarts: acc.restarts,
                failed,
                states: probe.states.iter().zip(&end).map(|(s, &v)| (s.name.clone(), v)).collect(),
                scales,
                beat_change: change,
                beat_change_var: probe.monitor_names.get(j).cloned().unwrap_or_else(|| "-".into()),
                distance,
            });
        }
        if evaluations >= p.max_beats {
            return Err(CosimError::Config(format!(
                "--periodic: the periodic state was not found in {evaluations} beat-map evaluations (--periodic-max-beats): the residual of the states is {res:.3e} ({}) and the change of the monitored variables {change:.3e}, to be below the tolerance {:e}; residuals: {}; changes: {}",
                probe.states[worst.1].name,
                p.tolerance,
                history.iter().map(|r| format!("{r:.2e}")).collect::<Vec<_>>().join(", "),
                changes.iter().skip(1).map(|r| format!("{r:.2e}")).collect::<Vec<_>>().join(", ")
            )));
        }
        let same = gy.len() == ny && y.len() == ny;
        if !same {
            acc.reset();
        }
        // the numbers that moved by one period over the beat are clocks: not extrapolated
        let clock: Vec<bool> =
            if same { y.iter().zip(&gy).map(|(a, b)| ((b - a) - period).abs() <= 1e-9 * b.abs().max(1.0)).collect() } else { Vec::new() };
        let mut z: Vec<f64> = x.iter().zip(&scales).map(|(v, s)| v / s).collect();
        let mut gz: Vec<f64> = g.iter().zip(&scales).map(|(v, s)| v / s).collect();
        if same {
            z.extend(y.iter().zip(&yscale).zip(&clock).map(|((v, s), &c)| if c { 0.0 } else { v / s }));
            gz.extend(gy.iter().zip(&yscale).zip(&clock).map(|((v, s), &c)| if c { 0.0 } else { v / s }));
        }
        let all = acc.next(&z, &gz);
        let next: Vec<f64> = all[..n].iter().zip(&scales).map(|(v, s)| v * s).collect();
        let next_y: Vec<f64> = if same && all.len() > n {
            all[n..].iter().zip(&yscale).zip(gy.iter().zip(&clock)).map(|((v, s), (&gv, &c))| if c { gv } else { v * s }).collect()
        } else {
            gy.clone()
        };
        let moved_y = next_y.iter().zip(&gy).any(|(a, b)| (a - b).abs() > 1e-15 * b.abs());
        // the plain step continues as it is (plain time stepping); an accelerated one restarts.
        // An accelerated beat the system cannot take (a state the FMU refuses, a step it discards,
        // the coupling check) is undone when the FMUs that go on can save their state: the plain
        // beat instead, from where they were.
        let accelerate = p.restart_all || moved_y || next.iter().zip(&g).any(|(a, b)| (a - b).abs() > 1e-15 * b.abs());
        let (t, end) = if accelerate {
            let undo = if undoable { Some(master.save_except(&restarted)?) } else { None };
            let set_others = |master: &mut Master| -> Result<()> {
                if !moved_y {
                    return Ok(());
                }
                let mut base = 0;
                for (l, &k) in layouts.iter().zip(&others) {
                    let bytes = l.encode(&next_y[base..base + l.offsets.len()]).map_err(CosimError::Config)?;
                    master.instances[k].set_serialized_state(&bytes)?;
                    base += l.offsets.len();
                }
                master.refresh()
            };
            match set_others(master)
                .and_then(|()| restart_from(master, &probe.states, &next, p.restart_all))
                .and_then(|()| probe.beat(master, period))
            {
                Ok(BeatRun { trace: t, end, .. }) => {
                    x = next;
                    y = next_y;
                    (t, end)
                }
                Err(e) => {
                    let Some(saved) = undo else {
                        return Err(CosimError::Config(format!(
                            "--periodic: an accelerated beat (restarted from an extrapolated state) failed and cannot be undone here (an --adaptive or --algorithm iterative run, --periodic-restart-all, or an FMU without canGetAndSetFMUstate); --periodic-depth 0 takes plain beats: {e}"
                        )));
                    };
                    log::warn!(target: "cosim", "periodic: the accelerated beat failed ({e}); the plain beat instead");
                    failed += 1;
                    acc.reset();
                    master.restore_except(&saved, &restarted)?;
                    restart_from(master, &probe.states, &g, p.restart_all)?;
                    x = g.clone();
                    y = gy.clone();
                    let b = probe.beat(master, period)?;
                    (b.trace, b.end)
                }
            }
        } else {
            x = g.clone();
            y = gy.clone();
            let b = probe.beat(master, period)?;
            (b.trace, b.end)
        };
        changes.push(beat_change(&trace, &t).0);
        trace = t;
        g = end;
        layouts = snapshot(master, &others)?;
        gy = numbers(&layouts);
        evaluations += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x -> A x + b with A symmetric, eigenvalues from 0 to 0.95: the plain iteration needs
    /// log(1e-10)/log(0.95) ~ 450 steps to 1e-10; Anderson(4) far fewer (51).
    #[test]
    fn anderson_beats_the_plain_iteration_on_a_slow_linear_contraction() {
        let n = 12;
        // an orthogonal Q from a Householder reflection
        let v = DVector::from_fn(n, |i, _| 1.0 + i as f64 * 0.37);
        let q = DMatrix::identity(n, n) - 2.0 * &v * v.transpose() / v.norm_squared();
        let lam = DMatrix::from_diagonal(&DVector::from_fn(n, |i, _| 0.95 * (i as f64 / (n - 1) as f64)));
        let a = &q * lam * q.transpose();
        let b = DVector::from_fn(n, |i, _| (i as f64).sin());
        let fixed = (DMatrix::identity(n, n) - &a).lu().solve(&b).unwrap();
        let g = |x: &DVector<f64>| &a * x + &b;
        let solve = |depth: usize| {
            let mut acc = Anderson::new(depth);
            let mut x = DVector::zeros(n);
            for k in 1..=2000 {
                let gx = g(&x);
                if (&gx - &x).amax() < 1e-10 {
                    return (k, (x - &fixed).amax());
                }
                x = DVector::from_vec(acc.next(x.as_slice(), gx.as_slice()));
            }
            (usize::MAX, f64::NAN)
        };
        let (plain, e_plain) = solve(0);
        let (anderson, e_anderson) = solve(4);
        assert!(plain > 400 && plain < 600, "plain iterations: {plain}");
        eprintln!("plain {plain}, Anderson(4) {anderson}");
        // measured: 437 and 51 (depth 4 < the 12 distinct eigenvalues: not the n + 1 of depth n)
        assert!(anderson * 5 < plain, "Anderson(4) took {anderson} iterations, plain {plain}");
        assert!(e_plain < 1e-8 && e_anderson < 1e-8, "errors {e_plain:e} {e_anderson:e}");
    }

    #[test]
    fn the_distance_to_the_periodic_state_is_the_sum_of_the_remaining_changes() {
        // c_k = 0.9^k: the remaining changes 0.9^(k+1) + ... = c_k 0.9/0.1
        let c: Vec<f64> = (0..6).map(|k| 0.9f64.powi(k)).collect();
        let d = distance_to_periodic(&c);
        assert!((d - c[5] * 9.0).abs() < 1e-12 * d, "{d}");
        // not decaying, too few changes, NaN first entry skipped
        assert_eq!(distance_to_periodic(&[1.0, 0.5, 0.6]), f64::INFINITY);
        assert_eq!(distance_to_periodic(&[f64::NAN, 1.0, 0.5]), f64::INFINITY);
        assert!(distance_to_periodic(&[f64::NAN, 1.0, 0.5, 0.25]).is_finite());
    }

    #[test]
    fn anderson_depth_zero_is_the_plain_step() {
        let mut acc = Anderson::new(0);
        assert_eq!(acc.next(&[1.0, 2.0], &[0.5, 1.0]), vec![0.5, 1.0]);
        assert_eq!(acc.next(&[0.5, 1.0], &[0.25, 0.5]), vec![0.25, 0.5]);
        assert_eq!(acc.accelerated, 0);
    }
}
