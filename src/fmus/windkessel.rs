//! FMI glue of the `Windkessel` FMU: a drop-in replacement for the 0D side that presents the same
//! four variables as `Circulation0D` (outputs `p_u`, `Q_d`; inputs `Q_u`, `p_d`). The model, a
//! prescribed inlet pressure and a three-element Windkessel outlet, is [`crate::windkessel`].
//!
//! - The output `Q_d` uses the `p_d` of the last completed step (at initialisation: the start value
//!   of `p_d`), so no output depends directly on an input (`dependencies=""` is honest).
//! - The input `Q_u` does not act on the model; it is integrated into the diagnostic output `V_in`
//!   (the volume the partner reports having received).
//! - A step whose input `p_d` exceeds `p_d_max` (a plausibility limit) is refused with fmi2Discard,
//!   state kept at the step's start; bad parameters are refused at initialisation. With an input
//!   derivative the limit applies to p_d at both ends of the step.
//! - Input derivatives (fmi2SetRealInputDerivatives, [`InputSlopes`]): the step integrates p_d linear
//!   in time exactly and V_in the linear Q_u exactly. Output derivatives are exact: p_u' from the
//!   prescribed curve, P_c' from the ODE, Q_d' = (p_d' - P_c')/R_c with the p_d slope of the last
//!   step, Q_p' = P_c'/R_p, V_in' = Q_u.

use serde::{Deserialize, Serialize};

use crate::fmi2::table::{InputSpec, OutputSpec, ParamSpec, Tables, output, real_param};
use crate::fmi2::{Capabilities, CoSimModel, DefaultExperiment, ModelInfo, StepFailure};
use crate::fmus::InputSlopes;
use crate::units::MMHG;
use crate::windkessel::{WindkesselParams, WindkesselState};

pub const GUID: &str = "{cf16c1fe-c582-4bff-9f10-adf24e9f37eb}";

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

pub const OUTPUTS: &[OutputSpec<WindkesselState>] = &[
    output!(
        WindkesselState,
        |s| s.p_u(),
        "p_u",
        "Pa",
        MMHG_D,
        "Prescribed periodic inlet pressure: p_dia + (p_sys - p_dia) sin^2(pi t'/t_s) in systole, p_dia in diastole"
    ),
    output!(
        WindkesselState,
        |s| s.q_d(),
        "Q_d",
        "m3/s",
        MLS,
        "Flow into the Windkessel (p_d - P_c)/R_c, with p_d at the end of the last step"
    ),
    output!(WindkesselState, |s| s.p_c, "P_c", "Pa", MMHG_D, "Pressure of the Windkessel compliance C"),
    output!(WindkesselState, |s| s.q_p(), "Q_p", "m3/s", MLS, "Peripheral flow (P_c - p_out)/R_p"),
    output!(WindkesselState, |s| s.v_in, "V_in", "m3", Some("ml"), "Time integral of the input Q_u since the start (diagnostic)"),
];

pub const PARAMS: &[ParamSpec<WindkesselParams>] = &[
    real_param!(WindkesselParams, |s| s.p_sys, "p_sys", "Pa", MMHG_D, "Peak (systolic) inlet pressure"),
    real_param!(WindkesselParams, |s| s.p_dia, "p_dia", "Pa", MMHG_D, "Diastolic inlet pressure"),
    real_param!(WindkesselParams, |s| s.t_s, "t_s", "s", None, "Duration of the systolic pulse"),
    real_param!(WindkesselParams, |s| s.t_c, "t_c", "s", None, "Period of the inlet pressure (cardiac cycle)"),
    real_param!(WindkesselParams, |s| s.r_c, "R_c", "Pa.s/m3", Some("mmHg.s/ml"), "Characteristic resistance of the Windkessel"),
    real_param!(WindkesselParams, |s| s.c, "C", "m3/Pa", Some("ml/mmHg"), "Compliance of the Windkessel"),
    real_param!(WindkesselParams, |s| s.r_p, "R_p", "Pa.s/m3", Some("mmHg.s/ml"), "Peripheral resistance of the Windkessel"),
    real_param!(WindkesselParams, |s| s.p_out, "p_out", "Pa", MMHG_D, "Pressure downstream of R_p (venous)"),
    real_param!(WindkesselParams, |s| s.p_c0, "P_c0", "Pa", MMHG_D, "Initial pressure of the compliance C"),
    real_param!(
        WindkesselParams,
        |s| s.p_d_max,
        "p_d_max",
        "Pa",
        MMHG_D,
        "Plausibility limit: a step with input p_d above it is refused (fmi2Discard)"
    ),
];

/// Every variable of the FMU.
pub const TABLES: Tables<WindkesselParams, WindkesselState> =
    Tables { inputs: INPUTS, outputs: OUTPUTS, reals: PARAMS, ints: &[], bools: &[] };

/// The FMU: parameters and inputs as set by the importer, and the state once initialised.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Windkessel {
    pub params: WindkesselParams,
    pub inputs: [f64; 2],
    pub state: Option<WindkesselState>,
    /// The input derivatives (fmi2SetRealInputDerivatives).
    pub slopes: InputSlopes,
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
            variables: TABLES.variables(&input_starts(&defaults), &defaults),
            capabilities: Capabilities::FIRST_ORDER,
        }
    }

    fn new() -> Self {
        let params = WindkesselParams::default();
        Windkessel { inputs: input_starts(&params), params, state: None, slopes: InputSlopes::default() }
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        TABLES.get_real(vr, &self.inputs, self.state.as_ref(), &self.params)
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        TABLES.set_real(vr, value, &mut self.inputs, &mut self.params)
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
        let [q_u, p_d_start] = self.inputs;
        let [dq_u, dp_d] = self.slopes.next();
        let s = self.state.as_mut().ok_or_else(|| StepFailure::Error("the model is not initialised".into()))?;
        // the larger of the two ends (the only end without a derivative)
        let p_d = p_d_start.max(p_d_start + dp_d * h);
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
        if self.slopes.any_pending() {
            s.advance_linear(h, q_u, dq_u, p_d_start, dp_d);
        } else {
            s.advance(h, q_u, p_d_start);
        }
        self.slopes.complete_step(&mut self.inputs, h);
        Ok(())
    }

    fn set_input_derivative(&mut self, vr: u32, value: f64) -> Result<(), String> {
        self.slopes.set(vr, INPUTS.len(), value)
    }

    fn get_output_derivative(&mut self, vr: u32) -> Result<f64, String> {
        let i = TABLES.output_index(vr)?;
        let s = self.state.as_ref().ok_or("the model is not initialised")?;
        let p = &s.params;
        let dp_c = s.p_c_rate();
        Ok(match OUTPUTS[i].name {
            "p_u" => p.inlet_pressure_rate(s.t),
            "Q_d" => (self.slopes.current()[1] - dp_c) / p.r_c,
            "P_c" => dp_c,
            "Q_p" => dp_c / p.r_p,
            "V_in" => self.inputs[0],
            other => return Err(format!("no derivative for the output {other}")),
        })
    }
}
