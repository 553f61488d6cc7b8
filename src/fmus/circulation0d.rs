//! FMI glue of the `Circulation0D` FMU: the closed-loop lumped circulation of
//! [`crate::circulation`] with its variables, SI units and display units.
//!
//! Coupled mode (`coupled` = true, the default): inputs `Q_u` (inlet flow of the 1D segment) and
//! `p_d` (its outlet pressure) enter (5.1)-(5.2); outputs `p_u` = x3 and `Q_d` = x4 go to the segment.
//! Standalone (`coupled` = false): the original C2 and L2 equations, inputs ignored.

use serde::{Deserialize, Serialize};

use crate::circulation::{Circulation, CirculationError, CirculationParams};
use crate::fmi2::table::{self, BoolParamSpec, InputSpec, OutputSpec, ParamSpec};
use crate::fmi2::{CoSimModel, DefaultExperiment, ModelInfo, StepFailure};

/// Parameters of the FMU: the model's own plus the coupling switch.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Settings {
    pub params: CirculationParams,
    pub coupled: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings { params: CirculationParams::default(), coupled: true }
    }
}

pub const GUID: &str = "{2b9e6c3f-5d41-4a8e-9c17-0d5e3a7c1001}";

macro_rules! p {
    ($name:literal, $field:ident, $unit:literal, $disp:expr, $desc:literal) => {
        ParamSpec::<Settings> {
            name: $name,
            unit: $unit,
            display: $disp,
            description: $desc,
            get: |s| s.params.$field,
            set: |s, v| s.params.$field = v,
        }
    };
}
macro_rules! x0 {
    ($name:literal, $i:literal, $unit:literal, $disp:expr, $desc:literal) => {
        ParamSpec::<Settings> {
            name: $name,
            unit: $unit,
            display: $disp,
            description: $desc,
            get: |s| s.params.x0[$i],
            set: |s, v| s.params.x0[$i] = v,
        }
    };
}
macro_rules! out {
    ($name:literal, $m:ident, $unit:literal, $disp:expr, $desc:literal) => {
        OutputSpec::<Circulation> { name: $name, unit: $unit, display: $disp, description: $desc, get: |c| c.$m() }
    };
}

const MMHG: Option<&str> = Some("mmHg");
const ML: Option<&str> = Some("ml");
const MLS: Option<&str> = Some("ml/s");
const RES: Option<&str> = Some("mmHg.s/ml");
const CMP: Option<&str> = Some("ml/mmHg");
const IND: Option<&str> = Some("mmHg.s2/ml");
const ELA: Option<&str> = Some("mmHg/ml");

pub const INPUTS: &[InputSpec] = &[
    InputSpec { name: "Q_u", unit: "m3/s", display: MLS, description: "Inlet flow of the 1D segment (coupled mode, eq. 5.1)" },
    InputSpec { name: "p_d", unit: "Pa", display: MMHG, description: "Outlet pressure of the 1D segment (coupled mode, eq. 5.2)" },
];

pub const OUTPUTS: &[OutputSpec<Circulation>] = &[
    out!("p_u", p_u, "Pa", MMHG, "Thoracic aortic pressure x3, inlet pressure of the 1D segment"),
    out!("Q_d", q_d, "m3/s", MLS, "Flow x4 through L2, outlet flow of the 1D segment"),
    out!("p_ao", p_ao, "Pa", MMHG, "Aortic root pressure x1"),
    out!("p_lv", p_lv, "Pa", MMHG, "Left ventricular pressure (4.3)"),
    out!("V_lv", v_lv, "m3", ML, "Left ventricular volume x12"),
    out!("p_rv", p_rv, "Pa", MMHG, "Right ventricular pressure (4.3)"),
    out!("V_rv", v_rv, "m3", ML, "Right ventricular volume x6"),
    out!("p_sv", p_sv, "Pa", MMHG, "Systemic venous pressure x5"),
    out!("p_pa", p_pa, "Pa", MMHG, "Pulmonary arterial pressure x7"),
    out!("p_pv", p_pv, "Pa", MMHG, "Pulmonary venous pressure x11"),
    out!("Q_ao", q_ao, "m3/s", MLS, "Aortic valve flow"),
    out!("Q_mv", q_mv, "m3/s", MLS, "Mitral valve flow"),
    out!("V_total", v_total, "m3", ML, "Blood volume C1 x1 + C2 x3 + C3 x5 + C4 x7 + C5 x9 + C6 x11 + x6 + x12 (invariant standalone)"),
];

pub const PARAMS: &[ParamSpec<Settings>] = &[
    p!("R1", r1, "Pa.s/m3", RES, "Aortic root (characteristic) resistance, with R_l in series after the aortic valve"),
    p!("R2", r2, "Pa.s/m3", RES, "Resistance of the proximal aorta (with L1)"),
    p!("R3", r3, "Pa.s/m3", RES, "Systemic peripheral resistance (with L2)"),
    p!("R4", r4, "Pa.s/m3", RES, "Tricuspid valve resistance"),
    p!("R5", r5, "Pa.s/m3", RES, "Pulmonary valve resistance, with R_r"),
    p!("R6", r6, "Pa.s/m3", RES, "Pulmonary arterial resistance (with L3)"),
    p!("R7", r7, "Pa.s/m3", RES, "Pulmonary peripheral resistance (with L4)"),
    p!("R8", r8, "Pa.s/m3", RES, "Mitral valve resistance"),
    p!("R_l", r_l, "Pa.s/m3", RES, "Left ventricular internal (ejection) resistance R in (4.3)"),
    p!("R_r", r_r, "Pa.s/m3", RES, "Right ventricular internal (ejection) resistance"),
    p!("C1", c1, "m3/Pa", CMP, "Aortic root compliance"),
    p!("C2", c2, "m3/Pa", CMP, "Thoracic aorta compliance"),
    p!("C3", c3, "m3/Pa", CMP, "Systemic venous compliance"),
    p!("C4", c4, "m3/Pa", CMP, "Pulmonary arterial compliance"),
    p!("C5", c5, "m3/Pa", CMP, "Pulmonary capillary compliance"),
    p!("C6", c6, "m3/Pa", CMP, "Pulmonary venous compliance"),
    p!("L1", l1, "Pa.s2/m3", IND, "Inertance of the proximal aorta"),
    p!("L2", l2, "Pa.s2/m3", IND, "Inertance of the systemic arteries"),
    p!("L3", l3, "Pa.s2/m3", IND, "Inertance of the pulmonary arteries"),
    p!("L4", l4, "Pa.s2/m3", IND, "Inertance of the pulmonary circulation"),
    p!("U0_l", u0_l, "Pa", MMHG, "Left ventricular isovolumic pressure amplitude U0 (4.3)"),
    p!("Es_l", es_l, "Pa/m3", ELA, "Left ventricular systolic elastance increment Es"),
    p!("Ed_l", ed_l, "Pa/m3", ELA, "Left ventricular diastolic elastance Ed"),
    p!("V0_l", v0_l, "m3", ML, "Left ventricular reference volume V0"),
    p!("U0_r", u0_r, "Pa", MMHG, "Right ventricular isovolumic pressure amplitude U0"),
    p!("Es_r", es_r, "Pa/m3", ELA, "Right ventricular systolic elastance increment Es"),
    p!("Ed_r", ed_r, "Pa/m3", ELA, "Right ventricular diastolic elastance Ed"),
    p!("V0_r", v0_r, "m3", ML, "Right ventricular reference volume V0"),
    p!("t_s", t_s, "s", None, "Duration of systole"),
    p!("t_c", t_c, "s", None, "Cardiac period"),
    p!("dt_max", dt_max, "s", Some("ms"), "Largest internal integration step"),
    x0!("x1_0", 0, "Pa", MMHG, "Initial aortic root pressure x1(0)"),
    x0!("x2_0", 1, "m3/s", MLS, "Initial flow x2(0) through L1"),
    x0!("x3_0", 2, "Pa", MMHG, "Initial thoracic aortic pressure x3(0)"),
    x0!("x4_0", 3, "m3/s", MLS, "Initial flow x4(0) through L2"),
    x0!("x5_0", 4, "Pa", MMHG, "Initial systemic venous pressure x5(0)"),
    x0!("x6_0", 5, "m3", ML, "Initial right ventricular volume x6(0)"),
    x0!("x7_0", 6, "Pa", MMHG, "Initial pulmonary arterial pressure x7(0)"),
    x0!("x8_0", 7, "m3/s", MLS, "Initial flow x8(0) through L3"),
    x0!("x9_0", 8, "Pa", MMHG, "Initial pulmonary capillary pressure x9(0)"),
    x0!("x10_0", 9, "m3/s", MLS, "Initial flow x10(0) through L4"),
    x0!("x11_0", 10, "Pa", MMHG, "Initial pulmonary venous pressure x11(0)"),
    x0!("x12_0", 11, "m3", ML, "Initial left ventricular volume x12(0)"),
];

pub const BOOLS: &[BoolParamSpec<Settings>] = &[BoolParamSpec {
    name: "coupled",
    description: "true: inputs Q_u, p_d replace the C2 and L2 equations (5.1)-(5.2); false: standalone closed loop",
    get: |s| s.coupled,
    set: |s, v| s.coupled = v,
}];

/// The FMU: settings and inputs as set by the importer, and the model once initialised.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Circulation0D {
    pub settings: Settings,
    pub inputs: [f64; 2],
    pub model: Option<Circulation>,
}

fn input_starts(s: &Settings) -> [f64; 2] {
    // Consistent with the initial state: the segment carries x4(0) and its outlet sits at x3(0).
    [s.params.x0[3], s.params.x0[2]]
}

impl CoSimModel for Circulation0D {
    fn info() -> ModelInfo {
        let defaults = Settings::default();
        ModelInfo {
            model_name: "Circulation0D",
            model_identifier: "Circulation0D",
            guid: GUID,
            description: "Six-compartment closed-loop lumped circulation with two beating ventricles (Avanzolini-type topology), coupled at the descending aorta",
            version: env!("CARGO_PKG_VERSION"),
            default_experiment: DefaultExperiment {
                start_time: 0.0,
                stop_time: 10.0 * defaults.params.t_c,
                step_size: 1e-3,
                tolerance: None,
            },
            variables: table::variables(INPUTS, &input_starts(&defaults), OUTPUTS, PARAMS, BOOLS, &defaults),
        }
    }

    fn new() -> Self {
        let settings = Settings::default();
        Circulation0D { inputs: input_starts(&settings), settings, model: None }
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        table::get_real(vr, &self.inputs, OUTPUTS, self.model.as_ref(), PARAMS, &self.settings)
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        table::set_real(vr, value, &mut self.inputs, OUTPUTS.len(), PARAMS, &mut self.settings)
    }

    fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        BOOLS.get(vr as usize).map(|b| (b.get)(&self.settings)).ok_or_else(|| format!("no Boolean variable with value reference {vr}"))
    }

    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), String> {
        let b = BOOLS.get(vr as usize).ok_or_else(|| format!("no Boolean variable with value reference {vr}"))?;
        (b.set)(&mut self.settings, value);
        Ok(())
    }

    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        let mut m = Circulation::new(self.settings.params.clone()).map_err(|e| match e {
            // The model names the initial state by the state (x12); the FMU parameter is x12_0.
            CirculationError::Parameter { name, message } if crate::circulation::STATE_NAMES.contains(&name.as_str()) => {
                format!("invalid parameter {name}_0: {message}")
            }
            other => other.to_string(),
        })?;
        m.set_time(start_time);
        self.model = Some(m);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure> {
        let coupling = self.settings.coupled.then_some((self.inputs[0], self.inputs[1]));
        let m = self.model.as_mut().ok_or_else(|| StepFailure::Error("the model is not initialised".into()))?;
        m.set_time(t);
        match m.advance(h, coupling) {
            Ok(()) => Ok(()),
            Err(CirculationError::Solver { time, message }) => Err(StepFailure::Discard { last_good_time: time, message }),
            Err(e) => Err(StepFailure::Error(e.to_string())),
        }
    }
}
