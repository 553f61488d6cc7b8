//! FMI glue and model of the `Windkessel` FMU: a drop-in replacement for the 0D side that presents
//! the same four variables as `Circulation0D` (outputs `p_u`, `Q_d`; inputs `Q_u`, `p_d`).
//!
//! - Inlet: a prescribed periodic pressure (period `t_c`, systole `t_s`, `t' = t mod t_c`):
//!   `p_u(t) = p_dia + (p_sys - p_dia) sin^2(pi t'/t_s)` for `t' < t_s`, `p_u(t) = p_dia` in diastole.
//!   The curve and its first derivative are continuous (the sin^2 pulse starts and ends with zero
//!   slope at `p_dia`), so a partner FMU sees no jumps.
//! - Outlet: a three-element Windkessel (Westerhof; the paper's reference [11]) driven by the
//!   segment's outlet pressure `p_d`: characteristic resistance `R_c` in series with the parallel
//!   compliance `C` and peripheral resistance `R_p` draining to `p_out`:
//!   `Q_d = (p_d - P_c)/R_c`, `C dP_c/dt = Q_d - (P_c - p_out)/R_p`.
//!   With `p_d` held over a communication step (FMI inputs are piecewise constant) the ODE is linear
//!   with constant coefficients and is integrated exactly:
//!   `P_c(t+h) = P_inf + (P_c(t) - P_inf) exp(-h/tau)`,
//!   `P_inf = (p_d/R_c + p_out/R_p)/(1/R_c + 1/R_p)`, `tau = C R_c R_p/(R_c + R_p)`.
//! - The output `Q_d` uses the `p_d` of the last completed step (at initialisation: the start value
//!   of `p_d`), so no output depends directly on an input (`dependencies=""` is honest).
//! - The input `Q_u` does not act on the model; it is integrated into the diagnostic output `V_in`
//!   (the volume the partner reports having received).
//! - A step whose input `p_d` exceeds `p_d_max` (a plausibility limit) is refused with fmi2Discard,
//!   state kept at the step's start; bad parameters are refused at initialisation.

use serde::{Deserialize, Serialize};

use crate::fmi2::table::{self, InputSpec, OutputSpec, ParamSpec};
use crate::fmi2::units::{ML, MMHG};
use crate::fmi2::{CoSimModel, DefaultExperiment, ModelInfo, StepFailure};

pub const GUID: &str = "{cf16c1fe-c582-4bff-9f10-adf24e9f37eb}";

/// 1 mmHg.s/ml in Pa.s/m^3.
const MMHG_S_PER_ML: f64 = MMHG / ML;

/// Parameters (SI).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WindkesselParams {
    pub p_sys: f64,
    pub p_dia: f64,
    pub t_s: f64,
    pub t_c: f64,
    pub r_c: f64,
    pub c: f64,
    pub r_p: f64,
    pub p_out: f64,
    pub p_c0: f64,
    pub p_d_max: f64,
}

impl Default for WindkesselParams {
    /// Typical adult values (Westerhof et al., "The arterial Windkessel", Med Biol Eng Comput 2009):
    /// 120/80 mmHg, t_c = 0.8 s with systole 0.3 s as in the Circulation0D FMU; R_c = 0.05,
    /// R_p = 1.05 mmHg.s/ml (total ~ 1.1 mmHg.s/ml: mean 93 mmHg over ~ 5 l/min), C = 1.5 ml/mmHg.
    /// P_c0 = p_dia: a segment initialised at rest at the inlet pressure p_u(0) = p_dia has its
    /// outlet at p_dia too, so the run starts without flow through R_c.
    fn default() -> Self {
        WindkesselParams {
            p_sys: 120.0 * MMHG,
            p_dia: 80.0 * MMHG,
            t_s: 0.3,
            t_c: 0.8,
            r_c: 0.05 * MMHG_S_PER_ML,
            c: 1.5 * ML / MMHG,
            r_p: 1.05 * MMHG_S_PER_ML,
            p_out: 0.0,
            p_c0: 80.0 * MMHG,
            p_d_max: 400.0 * MMHG,
        }
    }
}

impl WindkesselParams {
    /// Refuses parameters the model cannot run with, naming the variable.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [("t_s", self.t_s), ("t_c", self.t_c), ("R_c", self.r_c), ("C", self.c), ("R_p", self.r_p)];
        for (name, v) in positive {
            if !(v > 0.0) {
                return Err(format!("invalid parameter {name}: must be > 0, is {v}"));
            }
        }
        if self.t_s > self.t_c {
            return Err(format!("invalid parameter t_s: systole ({} s) longer than the period t_c ({} s)", self.t_s, self.t_c));
        }
        if self.p_sys < self.p_dia {
            return Err(format!("invalid parameter p_sys: {} Pa is below p_dia = {} Pa", self.p_sys, self.p_dia));
        }
        Ok(())
    }

    /// The prescribed inlet pressure at time `t`.
    pub fn inlet_pressure(&self, t: f64) -> f64 {
        let tp = t.rem_euclid(self.t_c);
        if tp < self.t_s {
            let s = (std::f64::consts::PI * tp / self.t_s).sin();
            self.p_dia + (self.p_sys - self.p_dia) * s * s
        } else {
            self.p_dia
        }
    }
}

/// The model state: capacitor pressure, received volume, the outlet pressure of the last step.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WindkesselState {
    pub params: WindkesselParams,
    pub t: f64,
    pub p_c: f64,
    pub v_in: f64,
    pub p_d_last: f64,
}

impl WindkesselState {
    pub fn p_u(&self) -> f64 {
        self.params.inlet_pressure(self.t)
    }
    pub fn q_d(&self) -> f64 {
        (self.p_d_last - self.p_c) / self.params.r_c
    }
    pub fn q_p(&self) -> f64 {
        (self.p_c - self.params.p_out) / self.params.r_p
    }

    /// Advances from `self.t` by `h` with the outlet pressure `p_d` and the inlet flow `q_u` held.
    pub fn advance(&mut self, h: f64, q_u: f64, p_d: f64) {
        let p = &self.params;
        let g = 1.0 / p.r_c + 1.0 / p.r_p;
        let p_inf = (p_d / p.r_c + p.p_out / p.r_p) / g;
        let tau = p.c / g;
        self.p_c = p_inf + (self.p_c - p_inf) * (-h / tau).exp();
        self.v_in += q_u * h;
        self.p_d_last = p_d;
        self.t += h;
    }
}

const MMHG_D: Option<&str> = Some("mmHg");
const MLS: Option<&str> = Some("ml/s");

pub const INPUTS: &[InputSpec] = &[
    InputSpec {
        name: "Q_u",
        unit: "m3/s",
        display: MLS,
        description: "Inlet flow reported by the partner (not used by the model; integrated into V_in)",
    },
    InputSpec {
        name: "p_d",
        unit: "Pa",
        display: MMHG_D,
        description: "Outlet pressure of the partner, driving the three-element Windkessel",
    },
];

macro_rules! out {
    ($name:literal, $m:expr, $unit:literal, $disp:expr, $desc:literal) => {
        OutputSpec::<WindkesselState> { name: $name, unit: $unit, display: $disp, description: $desc, get: $m }
    };
}

pub const OUTPUTS: &[OutputSpec<WindkesselState>] = &[
    out!(
        "p_u",
        |s| s.p_u(),
        "Pa",
        MMHG_D,
        "Prescribed periodic inlet pressure: p_dia + (p_sys - p_dia) sin^2(pi t'/t_s) in systole, p_dia in diastole"
    ),
    out!("Q_d", |s| s.q_d(), "m3/s", MLS, "Flow into the Windkessel (p_d - P_c)/R_c, with the p_d of the last step"),
    out!("P_c", |s| s.p_c, "Pa", MMHG_D, "Pressure of the Windkessel compliance C"),
    out!("Q_p", |s| s.q_p(), "m3/s", MLS, "Peripheral flow (P_c - p_out)/R_p"),
    out!("V_in", |s| s.v_in, "m3", Some("ml"), "Time integral of the input Q_u since the start (diagnostic)"),
];

macro_rules! p {
    ($name:literal, $field:ident, $unit:literal, $disp:expr, $desc:literal) => {
        ParamSpec::<WindkesselParams> {
            name: $name,
            unit: $unit,
            display: $disp,
            description: $desc,
            get: |s| s.$field,
            set: |s, v| s.$field = v,
        }
    };
}

pub const PARAMS: &[ParamSpec<WindkesselParams>] = &[
    p!("p_sys", p_sys, "Pa", MMHG_D, "Peak (systolic) inlet pressure"),
    p!("p_dia", p_dia, "Pa", MMHG_D, "Diastolic inlet pressure"),
    p!("t_s", t_s, "s", None, "Duration of the systolic pulse"),
    p!("t_c", t_c, "s", None, "Period of the inlet pressure (cardiac cycle)"),
    p!("R_c", r_c, "Pa.s/m3", Some("mmHg.s/ml"), "Characteristic resistance of the Windkessel"),
    p!("C", c, "m3/Pa", Some("ml/mmHg"), "Compliance of the Windkessel"),
    p!("R_p", r_p, "Pa.s/m3", Some("mmHg.s/ml"), "Peripheral resistance of the Windkessel"),
    p!("p_out", p_out, "Pa", MMHG_D, "Pressure downstream of R_p (venous)"),
    p!("P_c0", p_c0, "Pa", MMHG_D, "Initial pressure of the compliance C"),
    p!("p_d_max", p_d_max, "Pa", MMHG_D, "Plausibility limit: a step with input p_d above it is refused (fmi2Discard)"),
];

/// The FMU: parameters and inputs as set by the importer, and the state once initialised.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Windkessel {
    pub params: WindkesselParams,
    pub inputs: [f64; 2],
    pub state: Option<WindkesselState>,
}

fn input_starts(p: &WindkesselParams) -> [f64; 2] {
    // No flow at the start: the outlet pressure equals the compliance pressure.
    [0.0, p.p_c0]
}

impl CoSimModel for Windkessel {
    fn info() -> ModelInfo {
        let defaults = WindkesselParams::default();
        ModelInfo {
            model_name: "Windkessel",
            model_identifier: "Windkessel",
            guid: GUID,
            description: "Prescribed periodic inlet pressure and three-element Windkessel outlet: a drop-in replacement for the Circulation0D side",
            version: env!("CARGO_PKG_VERSION"),
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 10.0 * defaults.t_c, step_size: 1e-3, tolerance: None },
            variables: table::variables(INPUTS, &input_starts(&defaults), OUTPUTS, PARAMS, &[], &defaults),
        }
    }

    fn new() -> Self {
        let params = WindkesselParams::default();
        Windkessel { inputs: input_starts(&params), params, state: None }
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        table::get_real(vr, &self.inputs, OUTPUTS, self.state.as_ref(), PARAMS, &self.params)
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        table::set_real(vr, value, &mut self.inputs, OUTPUTS.len(), PARAMS, &mut self.params)
    }

    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        self.params.validate()?;
        self.state = Some(WindkesselState {
            params: self.params.clone(),
            t: start_time,
            p_c: self.params.p_c0,
            v_in: 0.0,
            p_d_last: self.inputs[1],
        });
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure> {
        let [q_u, p_d] = self.inputs;
        let s = self.state.as_mut().ok_or_else(|| StepFailure::Error("the model is not initialised".into()))?;
        if p_d > s.params.p_d_max {
            return Err(StepFailure::Discard {
                last_good_time: t,
                message: format!(
                    "input p_d = {p_d} Pa ({:.1} mmHg) is above the plausibility limit p_d_max = {} Pa ({:.1} mmHg)",
                    p_d / MMHG,
                    s.params.p_d_max,
                    s.params.p_d_max / MMHG
                ),
            });
        }
        s.t = t;
        s.advance(h, q_u, p_d);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inlet_pressure_is_periodic_and_continuous() {
        let p = WindkesselParams::default();
        assert!((p.inlet_pressure(0.0) - p.p_dia).abs() < 1e-9);
        assert!((p.inlet_pressure(p.t_s / 2.0) - p.p_sys).abs() < 1e-9);
        assert!((p.inlet_pressure(p.t_s - 1e-12) - p.p_dia).abs() < 1e-6);
        assert!((p.inlet_pressure(0.1234) - p.inlet_pressure(0.1234 + 3.0 * p.t_c)).abs() < 1e-6);
    }

    #[test]
    fn exact_integration_matches_fine_explicit_steps_and_steady_state() {
        let p = WindkesselParams::default();
        let mut a = WindkesselState { params: p.clone(), t: 0.0, p_c: p.p_c0, v_in: 0.0, p_d_last: p.p_c0 };
        let mut b = a.clone();
        let p_d = 100.0 * MMHG;
        a.advance(0.5, 0.0, p_d);
        // forward Euler with a tiny step on C dP/dt = (p_d - P)/R_c - (P - p_out)/R_p
        let n = 500_000;
        let dt = 0.5 / n as f64;
        for _ in 0..n {
            let d = ((p_d - b.p_c) / p.r_c - (b.p_c - p.p_out) / p.r_p) / p.c;
            b.p_c += dt * d;
        }
        assert!((a.p_c - b.p_c).abs() / a.p_c < 1e-5, "{} vs {}", a.p_c, b.p_c);
        // long run: flow through R_c equals flow through R_p
        a.advance(100.0, 0.0, p_d);
        let q_c = (p_d - a.p_c) / p.r_c;
        assert!((q_c - a.q_p()).abs() < 1e-12 * q_c.abs().max(1e-9));
    }
}
