//! FMI glue of the `Network1D` FMU: a tree of tube-law vessels with junctions and Windkessel outlets
//! ([`crate::network`]) as one co-simulation unit. The network is the JSON file compiled in (the
//! build's `NETWORK1D_FILE`, default the Boileau aortic bifurcation,
//! `scripts/benchmark/networks/aortic_bifurcation.json`): its vessels name the variables, so the
//! model description is generated from the file (`scripts/build-fmus.sh`; docs/benchmark.md).
//!
//! Variables (Real value references in this order):
//! - input `Q_in`: the root inflow (m^3/s), used with `inflow = 0`;
//! - outputs `NAME.P_in`, `NAME.P_mid`, `NAME.P_out`, `NAME.Q_in`, `NAME.Q_mid`, `NAME.Q_out`,
//!   `NAME.r_mid`, `NAME.r_out` for every vessel NAME (inlet, mid-length and outlet values);
//! - parameters `rho`, `mu`, `zeta`, `alpha`, `P_dia`, `dt`, then per vessel `NAME.L`, `NAME.r_d`,
//!   `NAME.E`, `NAME.h` and, at a Windkessel outlet, `NAME.R1`, `NAME.C`, `NAME.R2`, `NAME.p_out`;
//! - Integer parameters `inflow` (1, default: the file's inflow; 0: the input `Q_in`, held over a
//!   communication step) and `NAME.n_cells`.
//!
//! A communication step is a whole number of network steps `dt` (the network's fixed step); the
//! initial state is the benchmark's, P = P_dia, Q = 0.

use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use crate::fmi2::{Capabilities, Causality, CoSimModel, DefaultExperiment, LogEvent, ModelInfo, StepFailure, Value, Variability, Variable};
use crate::network::{Network, NetworkSpec};

/// The network compiled into this build.
pub const NETWORK_JSON: &str = include_str!(concat!(env!("OUT_DIR"), "/network1d.json"));

/// One Real variable of the layout.
#[derive(Clone, Copy, Debug)]
enum Slot {
    Input,
    Output(usize, usize),
    Common(usize),
    /// vessel, parameter (0 L, 1 r_d, 2 E, 3 h, 4 R1, 5 C, 6 R2, 7 p_out)
    Vessel(usize, usize),
}

const COMMON: [(&str, &str, &str); 6] = [
    ("rho", "kg/m3", "Blood density"),
    ("mu", "Pa.s", "Blood viscosity"),
    ("zeta", "1", "Velocity-profile order of the friction -2 (zeta + 2) pi mu U"),
    ("alpha", "1", "Momentum-flux coefficient, in [1, 4/3]"),
    ("P_dia", "Pa", "Diastolic pressure: the tube law's reference and the initial pressure"),
    ("dt", "s", "The network's time step (a communication step is a whole number of them)"),
];
const VESSEL: [(&str, &str, &str); 8] = [
    ("L", "m", "Length"),
    ("r_d", "m", "Radius at P_dia"),
    ("E", "Pa", "Young's modulus of the wall"),
    ("h", "m", "Wall thickness"),
    ("R1", "Pa.s/m3", "Outlet Windkessel: proximal resistance"),
    ("C", "m3/Pa", "Outlet Windkessel: compliance"),
    ("R2", "Pa.s/m3", "Outlet Windkessel: distal resistance"),
    ("p_out", "Pa", "Outlet Windkessel: outflow pressure"),
];
const SITE_UNITS: [&str; 8] = ["Pa", "Pa", "Pa", "m3/s", "m3/s", "m3/s", "m", "m"];
const SITE_TEXT: [&str; 8] = [
    "Pressure at the inlet",
    "Pressure at mid-length",
    "Pressure at the outlet",
    "Inlet flow (flux of the discrete mass balance)",
    "Flow pi R^2 u at mid-length",
    "Outlet flow",
    "Radius at mid-length",
    "Radius at the outlet",
];

struct Layout {
    spec: NetworkSpec,
    /// why the compiled-in file does not parse, if it does not (reported at initialisation)
    parse_error: Option<String>,
    slots: Vec<Slot>,
    info: ModelInfo,
}

fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}

fn layout() -> &'static Layout {
    static L: OnceLock<Layout> = OnceLock::new();
    L.get_or_init(|| {
        // a file that does not parse gives an FMU with no vessels whose initialisation reports the
        // parse error (NETWORK1D_FILE's message), so the importer learns why
        let (spec, parse_error) = match serde_json::from_str::<NetworkSpec>(NETWORK_JSON) {
            Ok(spec) => (spec, None),
            Err(e) => (
                NetworkSpec {
                    rho: 1060.0,
                    mu: 0.0,
                    zeta: 2.0,
                    alpha: 1.0,
                    p_dia: 0.0,
                    dt: 1e-3,
                    inflow: crate::network::Inflow::Gaussian { peak: 0.0, t0: 0.0, rate: 1.0 },
                    vessels: vec![],
                },
                Some(format!("the network file compiled into this FMU (NETWORK1D_FILE) does not parse: {e}")),
            ),
        };
        let mut slots = vec![Slot::Input];
        let mut vars = vec![Variable {
            name: "Q_in",
            value_reference: 0,
            causality: Causality::Input,
            variability: Variability::Continuous,
            start: Value::Real(0.0),
            has_start: true,
            unit: Some("m3/s"),
            display_unit: Some("ml/s"),
            description: "Root inflow, used with inflow = 0 (held over a communication step)",
            min: None,
            max: None,
        }];
        let real = |name: &'static str, causality, variability, start: f64, has_start, unit: &'static str, description: &'static str| Variable {
            name,
            value_reference: 0,
            causality,
            variability,
            start: Value::Real(start),
            has_start,
            unit: Some(unit),
            display_unit: None,
            description,
            min: None,
            max: None,
        };
        for (i, v) in spec.vessels.iter().enumerate() {
            for (k, site) in Network::SITES.iter().enumerate() {
                slots.push(Slot::Output(i, k));
                vars.push(real(leak(format!("{}.{site}", v.name)), Causality::Output, Variability::Continuous, 0.0, false, SITE_UNITS[k], SITE_TEXT[k]));
            }
        }
        let common = [spec.rho, spec.mu, spec.zeta, spec.alpha, spec.p_dia, spec.dt];
        for (k, (name, unit, text)) in COMMON.iter().enumerate() {
            slots.push(Slot::Common(k));
            vars.push(real(name, Causality::Parameter, Variability::Fixed, common[k], true, unit, text));
        }
        for (i, v) in spec.vessels.iter().enumerate() {
            let wk = v.windkessel;
            let values = [v.length, v.r_d, v.e, v.h, wk.map_or(0.0, |w| w.r1), wk.map_or(0.0, |w| w.c), wk.map_or(0.0, |w| w.r2), wk.map_or(0.0, |w| w.p_out)];
            let count = if wk.is_some() { 8 } else { 4 };
            for k in 0..count {
                let (name, unit, text) = VESSEL[k];
                slots.push(Slot::Vessel(i, k));
                vars.push(real(leak(format!("{}.{name}", v.name)), Causality::Parameter, Variability::Fixed, values[k], true, unit, text));
            }
        }
        for (vr, v) in vars.iter_mut().enumerate() {
            v.value_reference = vr as u32;
        }
        let int = |name: &'static str, vr: u32, start: i32, description: &'static str| Variable {
            name,
            value_reference: vr,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            start: Value::Integer(start),
            has_start: true,
            unit: None,
            display_unit: None,
            description,
            min: Some(0.0),
            max: None,
        };
        vars.push(int("inflow", 0, 1, "1: the network file's inflow; 0: the input Q_in"));
        for (i, v) in spec.vessels.iter().enumerate() {
            vars.push(int(leak(format!("{}.n_cells", v.name)), 1 + i as u32, v.n_cells as i32, "Number of grid cells of the vessel"));
        }
        let period = spec.inflow.period().unwrap_or(1.0);
        let guid = leak(format!("{{4e7a1d2c-0b1d-4c55-9a3e-{:012x}}}", u64::from(crc32fast::hash(NETWORK_JSON.as_bytes())) << 8));
        let info = ModelInfo {
            model_name: "Network1D",
            model_identifier: "Network1D",
            guid,
            description: "A tree of 1D vessels (tube law, friction, momentum-flux coefficient) with junctions (mass conserved, total pressure continuous), a prescribed root inflow and three-element Windkessel outlets, solved implicitly as one system",
            version: env!("CARGO_PKG_VERSION"),
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 30.0 * period, step_size: spec.dt, tolerance: None },
            variables: vars,
            capabilities: Capabilities::NONE,
        };
        Layout { spec, parse_error, slots, info }
    })
}

/// The FMU: the network file's values as set by the importer, and the network once initialised.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Network1D {
    pub spec: NetworkSpec,
    pub q_in: f64,
    pub inflow_from_file: i32,
    pub net: Option<Network>,
    #[serde(skip)]
    log: Vec<LogEvent>,
}

impl CoSimModel for Network1D {
    fn info() -> ModelInfo {
        layout().info.clone()
    }

    fn new() -> Self {
        Network1D { spec: layout().spec.clone(), q_in: 0.0, inflow_from_file: 1, net: None, log: Vec::new() }
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        let slot = *layout().slots.get(vr as usize).ok_or_else(|| format!("no Real variable with value reference {vr}"))?;
        Ok(match slot {
            Slot::Input => self.q_in,
            Slot::Output(i, k) => self.net.as_ref().ok_or("the network is not initialised")?.sites(i)[k],
            Slot::Common(k) => {
                let s = &self.spec;
                [s.rho, s.mu, s.zeta, s.alpha, s.p_dia, s.dt][k]
            }
            Slot::Vessel(i, k) => {
                let v = &self.spec.vessels[i];
                let w = v.windkessel.unwrap_or(crate::network::Windkessel { r1: 0.0, c: 0.0, r2: 0.0, p_out: 0.0 });
                [v.length, v.r_d, v.e, v.h, w.r1, w.c, w.r2, w.p_out][k]
            }
        })
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        let slot = *layout().slots.get(vr as usize).ok_or_else(|| format!("no Real variable with value reference {vr}"))?;
        match slot {
            Slot::Input => self.q_in = value,
            Slot::Output(..) => return Err(format!("value reference {vr} is an output")),
            Slot::Common(k) => {
                let s = &mut self.spec;
                *[&mut s.rho, &mut s.mu, &mut s.zeta, &mut s.alpha, &mut s.p_dia, &mut s.dt][k] = value;
            }
            Slot::Vessel(i, k) => {
                let v = &mut self.spec.vessels[i];
                match k {
                    0 => v.length = value,
                    1 => v.r_d = value,
                    2 => v.e = value,
                    3 => v.h = value,
                    _ => {
                        let w = v.windkessel.as_mut().ok_or("no Windkessel at this vessel")?;
                        *[&mut w.r1, &mut w.c, &mut w.r2, &mut w.p_out][k - 4] = value;
                    }
                }
            }
        }
        Ok(())
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        match vr {
            0 => Ok(self.inflow_from_file),
            _ => self
                .spec
                .vessels
                .get(vr as usize - 1)
                .map(|v| v.n_cells as i32)
                .ok_or_else(|| format!("no Integer variable with value reference {vr}")),
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), String> {
        match vr {
            0 => self.inflow_from_file = value,
            _ => {
                let v =
                    self.spec.vessels.get_mut(vr as usize - 1).ok_or_else(|| format!("no Integer variable with value reference {vr}"))?;
                if value < 4 {
                    return Err(format!("invalid parameter {}.n_cells: must be at least 4, is {value}", v.name));
                }
                v.n_cells = value as usize;
            }
        }
        Ok(())
    }

    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        if let Some(e) = &layout().parse_error {
            return Err(e.clone());
        }
        if !(self.inflow_from_file == 0 || self.inflow_from_file == 1) {
            return Err(format!(
                "invalid parameter inflow: must be 0 (the input Q_in) or 1 (the network file's inflow), is {}",
                self.inflow_from_file
            ));
        }
        let mut net = Network::new(self.spec.clone()).map_err(|e| e.to_string())?;
        net.time = start_time;
        self.net = Some(net);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure> {
        let from_file = self.inflow_from_file == 1;
        let q_in = self.q_in;
        let net = self.net.as_mut().ok_or_else(|| StepFailure::Error("the network is not initialised".into()))?;
        let dt = net.spec.dt;
        let m = (h / dt).round();
        if !(m >= 1.0 && (m * dt - h).abs() <= 1e-9 * h) {
            return Err(StepFailure::Error(format!(
                "the communication step {h} s is not a whole number of the network's steps dt = {dt} s"
            )));
        }
        net.time = t;
        net.inflow_override = if from_file { None } else { Some(q_in) };
        let before = net.clone();
        for _ in 0..m as usize {
            if let Err(e) = net.step() {
                // back to the communication point: the state the importer can go on from
                *net = before;
                return Err(StepFailure::Discard { last_good_time: t, message: e.to_string() });
            }
        }
        net.time = t + h;
        Ok(())
    }

    fn take_log(&mut self) -> Vec<LogEvent> {
        std::mem::take(&mut self.log)
    }

    fn terminate(&mut self) {
        if let Some(n) = &self.net {
            self.log.push(LogEvent::event(format!(
                "summary at t = {} s: {} steps, {} junction evaluations ({:.2} a step), {} junction Jacobians",
                n.time,
                n.steps,
                n.evals,
                n.evals as f64 / n.steps.max(1) as f64,
                n.jacobians
            )));
        }
    }
}
