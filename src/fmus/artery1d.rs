//! FMI glue of the `Artery1D` FMU: the quasi-1D Zhou-Fung membrane segment of [`crate::artery`].
//!
//! Inputs `p_u` (inlet pressure: the total pressure p + rho u^2/2 of an inflow, see
//! docs/artery-numerics.md section 11) and `Q_d` (outlet flow) from the partner; outputs `Q_u`
//! (inlet flow) and `p_d` (outlet pressure), the mid-length values and the segment volume. At the
//! end of initialisation mode the segment takes the static equilibrium for the current inputs (the
//! paper's initialisation), so a master reading `Q_u`, `p_d` in initialisation mode gets the
//! equilibrium values.
//!
//! Input derivatives ([`InputSlopes`]): an input with a derivative follows its line over the step,
//! each internal step applying it at its own end ([`Artery::advance_extrapolated`]); an input without
//! one is ramped over `input_ramp` or held as before. Output derivatives: the variable-step BDF2
//! backward derivative over the last three internal states (first order after the first internal
//! step, 0 at the static equilibrium); dV_segment/dt = Q_u - Q_d exactly.

use serde::{Deserialize, Serialize};

use crate::artery::{Artery, ArteryError, ArteryParams, InletCondition, OutletCondition, SolverStats, WallLaw};
use crate::fmi2::Variability;
use crate::fmi2::table::{InputSpec, IntParamSpec, OutputSpec, ParamSpec, Tables, locals, output, real_param};
use crate::fmi2::{Capabilities, CoSimModel, DefaultExperiment, LogEvent, ModelInfo, StepFailure};
use crate::fmus::InputSlopes;
use crate::units::MMHG;

pub const GUID: &str = "{8d4f0b6e-1a2c-4e7d-b3f5-a17e41d00001}";

const CM: Option<&str> = Some("cm");
const DYN: Option<&str> = Some("dyn/cm");

pub const INPUTS: &[InputSpec] = &[
    InputSpec {
        name: "p_u",
        unit: "Pa",
        display: Some("mmHg"),
        description: "Inlet pressure from the 0D side (x3): total pressure p + rho u^2/2 of an inflow, transmural pressure of an outflow",
    },
    InputSpec {
        name: "Q_d",
        unit: "m3/s",
        display: Some("ml/s"),
        description: "Outlet volume flow (from the 0D side, x4); unused with outlet = 1 (Windkessel)",
    },
    InputSpec {
        name: "Q_in",
        unit: "m3/s",
        display: Some("ml/s"),
        description: "Prescribed inlet volume flow with inlet = 1 (imposed weakly, the inlet half cell's influx exactly); unused with inlet = 0",
    },
];

pub const OUTPUTS: &[OutputSpec<Artery>] = &[
    output!(Artery, |a| a.q_u(), "Q_u", "m3/s", Some("ml/s"), "Inlet volume flow pi R^2 u at x = 0"),
    output!(Artery, |a| a.p_d(), "p_d", "Pa", Some("mmHg"), "Outlet transmural pressure at x = L"),
    output!(Artery, |a| a.u_mid(), "u_mid", "m/s", Some("cm/s"), "Axial velocity at x = L/2"),
    output!(Artery, |a| a.p_mid(), "p_mid", "Pa", Some("mmHg"), "Transmural pressure at x = L/2"),
    output!(Artery, |a| a.r_mid(), "R_mid", "m", CM, "Wall radius at x = L/2"),
    output!(Artery, |a| a.s_mid(), "S_mid", "m", CM, "Undeformed axial coordinate of the wall point now at x = L/2"),
    output!(Artery, |a| a.volume(), "V_segment", "m3", Some("ml"), "Blood volume of the segment"),
    output!(
        Artery,
        |a| a.p_in(),
        "p_0",
        "Pa",
        Some("mmHg"),
        "Transmural pressure at the inlet node x = 0 (the partner's pressure with inlet = 1)"
    ),
    output!(
        Artery,
        |a| a.q_out(),
        "Q_out",
        "m3/s",
        Some("ml/s"),
        "Outlet volume flow of the last step: Q_d, or the Windkessel's with outlet = 1"
    ),
];

pub const PARAMS: &[ParamSpec<Settings>] = &[
    real_param!(
        Settings,
        |s| s.params.c0,
        "c0",
        "N/m",
        DYN,
        "Zhou-Fung stiffness c0 of the wall (strain energy per unit area), 2e5 dyn/cm in the paper"
    ),
    real_param!(Settings, |s| s.params.c1, "c1", "1", None, "Zhou-Fung axial coefficient c1"),
    real_param!(Settings, |s| s.params.c2, "c2", "1", None, "Zhou-Fung circumferential coefficient c2"),
    real_param!(Settings, |s| s.params.c3, "c3", "1", None, "Zhou-Fung coupling coefficient c3 (c1 c2 > c3^2)"),
    real_param!(Settings, |s| s.params.r_star, "R_star", "m", CM, "Radius R* at zero transmural pressure"),
    real_param!(Settings, |s| s.params.length, "L", "m", CM, "Length L of the segment"),
    real_param!(
        Settings,
        |s| s.params.l_star,
        "L_star",
        "m",
        CM,
        "Undeformed length L* of the wall (S(L) = L*; L* < L is an axial prestretch)"
    ),
    real_param!(Settings, |s| s.params.rho, "rho", "kg/m3", Some("g/cm3"), "Blood density"),
    real_param!(Settings, |s| s.params.mu, "mu", "Pa.s", Some("P"), "Blood viscosity (0: inviscid, as in the paper)"),
    real_param!(Settings, |s| s.params.dt_max, "dt_max", "s", Some("ms"), "Largest internal time step"),
    ParamSpec::<Settings> {
        name: "c_s",
        unit: "N/m",
        display: DYN,
        description: "Stent stiffness c_s of (7.1); while it is not set it follows c0 (no stent)",
        get: |s| s.c_s.unwrap_or(s.params.c0),
        set: |s, v| s.c_s = Some(v),
    },
    real_param!(Settings, |s| s.params.x_star, "x_star", "m", CM, "Centre x* of the stent"),
    real_param!(Settings, |s| s.params.sigma, "sigma", "m", CM, "Half-length sigma of the stent"),
    real_param!(
        Settings,
        |s| s.params.input_ramp,
        "input_ramp",
        "s",
        Some("ms"),
        "Within a communication step the inputs move linearly from their previous values to the new ones over min(input_ramp, h); 0: held constant. Equal to holding them for h <= dt_max. An input given a derivative (fmi2SetRealInputDerivatives) follows u + u' s over the step instead"
    ),
    ParamSpec::<Settings> {
        name: "rtol",
        unit: "1",
        display: None,
        description: "Relative tolerance of the error-controlled internal time stepping (variable-step BDF2, local error estimated from the predictor, dt_max the largest step); 0: fixed internal steps of dt_max, as in the paper. While it is not set, the tolerance of fmi2SetupExperiment is used when the importer gives one",
        get: |s| s.rtol_resolved(),
        set: |s, v| s.rtol = Some(v),
    },
    real_param!(
        Settings,
        |s| s.params.atol,
        "atol",
        "1",
        None,
        "Absolute tolerance of the error control in the solver's units (velocity in sqrt(c0/(rho R_star)), pressure in c0/R_star, R and S in R_star); 0: equal to rtol"
    ),
    real_param!(
        Settings,
        |s| s.params.eta_w,
        "eta_w",
        "s",
        Some("ms"),
        "Kelvin-Voigt wall viscosity: the circumferential tension gets eta_w c0 dlambda2/dt (0: elastic wall, as in the paper; 1e-4 s stabilises stented segments coupled to a reflecting outlet)"
    ),
    real_param!(Settings, |s| s.params.e_wall, "E", "Pa", None, "Tube law (wall_law = 1): Young's modulus E of the wall"),
    real_param!(Settings, |s| s.params.h_wall, "h", "m", Some("mm"), "Tube law: wall thickness h"),
    real_param!(Settings, |s| s.params.r_d, "r_d", "m", Some("mm"), "Tube law: radius r_d at the pressure P_dia (A_d = pi r_d^2)"),
    real_param!(
        Settings,
        |s| s.params.p_dia,
        "P_dia",
        "Pa",
        Some("mmHg"),
        "Tube law: the reference (diastolic) pressure P_d of the tube law"
    ),
    real_param!(
        Settings,
        |s| s.params.zeta,
        "zeta",
        "1",
        None,
        "Tube law: velocity-profile order zeta of the friction -2 (zeta + 2) pi mu U (2: Poiseuille, the membrane's)"
    ),
    real_param!(
        Settings,
        |s| s.params.alpha,
        "alpha",
        "1",
        None,
        "Tube law: momentum-flux (Coriolis) coefficient alpha, in [1, 4/3] (1: flat profile; docs/benchmark.md)"
    ),
    real_param!(Settings, |s| s.params.wk_r1, "R1", "Pa.s/m3", Some("mmHg.s/ml"), "Outlet Windkessel (outlet = 1): proximal resistance R1"),
    real_param!(Settings, |s| s.params.wk_c, "C", "m3/Pa", Some("ml/mmHg"), "Outlet Windkessel: compliance C (0: the resistance R1 + R2)"),
    real_param!(
        Settings,
        |s| s.params.wk_r2,
        "R2",
        "Pa.s/m3",
        Some("mmHg.s/ml"),
        "Outlet Windkessel: distal resistance R2 (0: the compliance held at p_out)"
    ),
    real_param!(Settings, |s| s.params.wk_p_out, "p_out", "Pa", Some("mmHg"), "Outlet Windkessel: outflow (venous) pressure"),
];

pub const INTS: &[IntParamSpec<Settings>] = &[
    IntParamSpec {
        name: "n_cells",
        description: "Number n of grid cells (n + 1 nodes)",
        min: Some(4),
        get: |s| s.n_cells,
        set: |s, v| s.n_cells = v,
    },
    IntParamSpec {
        name: "wall_law",
        description: "0: the Zhou-Fung membrane of the paper (radial and axial wall motion); 1: the tube law P = P_dia + beta/A_d (sqrt(A) - sqrt(A_d)), beta = (4/3) sqrt(pi) E h, of the standard 1D model (parameters E, h, r_d, P_dia, zeta, alpha; docs/benchmark.md)",
        min: Some(0),
        get: |s| s.wall_law,
        set: |s, v| s.wall_law = v,
    },
    IntParamSpec {
        name: "inlet",
        description: "0: the inlet pressure p_u (the paper's); 1: the prescribed inlet flow Q_in (p_u then gives only the initial pressure)",
        min: Some(0),
        get: |s| s.inlet,
        set: |s, v| s.inlet = v,
    },
    IntParamSpec {
        name: "outlet",
        description: "0: the outlet flow Q_d (the paper's); 1: a three-element Windkessel R1 - C - R2 to p_out solved with the segment (Q_d unused)",
        min: Some(0),
        get: |s| s.outlet,
        set: |s, v| s.outlet = v,
    },
];

/// The solver's counters since initialisation (cumulative), as Real local variables (discrete:
/// they change at steps), after every other Real; also in the summary at fmi2Terminate.
pub const STATS: &[OutputSpec<Artery>] = &[
    output!(Artery, |a| a.stats().steps as f64, "solver_steps", "1", None, "Accepted internal time steps"),
    output!(
        Artery,
        |a| a.stats().rejected_steps as f64,
        "solver_rejected_steps",
        "1",
        None,
        "Rejected internal steps (Newton failures and error-test failures), each retried shorter"
    ),
    output!(
        Artery,
        |a| a.stats().error_test_failures as f64,
        "solver_error_test_failures",
        "1",
        None,
        "Internal steps rejected by the local error test (rtol > 0)"
    ),
    output!(
        Artery,
        |a| a.stats().newton_iterations as f64,
        "solver_newton_iterations",
        "1",
        None,
        "Newton iterations of the time steps (residual evaluations)"
    ),
    output!(Artery, |a| a.stats().jacobians as f64, "solver_jacobians", "1", None, "Jacobian evaluations and factorisations"),
    output!(
        Artery,
        |a| a.stats().smallest_step,
        "solver_smallest_step",
        "s",
        Some("ms"),
        "Smallest accepted internal step (0 before the first)"
    ),
    output!(
        Artery,
        |a| a.stats().largest_step,
        "solver_largest_step",
        "s",
        Some("ms"),
        "Largest accepted internal step (0 before the first)"
    ),
];

/// Every variable of the FMU (but the [`STATS`] locals).
pub const TABLES: Tables<Settings, Artery> = Tables { inputs: INPUTS, outputs: OUTPUTS, reals: PARAMS, ints: INTS, bools: &[] };

/// Parameters of the FMU: the model's own, with the two that FMI sees differently.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Settings {
    pub params: ArteryParams,
    /// `n_cells` as set through FMI (an Integer: kept apart so a negative value is reported, not wrapped).
    pub n_cells: i32,
    /// `c_s` once set; until then it follows `c0` (the default is no stent, whatever c0 is).
    pub c_s: Option<f64>,
    /// `rtol` once set; until then the tolerance of fmi2SetupExperiment if any, else 0 (fixed steps).
    pub rtol: Option<f64>,
    /// The tolerance of fmi2SetupExperiment (when the importer gives one).
    pub experiment_tolerance: Option<f64>,
    /// `wall_law`, `inlet`, `outlet` as set through FMI (Integers, checked by [`Settings::resolved`]).
    pub wall_law: i32,
    pub inlet: i32,
    pub outlet: i32,
}

impl Default for Settings {
    fn default() -> Self {
        let params = ArteryParams::default();
        Settings {
            n_cells: i32::try_from(params.n_cells).unwrap_or(i32::MAX),
            params,
            c_s: None,
            rtol: None,
            experiment_tolerance: None,
            wall_law: 0,
            inlet: 0,
            outlet: 0,
        }
    }
}

impl Settings {
    /// The model's parameters with `n_cells` and `c_s` applied; refuses an `n_cells` below 4.
    pub fn resolved(&self) -> Result<ArteryParams, String> {
        if self.n_cells < 4 {
            return Err(format!("invalid parameter n_cells: must be at least 4, is {}", self.n_cells));
        }
        let mut p = self.params.clone();
        p.n_cells = self.n_cells as usize;
        p.wall_law = match self.wall_law {
            0 => WallLaw::Membrane,
            1 => WallLaw::Tube,
            v => return Err(format!("invalid parameter wall_law: must be 0 (Zhou-Fung membrane) or 1 (tube law), is {v}")),
        };
        p.inlet = match self.inlet {
            0 => InletCondition::Pressure,
            1 => InletCondition::Flow,
            v => return Err(format!("invalid parameter inlet: must be 0 (pressure p_u) or 1 (flow Q_in), is {v}")),
        };
        p.outlet = match self.outlet {
            0 => OutletCondition::Flow,
            1 => OutletCondition::Windkessel,
            v => return Err(format!("invalid parameter outlet: must be 0 (flow Q_d) or 1 (Windkessel), is {v}")),
        };
        p.c_s = self.c_s.unwrap_or(p.c0);
        p.rtol = self.rtol_resolved();
        Ok(p)
    }

    /// The relative tolerance in force: `rtol` if set, else the experiment's tolerance, else 0.
    pub fn rtol_resolved(&self) -> f64 {
        self.rtol.or(self.experiment_tolerance).unwrap_or(self.params.rtol)
    }
}

/// The FMU: parameters and inputs as set by the importer, and the solver once initialised.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Artery1D {
    pub settings: Settings,
    /// p_u, Q_d, Q_in
    pub inputs: [f64; 3],
    pub model: Option<Artery>,
    /// The input derivatives (fmi2SetRealInputDerivatives).
    pub slopes: InputSlopes<3>,
    /// Messages for the layer's logger (not part of the FMU state).
    #[serde(skip)]
    log: Vec<LogEvent>,
    /// Trouble messages sent so far (at most [`MAX_TROUBLE_MESSAGES`], then one "suppressed" note).
    #[serde(skip)]
    trouble_messages: u32,
}

/// Step-rejection and Newton messages per instance before they are suppressed (the totals are in
/// the summary at fmi2Terminate).
const MAX_TROUBLE_MESSAGES: u32 = 20;
/// An accepted internal step that needed this many Newton iterations or more is Newton trouble
/// (a normal step takes 1-2, at most 12 are tried).
const NEWTON_TROUBLE: u32 = 6;

impl Artery1D {
    /// One message a communication step at most about step rejections and a new largest Newton
    /// iteration count, compared with the counters before the step.
    fn note_trouble(&mut self, t: f64, h: f64, before: SolverStats) {
        let Some(a) = &self.model else { return };
        let now = a.stats();
        let mut what = Vec::new();
        let rejected = now.rejected_steps - before.rejected_steps;
        if rejected > 0 {
            what.push(format!("{rejected} internal step(s) rejected (Newton did not converge; retried with half the step)"));
        }
        if now.max_iterations_per_step > before.max_iterations_per_step && now.max_iterations_per_step >= NEWTON_TROUBLE {
            what.push(format!("an internal step needed {} Newton iterations (the most so far)", now.max_iterations_per_step));
        }
        if what.is_empty() || self.trouble_messages > MAX_TROUBLE_MESSAGES {
            return;
        }
        self.trouble_messages += 1;
        let mut msg = format!("step from t = {t} s by {h} s: {}", what.join("; "));
        if self.trouble_messages > MAX_TROUBLE_MESSAGES {
            msg = format!("{MAX_TROUBLE_MESSAGES} solver messages sent, further ones suppressed (totals at fmi2Terminate); {msg}");
        }
        self.log.push(LogEvent::event(msg));
    }
}

/// Inlet pressure start value: a mean aortic pressure.
const P_U_START: f64 = 95.0 * MMHG;

fn solver_failure(e: ArteryError) -> StepFailure {
    match e {
        ArteryError::Solver { time, message } => StepFailure::Discard { last_good_time: time, message },
        other => StepFailure::Error(other.to_string()),
    }
}

impl CoSimModel for Artery1D {
    fn info() -> ModelInfo {
        let defaults = Settings::default();
        ModelInfo {
            model_name: "Artery1D",
            model_identifier: "Artery1D",
            guid: GUID,
            description: "Quasi-1D segment of the descending aorta with a nonlinear Zhou-Fung membrane wall moving radially and axially",
            version: env!("CARGO_PKG_VERSION"),
            // 10 beats of the partner's 0.8 s cycle, as the other two FMUs, at the internal step dt_max
            // (the paper's coupling step): docs/fmus.md
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 8.0, step_size: defaults.params.dt_max, tolerance: None },
            variables: {
                let mut v = TABLES.variables(&[P_U_START, 0.0, 0.0], &defaults);
                v.extend(locals(STATS, TABLES.n_reals()).into_iter().map(|mut l| {
                    l.variability = Variability::Discrete;
                    l
                }));
                v
            },
            capabilities: Capabilities::FIRST_ORDER,
        }
    }

    fn new() -> Self {
        Artery1D {
            settings: Settings::default(),
            inputs: [P_U_START, 0.0, 0.0],
            model: None,
            slopes: InputSlopes::default(),
            log: Vec::new(),
            trouble_messages: 0,
        }
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        if let Some(l) = vr.checked_sub(TABLES.n_reals()).and_then(|i| STATS.get(i as usize)) {
            return Ok((l.get)(self.model.as_ref().ok_or("the segment is not initialised")?));
        }
        TABLES.get_real(vr, &self.inputs, self.model.as_ref(), &self.settings)
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        TABLES.set_real(vr, value, &mut self.inputs, &mut self.settings)
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        TABLES.get_integer(vr, &self.settings)
    }

    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), String> {
        TABLES.set_integer(vr, value, &mut self.settings)
    }

    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        let mut a = Artery::new(self.settings.resolved()?).map_err(|e| e.to_string())?;
        // the through-flow of the initial static state: Q_d; Q_in with a flow inlet; with a pressure
        // inlet and a Windkessel outlet (p_u - p_out)/(R1 + R2) (the segment's own resistance neglected)
        let pr = a.params().clone();
        let q0 = match (pr.inlet, pr.outlet) {
            (InletCondition::Flow, _) => self.inputs[2],
            (InletCondition::Pressure, OutletCondition::Flow) => self.inputs[1],
            (InletCondition::Pressure, OutletCondition::Windkessel) => (self.inputs[0] - pr.wk_p_out) / (pr.wk_r1 + pr.wk_r2),
        };
        a.equilibrate(self.inputs[0], q0).map_err(|e| format!("static equilibrium for the initial inputs: {e}"))?;
        a.set_time(start_time);
        self.model = Some(a);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure> {
        let [p_u, q_d, q_in] = self.inputs;
        let a = self.model.as_mut().ok_or_else(|| StepFailure::Error("the segment is not initialised".into()))?;
        a.set_time(t);
        let before = a.stats();
        // the inlet's input: p_u, or Q_in with a flow inlet
        let (inlet, k) = if a.params().inlet == InletCondition::Flow { (q_in, 2) } else { (p_u, 0) };
        let slopes = [self.slopes.pending[k], self.slopes.pending[1]];
        let r = if slopes.iter().any(Option::is_some) { a.advance_extrapolated(h, inlet, q_d, slopes) } else { a.advance(h, inlet, q_d) };
        if r.is_ok() {
            self.slopes.complete_step(&mut self.inputs, h);
        }
        self.note_trouble(t, h, before);
        r.map_err(solver_failure)
    }

    fn set_input_derivative(&mut self, vr: u32, value: f64) -> Result<(), String> {
        self.slopes.set(vr, INPUTS.len(), value)
    }

    fn get_output_derivative(&mut self, vr: u32) -> Result<f64, String> {
        let i = TABLES.output_index(vr)?;
        let a = self.model.as_ref().ok_or("the segment is not initialised")?;
        Ok(match OUTPUTS[i].name {
            "Q_u" => a.q_u_rate(),
            "p_d" => a.p_d_rate(),
            "u_mid" => a.u_mid_rate(),
            "p_mid" => a.p_mid_rate(),
            "R_mid" => a.r_mid_rate(),
            "S_mid" => a.s_mid_rate(),
            "V_segment" => a.volume_rate(),
            "p_0" => a.p_in_rate(),
            "Q_out" => match a.params().outlet {
                OutletCondition::Flow => self.slopes.current()[1],
                OutletCondition::Windkessel => a.q_out_rate(),
            },
            other => return Err(format!("no derivative for the output {other}")),
        })
    }

    fn take_log(&mut self) -> Vec<LogEvent> {
        std::mem::take(&mut self.log)
    }

    fn set_experiment_tolerance(&mut self, tolerance: Option<f64>) {
        self.settings.experiment_tolerance = tolerance;
        if let (Some(t), None) = (tolerance, self.settings.rtol) {
            self.log.push(LogEvent::event(format!(
                "fmi2SetupExperiment gives the tolerance {t}: error-controlled internal steps with rtol = {t} (set rtol = 0 for the paper's fixed steps of dt_max)"
            )));
        }
    }

    fn terminate(&mut self) {
        let Some(a) = &self.model else { return };
        let s = a.stats();
        self.log.push(LogEvent::event(format!(
            "summary at t = {} s: {} internal steps ({}), {} rejected ({} by the error test), step {:e} s to {:e} s, {} Newton iterations ({:.2} a step, at most {} in one), {} Jacobian factorisations; static equilibrium: {} Newton iterations",
            a.time(),
            s.steps,
            if a.params().rtol > 0.0 { format!("error control, rtol = {}, atol = {}", a.params().rtol, a.params().atol_effective()) } else { format!("fixed, dt_max = {} s", a.params().dt_max) },
            s.rejected_steps,
            s.error_test_failures,
            s.smallest_step,
            s.largest_step,
            s.newton_iterations,
            s.newton_iterations as f64 / s.steps.max(1) as f64,
            s.max_iterations_per_step,
            s.jacobians,
            s.static_iterations
        )));
    }
}
