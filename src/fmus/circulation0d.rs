//! FMI glue of the `Circulation0D` FMU: the closed-loop lumped circulation of
//! [`crate::circulation`] with its variables, SI units and display units.
//!
//! Coupled mode (`coupled` = true, the default): inputs `Q_u` (inlet flow of the 1D segment) and
//! `p_d` (its outlet pressure) enter (5.1)-(5.2); outputs `p_u` = x3 and `Q_d` = x4 go to the segment.
//! Standalone (`coupled` = false): the original C2 and L2 equations, inputs ignored.
//!
//! Input derivatives ([`InputSlopes`]): coupled, Q_u and p_d are linear in time over the step and
//! evaluated at every RK4 stage time. Output derivatives are exact at the current time with the
//! current inputs ([`Circulation::rates`]): the states from the right-hand side, the ventricular
//! pressures and valve flows by the chain rule with the valves frozen in their current states,
//! V_total as the same combination of the state derivatives.

use serde::{Deserialize, Serialize};

use crate::circulation::VALVE_NAMES;
use crate::circulation::{Circulation, CirculationError, CirculationParams, LinearCoupling};
use crate::fmi2::table::{BoolParamSpec, InputSpec, OutputSpec, ParamSpec, Tables, locals, output, real_param};
use crate::fmi2::{Capabilities, CoSimModel, DefaultExperiment, LogEvent, ModelInfo, StepFailure};
use crate::fmus::InputSlopes;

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
    output!(Circulation, |c| c.p_u(), "p_u", "Pa", MMHG, "Thoracic aortic pressure x3, inlet pressure of the 1D segment"),
    output!(Circulation, |c| c.q_d(), "Q_d", "m3/s", MLS, "Flow x4 through L2, outlet flow of the 1D segment"),
    output!(Circulation, |c| c.p_ao(), "p_ao", "Pa", MMHG, "Aortic root pressure x1"),
    output!(Circulation, |c| c.p_lv(), "p_lv", "Pa", MMHG, "Left ventricular pressure (4.3)"),
    output!(Circulation, |c| c.v_lv(), "V_lv", "m3", ML, "Left ventricular volume x12"),
    output!(Circulation, |c| c.p_rv(), "p_rv", "Pa", MMHG, "Right ventricular pressure (4.3)"),
    output!(Circulation, |c| c.v_rv(), "V_rv", "m3", ML, "Right ventricular volume x6"),
    output!(Circulation, |c| c.p_sv(), "p_sv", "Pa", MMHG, "Systemic venous pressure x5"),
    output!(Circulation, |c| c.p_pa(), "p_pa", "Pa", MMHG, "Pulmonary arterial pressure x7"),
    output!(Circulation, |c| c.p_pv(), "p_pv", "Pa", MMHG, "Pulmonary venous pressure x11"),
    output!(Circulation, |c| c.q_ao(), "Q_ao", "m3/s", MLS, "Aortic valve flow"),
    output!(Circulation, |c| c.q_mv(), "Q_mv", "m3/s", MLS, "Mitral valve flow"),
    output!(
        Circulation,
        |c| c.v_total(),
        "V_total",
        "m3",
        ML,
        "Blood volume C1 x1 + C2 x3 + C3 x5 + C4 x7 + C5 x9 + C6 x11 + x6 + x12 (invariant standalone)"
    ),
];

/// The state x1..x12 as Real variables of causality `local` (after every other Real), so that an
/// importer can read the whole state at a communication point and restart from it through the
/// parameters x1_0..x12_0 (the master's `--periodic`: docs/cosim.md, "The periodic state").
pub const STATES: &[OutputSpec<Circulation>] = &[
    output!(Circulation, |c| c.state()[0], "x1", "Pa", MMHG, "State x1: aortic root pressure (C1); restarted by the parameter x1_0"),
    output!(Circulation, |c| c.state()[1], "x2", "m3/s", MLS, "State x2: flow through L1; restarted by the parameter x2_0"),
    output!(
        Circulation,
        |c| c.state()[2],
        "x3",
        "Pa",
        MMHG,
        "State x3: thoracic aortic pressure (C2), = p_u; restarted by the parameter x3_0"
    ),
    output!(Circulation, |c| c.state()[3], "x4", "m3/s", MLS, "State x4: flow through L2, = Q_d; restarted by the parameter x4_0"),
    output!(Circulation, |c| c.state()[4], "x5", "Pa", MMHG, "State x5: systemic venous pressure (C3); restarted by the parameter x5_0"),
    output!(Circulation, |c| c.state()[5], "x6", "m3", ML, "State x6: right ventricular volume; restarted by the parameter x6_0"),
    output!(Circulation, |c| c.state()[6], "x7", "Pa", MMHG, "State x7: pulmonary arterial pressure (C4); restarted by the parameter x7_0"),
    output!(Circulation, |c| c.state()[7], "x8", "m3/s", MLS, "State x8: flow through L3; restarted by the parameter x8_0"),
    output!(
        Circulation,
        |c| c.state()[8],
        "x9",
        "Pa",
        MMHG,
        "State x9: pulmonary capillary pressure (C5); restarted by the parameter x9_0"
    ),
    output!(Circulation, |c| c.state()[9], "x10", "m3/s", MLS, "State x10: flow through L4; restarted by the parameter x10_0"),
    output!(
        Circulation,
        |c| c.state()[10],
        "x11",
        "Pa",
        MMHG,
        "State x11: pulmonary venous pressure (C6); restarted by the parameter x11_0"
    ),
    output!(Circulation, |c| c.state()[11], "x12", "m3", ML, "State x12: left ventricular volume; restarted by the parameter x12_0"),
];

pub const PARAMS: &[ParamSpec<Settings>] = &[
    real_param!(
        Settings,
        |s| s.params.r1,
        "R1",
        "Pa.s/m3",
        RES,
        "Aortic root (characteristic) resistance, with R_l in series after the aortic valve"
    ),
    real_param!(Settings, |s| s.params.r2, "R2", "Pa.s/m3", RES, "Resistance of the proximal aorta (with L1)"),
    real_param!(Settings, |s| s.params.r3, "R3", "Pa.s/m3", RES, "Systemic peripheral resistance (with L2)"),
    real_param!(Settings, |s| s.params.r4, "R4", "Pa.s/m3", RES, "Tricuspid valve resistance"),
    real_param!(Settings, |s| s.params.r5, "R5", "Pa.s/m3", RES, "Pulmonary valve resistance, with R_r"),
    real_param!(Settings, |s| s.params.r6, "R6", "Pa.s/m3", RES, "Pulmonary arterial resistance (with L3)"),
    real_param!(Settings, |s| s.params.r7, "R7", "Pa.s/m3", RES, "Pulmonary peripheral resistance (with L4)"),
    real_param!(Settings, |s| s.params.r8, "R8", "Pa.s/m3", RES, "Mitral valve resistance"),
    real_param!(Settings, |s| s.params.r_l, "R_l", "Pa.s/m3", RES, "Left ventricular internal (ejection) resistance R in (4.3)"),
    real_param!(Settings, |s| s.params.r_r, "R_r", "Pa.s/m3", RES, "Right ventricular internal (ejection) resistance"),
    real_param!(Settings, |s| s.params.c1, "C1", "m3/Pa", CMP, "Aortic root compliance"),
    real_param!(Settings, |s| s.params.c2, "C2", "m3/Pa", CMP, "Thoracic aorta compliance"),
    real_param!(Settings, |s| s.params.c3, "C3", "m3/Pa", CMP, "Systemic venous compliance"),
    real_param!(Settings, |s| s.params.c4, "C4", "m3/Pa", CMP, "Pulmonary arterial compliance"),
    real_param!(Settings, |s| s.params.c5, "C5", "m3/Pa", CMP, "Pulmonary capillary compliance"),
    real_param!(Settings, |s| s.params.c6, "C6", "m3/Pa", CMP, "Pulmonary venous compliance"),
    real_param!(Settings, |s| s.params.l1, "L1", "Pa.s2/m3", IND, "Inertance of the proximal aorta"),
    real_param!(Settings, |s| s.params.l2, "L2", "Pa.s2/m3", IND, "Inertance of the systemic arteries"),
    real_param!(Settings, |s| s.params.l3, "L3", "Pa.s2/m3", IND, "Inertance of the pulmonary arteries"),
    real_param!(Settings, |s| s.params.l4, "L4", "Pa.s2/m3", IND, "Inertance of the pulmonary circulation"),
    real_param!(Settings, |s| s.params.u0_l, "U0_l", "Pa", MMHG, "Left ventricular isovolumic pressure amplitude U0 (4.3)"),
    real_param!(Settings, |s| s.params.es_l, "Es_l", "Pa/m3", ELA, "Left ventricular systolic elastance increment Es"),
    real_param!(Settings, |s| s.params.ed_l, "Ed_l", "Pa/m3", ELA, "Left ventricular diastolic elastance Ed"),
    real_param!(Settings, |s| s.params.v0_l, "V0_l", "m3", ML, "Left ventricular reference volume V0"),
    real_param!(Settings, |s| s.params.u0_r, "U0_r", "Pa", MMHG, "Right ventricular isovolumic pressure amplitude U0"),
    real_param!(Settings, |s| s.params.es_r, "Es_r", "Pa/m3", ELA, "Right ventricular systolic elastance increment Es"),
    real_param!(Settings, |s| s.params.ed_r, "Ed_r", "Pa/m3", ELA, "Right ventricular diastolic elastance Ed"),
    real_param!(Settings, |s| s.params.v0_r, "V0_r", "m3", ML, "Right ventricular reference volume V0"),
    real_param!(Settings, |s| s.params.t_s, "t_s", "s", None, "Duration of systole"),
    real_param!(Settings, |s| s.params.t_c, "t_c", "s", None, "Cardiac period"),
    real_param!(Settings, |s| s.params.dt_max, "dt_max", "s", Some("ms"), "Largest internal integration step"),
    real_param!(Settings, |s| s.params.x0[0], "x1_0", "Pa", MMHG, "Initial aortic root pressure x1(0)"),
    real_param!(Settings, |s| s.params.x0[1], "x2_0", "m3/s", MLS, "Initial flow x2(0) through L1"),
    real_param!(Settings, |s| s.params.x0[2], "x3_0", "Pa", MMHG, "Initial thoracic aortic pressure x3(0)"),
    real_param!(Settings, |s| s.params.x0[3], "x4_0", "m3/s", MLS, "Initial flow x4(0) through L2"),
    real_param!(Settings, |s| s.params.x0[4], "x5_0", "Pa", MMHG, "Initial systemic venous pressure x5(0)"),
    real_param!(Settings, |s| s.params.x0[5], "x6_0", "m3", ML, "Initial right ventricular volume x6(0)"),
    real_param!(Settings, |s| s.params.x0[6], "x7_0", "Pa", MMHG, "Initial pulmonary arterial pressure x7(0)"),
    real_param!(Settings, |s| s.params.x0[7], "x8_0", "m3/s", MLS, "Initial flow x8(0) through L3"),
    real_param!(Settings, |s| s.params.x0[8], "x9_0", "Pa", MMHG, "Initial pulmonary capillary pressure x9(0)"),
    real_param!(Settings, |s| s.params.x0[9], "x10_0", "m3/s", MLS, "Initial flow x10(0) through L4"),
    real_param!(Settings, |s| s.params.x0[10], "x11_0", "Pa", MMHG, "Initial pulmonary venous pressure x11(0)"),
    real_param!(Settings, |s| s.params.x0[11], "x12_0", "m3", ML, "Initial left ventricular volume x12(0)"),
];

pub const BOOLS: &[BoolParamSpec<Settings>] = &[BoolParamSpec {
    name: "coupled",
    description: "true: inputs Q_u, p_d replace the C2 and L2 equations (5.1)-(5.2); false: standalone closed loop",
    get: |s| s.coupled,
    set: |s, v| s.coupled = v,
}];

/// Every variable of the FMU.
pub const TABLES: Tables<Settings, Circulation> = Tables { inputs: INPUTS, outputs: OUTPUTS, reals: PARAMS, ints: &[], bools: BOOLS };

/// The FMU: settings and inputs as set by the importer, and the model once initialised.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Circulation0D {
    pub settings: Settings,
    pub inputs: [f64; 2],
    pub model: Option<Circulation>,
    /// The input derivatives (fmi2SetRealInputDerivatives).
    pub slopes: InputSlopes,
    /// Messages for the layer's logger (not part of the FMU state).
    #[serde(skip)]
    log: Vec<LogEvent>,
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
            variables: {
                let mut v = TABLES.variables(&input_starts(&defaults), &defaults);
                v.extend(locals(STATES, TABLES.n_reals()));
                v
            },
            capabilities: Capabilities::FIRST_ORDER,
        }
    }

    fn new() -> Self {
        let settings = Settings::default();
        Circulation0D { inputs: input_starts(&settings), settings, model: None, slopes: InputSlopes::default(), log: Vec::new() }
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        if let Some(l) = vr.checked_sub(TABLES.n_reals()).and_then(|i| STATES.get(i as usize)) {
            return Ok((l.get)(self.model.as_ref().ok_or("the model is not initialised")?));
        }
        TABLES.get_real(vr, &self.inputs, self.model.as_ref(), &self.settings)
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        TABLES.set_real(vr, value, &mut self.inputs, &mut self.settings)
    }

    fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        TABLES.get_boolean(vr, &self.settings)
    }

    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), String> {
        TABLES.set_boolean(vr, value, &mut self.settings)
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
        let [dq_u, dp_d] = self.slopes.next();
        let m = self.model.as_mut().ok_or_else(|| StepFailure::Error("the model is not initialised".into()))?;
        m.set_time(t);
        let before = m.valves_open();
        let r = if self.slopes.any_pending() {
            m.advance_linear(h, coupling.map(|(q_u, p_d)| LinearCoupling { q_u, dq_u, p_d, dp_d }))
        } else {
            m.advance(h, coupling)
        };
        if r.is_ok() {
            self.slopes.complete_step(&mut self.inputs, h);
        }
        // valve openings and closings: a few a beat, reported at the communication point after them
        let after = m.valves_open();
        for (i, name) in VALVE_NAMES.iter().enumerate() {
            if before[i] != after[i] {
                let what = if after[i] { "opened" } else { "closed" };
                self.log.push(LogEvent::event(format!("{name} valve {what} in the step from t = {t} s to {} s", m.time())));
            }
        }
        match r {
            Ok(()) => Ok(()),
            Err(CirculationError::Solver { time, message }) => Err(StepFailure::Discard { last_good_time: time, message }),
            Err(e) => Err(StepFailure::Error(e.to_string())),
        }
    }

    fn set_input_derivative(&mut self, vr: u32, value: f64) -> Result<(), String> {
        self.slopes.set(vr, INPUTS.len(), value)
    }

    fn get_output_derivative(&mut self, vr: u32) -> Result<f64, String> {
        let i = TABLES.output_index(vr)?;
        let m = self.model.as_ref().ok_or("the model is not initialised")?;
        let r = m.rates(self.settings.coupled.then_some((self.inputs[0], self.inputs[1])));
        Ok(match OUTPUTS[i].name {
            "p_u" => r.dx[2],
            "Q_d" => r.dx[3],
            "p_ao" => r.dx[0],
            "p_lv" => r.dp_lv,
            "V_lv" => r.dx[11],
            "p_rv" => r.dp_rv,
            "V_rv" => r.dx[5],
            "p_sv" => r.dx[4],
            "p_pa" => r.dx[6],
            "p_pv" => r.dx[10],
            "Q_ao" => r.dq_valves[0],
            "Q_mv" => r.dq_valves[3],
            "V_total" => r.dv_total,
            other => return Err(format!("no derivative for the output {other}")),
        })
    }

    fn take_log(&mut self) -> Vec<LogEvent> {
        std::mem::take(&mut self.log)
    }

    fn terminate(&mut self) {
        let Some(m) = &self.model else { return };
        self.log.push(LogEvent::event(format!(
            "summary at t = {} s: {} internal RK4 steps, {} valve switchings located, {:.2} beats",
            m.time(),
            m.step_count(),
            m.switch_count(),
            m.time() / m.params().t_c
        )));
    }
}
