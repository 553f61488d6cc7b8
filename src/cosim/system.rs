//! A co-simulation system: named FMUs, the connections between their variables, values to set, and
//! the order in which a Gauss-Seidel sweep steps them. Built from the command line and/or an SSP
//! `.ssd` file, with every name and unit checked before anything runs.

use std::path::PathBuf;
use std::sync::Arc;

use super::error::{CosimError, Result};
use super::fmu::Fmu;
use super::md::{Causality, ScalarVariable, VarType};
use super::ssd;

/// What the user asked for, before anything is loaded.
#[derive(Clone, Debug, Default)]
pub struct SystemSpec {
    /// (name, path) of each FMU, in the order given.
    pub fmus: Vec<(String, PathBuf)>,
    /// Explicit connections `A.x=B.y`, with where they came from (for messages).
    pub connections: Vec<(String, String, String)>,
    /// `NAME.var=value`, with where it came from.
    pub sets: Vec<(String, String)>,
    /// An explicit stepping order (FMU names), if given.
    pub order: Option<Vec<String>>,
    /// Inputs fed from a table file, `NAME.var=FILE.csv`, and the period of the tables (None:
    /// each held at its last value after its last time).
    pub inputs: Vec<String>,
    pub input_period: Option<f64>,
    /// Unpacked .ssp archives the FMU paths point into (kept until the FMUs are loaded).
    pub archives: Vec<std::sync::Arc<tempfile::TempDir>>,
}

impl SystemSpec {
    /// Adds the components, connections and parameter values of an SSP 1.0 `.ssd` file or `.ssp`
    /// archive (told apart by content: an archive is a zip). FMUs already named on the command line
    /// keep their path; the .ssd's parameter values come before the command line's `--set`, so the
    /// command line wins.
    pub fn add_ssd(&mut self, path: &std::path::Path) -> Result<()> {
        let s = if ssd::is_archive(path) {
            let (s, dir) = ssd::read_ssp(path)?;
            self.archives.push(std::sync::Arc::new(dir));
            s
        } else {
            ssd::read_ssd(path)?
        };
        let origin = format!("{}", path.display());
        for (name, p) in s.components {
            if !self.fmus.iter().any(|(n, _)| *n == name) {
                self.fmus.push((name, p));
            }
        }
        for (a, x, b, y) in s.connections {
            self.connections.push((format!("{a}.{x}"), format!("{b}.{y}"), origin.clone()));
        }
        let sets: Vec<(String, String)> = s.parameters.into_iter().map(|(c, n, v)| (format!("{c}.{n}={v}"), origin.clone())).collect();
        self.sets.splice(0..0, sets);
        Ok(())
    }
}

/// One resolved connection: output `from.from_vr` feeds input `to.to_vr`, both of type `ty` (Real,
/// Integer or Boolean).
#[derive(Clone, Debug)]
pub struct Connection {
    pub from: usize,
    pub from_var: String,
    pub from_vr: u32,
    pub to: usize,
    pub to_var: String,
    pub to_vr: u32,
    pub ty: VarType,
}

/// A value for `--set`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SetValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

#[derive(Clone, Debug)]
pub struct Setting {
    pub fmu: usize,
    pub var: String,
    pub vr: u32,
    pub value: SetValue,
}

#[derive(Clone)]
pub struct System {
    pub names: Vec<String>,
    pub fmus: Vec<Arc<Fmu>>,
    pub connections: Vec<Connection>,
    /// Gauss-Seidel order: indices into `names`.
    pub order: Vec<usize>,
    pub settings: Vec<Setting>,
    /// Inputs fed from table files (`--input`).
    pub signals: Vec<Signal>,
    /// Non-fatal problems (unconnected inputs), to print before running.
    pub warnings: Vec<String>,
}

/// A Real input fed from a table (t, value) in SI units: linear between the points, periodic with
/// `period` when given, else held at the first and last values outside the table.
#[derive(Clone, Debug)]
pub struct Signal {
    pub fmu: usize,
    pub var: String,
    pub vr: u32,
    /// (t, value in the variable's own unit)
    pub points: Vec<(f64, f64)>,
    pub period: Option<f64>,
}

impl Signal {
    /// The value at time t (the variable's unit).
    pub fn at(&self, t: f64) -> f64 {
        let pts = &self.points;
        let t = match self.period {
            Some(p) => pts[0].0 + (t - pts[0].0).rem_euclid(p),
            None => t,
        };
        let i = pts.partition_point(|q| q.0 <= t);
        if i == 0 {
            return pts[0].1;
        }
        if i == pts.len() {
            // after the last point: held, or (periodic) towards the first point one period on
            let last = pts[i - 1];
            return match self.period {
                Some(p) => {
                    let next = (pts[0].0 + p, pts[0].1);
                    last.1 + (t - last.0) / (next.0 - last.0) * (next.1 - last.1)
                }
                None => last.1,
            };
        }
        let (a, b) = (pts[i - 1], pts[i]);
        a.1 + (t - a.0) / (b.0 - a.0) * (b.1 - a.1)
    }
}

/// Splits `NAME.var` (the variable name may itself contain dots).
pub fn split_ref<'a>(s: &'a str, context: &str) -> Result<(&'a str, &'a str)> {
    match s.split_once('.') {
        Some((a, b)) if !a.is_empty() && !b.is_empty() => Ok((a.trim(), b.trim())),
        _ => Err(CosimError::Config(format!("{context}: `{s}` is not of the form NAME.variable"))),
    }
}

fn describe_vars(v: &[&ScalarVariable]) -> String {
    if v.is_empty() { "none".into() } else { v.iter().map(|v| v.name.as_str()).collect::<Vec<_>>().join(", ") }
}

impl System {
    fn index(&self, fmu: &str, context: &str) -> Result<usize> {
        self.names
            .iter()
            .position(|n| n == fmu)
            .ok_or_else(|| CosimError::Config(format!("{context}: unknown FMU `{fmu}`: the system has {}", self.names.join(", "))))
    }

    /// Looks up `NAME.var`, with a message that lists what exists when it does not.
    pub fn lookup(&self, reference: &str, context: &str) -> Result<(usize, &ScalarVariable)> {
        let (fmu, var) = split_ref(reference, context)?;
        let i = self.index(fmu, context)?;
        let md = &self.fmus[i].md;
        match md.variable(var) {
            Some(v) => Ok((i, v)),
            None => {
                let ins: Vec<&ScalarVariable> = md.with_causality(Causality::Input).collect();
                let outs: Vec<&ScalarVariable> = md.with_causality(Causality::Output).collect();
                let pars: Vec<&ScalarVariable> = md.with_causality(Causality::Parameter).collect();
                Err(CosimError::Config(format!(
                    "{context}: unknown variable `{reference}`: {fmu} ({}, {}) has no variable {var}; its inputs: {}; outputs: {}; parameters: {}",
                    md.model_identifier,
                    self.fmus[i].path.display(),
                    describe_vars(&ins),
                    describe_vars(&outs),
                    describe_vars(&pars)
                )))
            }
        }
    }

    /// Loads every FMU and resolves the spec; nothing is instantiated yet.
    pub fn build(spec: &SystemSpec) -> Result<System> {
        if spec.fmus.is_empty() {
            return Err(CosimError::Config("no FMUs given (NAME=PATH.fmu ...)".into()));
        }
        let mut names = Vec::new();
        let mut fmus = Vec::new();
        for (name, path) in &spec.fmus {
            if name.is_empty() || name.contains('.') || name.contains('=') || name.contains(',') {
                return Err(CosimError::Config(format!(
                    "`{name}` is not a usable FMU name (it must be non-empty, without '.', '=' or ',')"
                )));
            }
            if names.contains(name) {
                return Err(CosimError::Config(format!("the FMU name `{name}` is used twice")));
            }
            names.push(name.clone());
            fmus.push(Fmu::load(path)?);
        }
        let mut sys = System {
            names,
            fmus,
            connections: Vec::new(),
            order: Vec::new(),
            settings: Vec::new(),
            signals: Vec::new(),
            warnings: Vec::new(),
        };

        if spec.connections.is_empty() {
            sys.connect_by_name()?;
        } else {
            for (a, b, origin) in &spec.connections {
                sys.connect_explicit(a, b, origin)?;
            }
        }
        for (s, origin) in &spec.sets {
            sys.add_setting(s, origin)?;
        }
        for s in &spec.inputs {
            sys.add_signal(s, spec.input_period)?;
        }
        sys.order = sys.stepping_order(spec.order.as_deref())?;

        for (i, fmu) in sys.fmus.iter().enumerate() {
            for v in fmu.md.with_causality(Causality::Input) {
                if !sys.connections.iter().any(|c| c.to == i && c.to_var == v.name)
                    && !sys.signals.iter().any(|g| g.fmu == i && g.var == v.name)
                {
                    // Artery1D's inputs that its mode does not read: Q_in with the pressure inlet,
                    // p_u (the initial pressure only) with the flow inlet, Q_d with the Windkessel
                    // outlet; unconnected they are a log message, not a warning
                    let int_set = |var: &str| {
                        sys.settings
                            .iter()
                            .rev()
                            .find(|s| s.fmu == i && s.var == var)
                            .map(|s| matches!(s.value, SetValue::Integer(1)))
                            .unwrap_or(false)
                    };
                    let mode_input = fmu.md.guid == crate::fmus::artery1d::GUID
                        && match v.name.as_str() {
                            "Q_in" => !int_set("inlet"),
                            "p_u" => int_set("inlet"),
                            "Q_d" => int_set("outlet"),
                            _ => false,
                        };
                    let set = sys.settings.iter().rev().find(|s| s.fmu == i && s.var == v.name);
                    let value = match set {
                        Some(s) => format!("{:?} from --set", s.value),
                        None => format!("its start value {}", v.start.as_deref().unwrap_or("(none)")),
                    };
                    let msg = format!("input {}.{} is not connected: it keeps {value}", sys.names[i], v.name);
                    if mode_input {
                        log::info!("{msg} (not read in the unit's inlet/outlet mode)");
                    } else {
                        sys.warnings.push(msg);
                    }
                }
            }
        }
        Ok(sys)
    }

    fn check_pair(&self, from: usize, fv: &ScalarVariable, to: usize, tv: &ScalarVariable, context: &str) -> Result<()> {
        let (a, b) = (format!("{}.{}", self.names[from], fv.name), format!("{}.{}", self.names[to], tv.name));
        for (r, v) in [(&a, fv), (&b, tv)] {
            if !matches!(v.ty, VarType::Real | VarType::Integer | VarType::Boolean) {
                return Err(CosimError::Config(format!(
                    "{context}: {r} is a {} variable; only Real, Integer and Boolean variables can be connected",
                    v.ty.as_str()
                )));
            }
        }
        if fv.ty != tv.ty {
            return Err(CosimError::Config(format!(
                "{context}: type mismatch: {a} is {} but {b} is {}; a connection joins variables of the same type",
                fv.ty.as_str(),
                tv.ty.as_str()
            )));
        }
        let (mf, mt) = (&self.fmus[from].md, &self.fmus[to].md);
        if !mf.same_unit(fv.unit.as_deref(), mt, tv.unit.as_deref()) {
            return Err(CosimError::Config(format!(
                "{context}: unit mismatch: {a} is in {} but {b} is in {}",
                fv.unit.as_deref().unwrap_or("?"),
                tv.unit.as_deref().unwrap_or("?")
            )));
        }
        if let Some(c) = self.connections.iter().find(|c| c.to == to && c.to_var == tv.name) {
            return Err(CosimError::Config(format!(
                "{context}: input {b} already has a source ({}.{}); an input takes one connection",
                self.names[c.from], c.from_var
            )));
        }
        Ok(())
    }

    fn push(&mut self, from: usize, fv: &ScalarVariable, to: usize, tv: &ScalarVariable) {
        self.connections.push(Connection {
            from,
            from_var: fv.name.clone(),
            from_vr: fv.value_reference,
            to,
            to_var: tv.name.clone(),
            to_vr: tv.value_reference,
            ty: fv.ty,
        });
    }

    /// `A.x=B.y`: an output and an input, in either order.
    fn connect_explicit(&mut self, a: &str, b: &str, origin: &str) -> Result<()> {
        let context = format!("{origin} {a}={b}");
        let (ia, va) = self.lookup(a, &context)?;
        let (ib, vb) = self.lookup(b, &context)?;
        let (va, vb) = (va.clone(), vb.clone());
        let (from, fv, to, tv) = match (va.causality, vb.causality) {
            (Causality::Output, Causality::Input) => (ia, va, ib, vb),
            (Causality::Input, Causality::Output) => (ib, vb, ia, va),
            (Causality::Output, Causality::Output) => {
                return Err(CosimError::Config(format!(
                    "{context}: output connected to output: {a} and {b} are both outputs; a connection joins an output to an input"
                )));
            }
            (Causality::Input, Causality::Input) => {
                return Err(CosimError::Config(format!(
                    "{context}: input connected to input: {a} and {b} are both inputs; a connection joins an output to an input"
                )));
            }
            (ca, cb) => {
                let (r, c) = if !matches!(ca, Causality::Input | Causality::Output) { (a, ca) } else { (b, cb) };
                return Err(CosimError::Config(format!(
                    "{context}: {r} is a {} variable; only outputs and inputs can be connected (use --set for parameters)",
                    c.as_str()
                )));
            }
        };
        self.check_pair(from, &fv, to, &tv, &context)?;
        self.push(from, &fv, to, &tv);
        Ok(())
    }

    /// The default: each input takes the output of the same name of another FMU.
    fn connect_by_name(&mut self) -> Result<()> {
        for to in 0..self.fmus.len() {
            let inputs: Vec<ScalarVariable> = self.fmus[to].md.with_causality(Causality::Input).cloned().collect();
            for tv in inputs {
                let sources: Vec<(usize, ScalarVariable)> = (0..self.fmus.len())
                    .filter(|&f| f != to)
                    .filter_map(|f| self.fmus[f].md.variable(&tv.name).filter(|v| v.causality == Causality::Output).map(|v| (f, v.clone())))
                    .collect();
                match sources.len() {
                    0 => {}
                    1 => {
                        let (from, fv) = &sources[0];
                        let context = format!("connecting by name {}.{} -> {}.{}", self.names[*from], fv.name, self.names[to], tv.name);
                        self.check_pair(*from, fv, to, &tv, &context)?;
                        self.push(*from, fv, to, &tv);
                    }
                    _ => {
                        let list: Vec<String> = sources.iter().map(|(f, v)| format!("{}.{}", self.names[*f], v.name)).collect();
                        return Err(CosimError::Config(format!(
                            "input {}.{} matches outputs of several FMUs ({}): say which with --connect",
                            self.names[to],
                            tv.name,
                            list.join(", ")
                        )));
                    }
                }
            }
        }
        Ok(())
    }

    /// `--input NAME.var=FILE.csv`: a Real input of an FMU fed from a CSV table (a header line,
    /// then `time,value` rows in SI units, times increasing; the header of
    /// ../shared/benchmarks/ tables, `time_s,value`, for example). Refused: an unknown variable, one
    /// that is not a Real input, one that is connected too, a file that does not read, fewer than
    /// two rows, non-finite numbers, times that do not increase, a period shorter than the table.
    fn add_signal(&mut self, s: &str, period: Option<f64>) -> Result<()> {
        let context = format!("--input {s}");
        let Some((reference, path)) = s.split_once('=') else {
            return Err(CosimError::Config(format!("{context}: expected NAME.variable=FILE.csv")));
        };
        let (fmu, v) = self.lookup(reference.trim(), &context)?;
        if v.causality != Causality::Input || v.ty != VarType::Real {
            return Err(CosimError::Config(format!("{context}: {} is not a Real input", reference.trim())));
        }
        let (var, vr) = (v.name.clone(), v.value_reference);
        if self.connections.iter().any(|c| c.to == fmu && c.to_var == var) {
            return Err(CosimError::Config(format!("{context}: {} is connected to an output already", reference.trim())));
        }
        let (f, o) = self.fmus[fmu].md.to_si(v.unit.as_deref());
        let text = std::fs::read_to_string(path.trim()).map_err(|e| CosimError::Config(format!("{context}: {e}")))?;
        let mut points = Vec::new();
        for (n, line) in text.lines().enumerate().skip(1) {
            if line.trim().is_empty() {
                continue;
            }
            let mut it = line.split(',').map(|x| x.trim().parse::<f64>());
            match (it.next(), it.next()) {
                (Some(Ok(t)), Some(Ok(x))) if t.is_finite() && x.is_finite() => points.push((t, (x - o) / f)),
                _ => return Err(CosimError::Config(format!("{context}: line {}: expected two finite numbers time,value", n + 1))),
            }
        }
        if points.len() < 2 {
            return Err(CosimError::Config(format!("{context}: the table needs at least two rows")));
        }
        if let Some(w) = points.windows(2).position(|w| !(w[1].0 > w[0].0)) {
            return Err(CosimError::Config(format!("{context}: line {}: times must increase", w + 3)));
        }
        if let Some(p) = period {
            let span = points[points.len() - 1].0 - points[0].0;
            if !(p.is_finite() && p >= span * (1.0 - 1e-12)) {
                return Err(CosimError::Config(format!("--input-period {p}: must not be shorter than the table's span {span} s")));
            }
        }
        self.signals.push(Signal { fmu, var, vr, points, period });
        Ok(())
    }

    fn add_setting(&mut self, s: &str, origin: &str) -> Result<()> {
        let context = format!("{origin} {s}");
        let Some((reference, text)) = s.split_once('=') else {
            return Err(CosimError::Config(format!("{context}: expected NAME.variable=value")));
        };
        let (fmu, v) = self.lookup(reference.trim(), &context)?;
        let text = text.trim();
        if !matches!(v.causality, Causality::Parameter | Causality::Input) {
            return Err(CosimError::Config(format!(
                "{context}: {} is a{} {} variable and cannot be set; only parameters and inputs can",
                reference.trim(),
                if v.causality == Causality::Output { "n" } else { "" },
                v.causality.as_str()
            )));
        }
        let bad = |what: &str| CosimError::Config(format!("{context}: `{text}` is not {what} ({} is {})", reference.trim(), v.ty.as_str()));
        let value = match v.ty {
            VarType::Real => {
                let si = text.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| bad("a finite number"))?;
                // values are given in SI: convert to the variable's unit
                let (f, o) = self.fmus[fmu].md.to_si(v.unit.as_deref());
                SetValue::Real((si - o) / f)
            }
            VarType::Integer => {
                // accept 800 and 800.0 for an Integer
                let x = text.parse::<i64>().ok().or_else(|| text.parse::<f64>().ok().filter(|x| x.fract() == 0.0).map(|x| x as i64));
                SetValue::Integer(x.and_then(|x| i32::try_from(x).ok()).ok_or_else(|| bad("an integer"))?)
            }
            VarType::Boolean => SetValue::Boolean(match text {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => return Err(bad("a boolean (true, false, 1, 0)")),
            }),
            VarType::String | VarType::Enumeration => {
                return Err(CosimError::Config(format!("{context}: {} variables cannot be set by this master", v.ty.as_str())));
            }
        };
        let (var, vr) = (v.name.clone(), v.value_reference);
        self.settings.push(Setting { fmu, var, vr, value });
        Ok(())
    }

    /// Gauss-Seidel order: an explicit order if given; otherwise each FMU comes after the FMUs that
    /// feed it, and a cycle (the usual case: the two sides of a coupling feed each other) is broken
    /// by the order in which the FMUs were given. For `circulation=... artery=...` this is the
    /// paper's order: the 0D side first, then the 1D side with the new values.
    fn stepping_order(&self, explicit: Option<&[String]>) -> Result<Vec<usize>> {
        let n = self.names.len();
        if let Some(list) = explicit {
            let mut order = Vec::new();
            for name in list {
                let i = self.index(name, "--order")?;
                if order.contains(&i) {
                    return Err(CosimError::Config(format!("--order: {name} appears twice")));
                }
                order.push(i);
            }
            if order.len() != n {
                let missing: Vec<&str> = (0..n).filter(|i| !order.contains(i)).map(|i| self.names[i].as_str()).collect();
                return Err(CosimError::Config(format!("--order must list every FMU; missing: {}", missing.join(", "))));
            }
            return Ok(order);
        }
        let mut order: Vec<usize> = Vec::new();
        let mut remaining: Vec<usize> = (0..n).collect();
        while !remaining.is_empty() {
            let ready = remaining
                .iter()
                .position(|&r| self.connections.iter().filter(|c| c.to == r && c.from != r).all(|c| order.contains(&c.from)));
            let k = ready.unwrap_or(0);
            order.push(remaining.remove(k));
        }
        Ok(order)
    }
}
