//! FMI glue of the `Artery1D` FMU: the quasi-1D Zhou-Fung membrane segment of [`crate::artery`].
//!
//! Inputs `p_u` (inlet pressure: the total pressure p + rho u^2/2 of an inflow, see
//! docs/artery-numerics.md section 11) and `Q_d` (outlet flow) from the partner; outputs `Q_u`
//! (inlet flow) and `p_d` (outlet pressure), the mid-length values and the segment volume. At the
//! end of initialisation mode the segment takes the static equilibrium for the current inputs (the
//! paper's initialisation), so a master reading `Q_u`, `p_d` in initialisation mode gets the
//! equilibrium values.

use serde::{Deserialize, Serialize};

use crate::artery::{Artery, ArteryError, ArteryParams};
use crate::fmi2::table::{self, InputSpec, IntParamSpec, OutputSpec, ParamSpec, RealSlot};
use crate::fmi2::units::MMHG;
use crate::fmi2::{CoSimModel, DefaultExperiment, ModelInfo, StepFailure};

pub const GUID: &str = "{8d4f0b6e-1a2c-4e7d-b3f5-a17e41d00001}";

macro_rules! p {
    ($name:literal, $field:ident, $unit:literal, $disp:expr, $desc:literal) => {
        ParamSpec::<ArteryParams> {
            name: $name,
            unit: $unit,
            display: $disp,
            description: $desc,
            get: |s| s.$field,
            set: |s, v| s.$field = v,
        }
    };
}
macro_rules! out {
    ($name:literal, $m:ident, $unit:literal, $disp:expr, $desc:literal) => {
        OutputSpec::<Artery> { name: $name, unit: $unit, display: $disp, description: $desc, get: |a| a.$m() }
    };
}

const CM: Option<&str> = Some("cm");
const DYN: Option<&str> = Some("dyn/cm");

pub const INPUTS: &[InputSpec] = &[
    InputSpec {
        name: "p_u",
        unit: "Pa",
        display: Some("mmHg"),
        description: "Inlet pressure from the 0D side (x3): total pressure p + rho u^2/2 of an inflow, transmural pressure of an outflow",
    },
    InputSpec { name: "Q_d", unit: "m3/s", display: Some("ml/s"), description: "Outlet volume flow (from the 0D side, x4)" },
];

pub const OUTPUTS: &[OutputSpec<Artery>] = &[
    out!("Q_u", q_u, "m3/s", Some("ml/s"), "Inlet volume flow pi R^2 u at x = 0"),
    out!("p_d", p_d, "Pa", Some("mmHg"), "Outlet transmural pressure at x = L"),
    out!("u_mid", u_mid, "m/s", Some("cm/s"), "Axial velocity at x = L/2"),
    out!("p_mid", p_mid, "Pa", Some("mmHg"), "Transmural pressure at x = L/2"),
    out!("R_mid", r_mid, "m", CM, "Wall radius at x = L/2"),
    out!("S_mid", s_mid, "m", CM, "Undeformed axial coordinate of the wall point now at x = L/2"),
    out!("V_segment", volume, "m3", Some("ml"), "Blood volume of the segment"),
];

pub const PARAMS: &[ParamSpec<ArteryParams>] = &[
    p!("c0", c0, "N/m", DYN, "Zhou-Fung stiffness c0 of the wall (strain energy per unit area), 2e5 dyn/cm in the paper"),
    p!("c1", c1, "1", None, "Zhou-Fung axial coefficient c1"),
    p!("c2", c2, "1", None, "Zhou-Fung circumferential coefficient c2"),
    p!("c3", c3, "1", None, "Zhou-Fung coupling coefficient c3 (c1 c2 > c3^2)"),
    p!("R_star", r_star, "m", CM, "Radius R* at zero transmural pressure"),
    p!("L", length, "m", CM, "Length L of the segment"),
    p!("L_star", l_star, "m", CM, "Undeformed length L* of the wall (S(L) = L*; L* < L is an axial prestretch)"),
    p!("rho", rho, "kg/m3", Some("g/cm3"), "Blood density"),
    p!("mu", mu, "Pa.s", Some("P"), "Blood viscosity (0: inviscid, as in the paper)"),
    p!("dt_max", dt_max, "s", Some("ms"), "Largest internal time step"),
    p!("c_s", c_s, "N/m", DYN, "Stent stiffness c_s of (7.1); while it is not set it follows c0 (no stent)"),
    p!("x_star", x_star, "m", CM, "Centre x* of the stent"),
    p!("sigma", sigma, "m", CM, "Half-length sigma of the stent"),
    p!(
        "input_ramp",
        input_ramp,
        "s",
        Some("ms"),
        "Within a communication step the inputs move linearly from their previous values to the new ones over min(input_ramp, h); 0: held constant. Equal to holding them for h <= dt_max"
    ),
    p!(
        "eta_w",
        eta_w,
        "s",
        Some("ms"),
        "Kelvin-Voigt wall viscosity: the circumferential tension gets eta_w c0 dlambda2/dt (0: elastic wall, as in the paper; 1e-4 s stabilises stented segments coupled to a reflecting outlet)"
    ),
];

pub const INTS: &[IntParamSpec<ArteryParams>] = &[IntParamSpec {
    name: "n_cells",
    description: "Number n of grid cells (n + 1 nodes)",
    min: Some(4),
    get: |s| i32::try_from(s.n_cells).unwrap_or(i32::MAX),
    set: |s, v| s.n_cells = v.max(0) as usize,
}];

/// The FMU: parameters and inputs as set by the importer, and the solver once initialised.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Artery1D {
    pub params: ArteryParams,
    /// `n_cells` as set through FMI (kept apart so a negative value is reported, not wrapped).
    pub n_cells_set: i32,
    pub inputs: [f64; 2],
    /// Whether `c_s` was set; until then it follows `c0` (the default is no stent, whatever c0 is).
    pub c_s_set: bool,
    pub model: Option<Artery>,
}

/// Index of `c_s` in [`PARAMS`].
fn c_s_index() -> usize {
    PARAMS.iter().position(|p| p.name == "c_s").expect("c_s is a parameter")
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
        let defaults = ArteryParams::default();
        ModelInfo {
            model_name: "Artery1D",
            model_identifier: "Artery1D",
            guid: GUID,
            description: "Quasi-1D segment of the descending aorta with a nonlinear Zhou-Fung membrane wall moving radially and axially",
            version: env!("CARGO_PKG_VERSION"),
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 1e-4, tolerance: None },
            variables: table::variables_with_integers(INPUTS, &[P_U_START, 0.0], OUTPUTS, PARAMS, INTS, &[], &defaults),
        }
    }

    fn new() -> Self {
        let params = ArteryParams::default();
        Artery1D { n_cells_set: params.n_cells as i32, params, inputs: [P_U_START, 0.0], c_s_set: false, model: None }
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        if table::real_slot(vr, INPUTS.len(), OUTPUTS.len(), PARAMS.len()) == Some(RealSlot::Param(c_s_index())) && !self.c_s_set {
            return Ok(self.params.c0);
        }
        table::get_real(vr, &self.inputs, OUTPUTS, self.model.as_ref(), PARAMS, &self.params)
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        table::set_real(vr, value, &mut self.inputs, OUTPUTS.len(), PARAMS, &mut self.params)?;
        self.c_s_set |= table::real_slot(vr, INPUTS.len(), OUTPUTS.len(), PARAMS.len()) == Some(RealSlot::Param(c_s_index()));
        Ok(())
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        match vr {
            0 => Ok(self.n_cells_set),
            _ => Err(format!("no Integer variable with value reference {vr}")),
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), String> {
        match vr {
            0 => {
                self.n_cells_set = value;
                (INTS[0].set)(&mut self.params, value);
                Ok(())
            }
            _ => Err(format!("no Integer variable with value reference {vr}")),
        }
    }

    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        if self.n_cells_set < 4 {
            return Err(format!("invalid parameter n_cells: must be at least 4, is {}", self.n_cells_set));
        }
        if !self.c_s_set {
            self.params.c_s = self.params.c0;
        }
        let mut a = Artery::new(self.params.clone()).map_err(|e| e.to_string())?;
        a.equilibrate(self.inputs[0], self.inputs[1]).map_err(|e| format!("static equilibrium for the initial inputs: {e}"))?;
        a.set_time(start_time);
        self.model = Some(a);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure> {
        let [p_u, q_d] = self.inputs;
        let a = self.model.as_mut().ok_or_else(|| StepFailure::Error("the segment is not initialised".into()))?;
        a.set_time(t);
        a.advance(h, p_u, q_d).map_err(solver_failure)
    }
}
