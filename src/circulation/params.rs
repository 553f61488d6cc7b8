//! Parameters of the closed-loop circulation: the SI parameter set, its calibrated default, and the
//! validation that refuses nonsense by the parameter's paper name.

use serde::{Deserialize, Serialize};

use super::CirculationError;
use crate::units::{ML, ML_PER_MMHG, MMHG, MMHG_PER_ML, MMHG_S_PER_ML, MMHG_S2_PER_ML};

/// Parameters of the six-compartment closed loop with two ventricles (../shared/DESIGN.md section 3), in SI:
/// R in Pa s/m^3, C in m^3/Pa, L in Pa s^2/m^3, E in Pa/m^3, U0 in Pa, V0 in m^3, times in s.
///
/// Field names are the paper's names in lower case (`r_l` is R_l, `es_l` is Es_l, ...). The initial
/// state `x0` uses the paper's numbering: `x0[0]` is x1 (aortic root pressure), ..., `x0[11]` is x12
/// (left-ventricular volume). See `docs/circulation-parameters.md` for the default values with their
/// sources and the steady-state figures they give.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CirculationParams {
    /// Aortic valve / aortic root resistance, in series with R_l while the aortic valve is open.
    pub r1: f64,
    /// Aortic (L1 branch) resistance, C1 to C2.
    pub r2: f64,
    /// Systemic peripheral resistance (L2 branch), C2 to C3.
    pub r3: f64,
    /// Tricuspid valve resistance, C3 to the right ventricle.
    pub r4: f64,
    /// Pulmonary valve resistance, in series with R_r while the pulmonary valve is open.
    pub r5: f64,
    /// Pulmonary arterial resistance (L3 branch), C4 to C5.
    pub r6: f64,
    /// Pulmonary capillary/venous resistance (L4 branch), C5 to C6.
    pub r7: f64,
    /// Mitral valve resistance, C6 to the left ventricle.
    pub r8: f64,
    /// Left-ventricular internal (systolic viscous) resistance R_l of (4.3); may be 0.
    pub r_l: f64,
    /// Right-ventricular internal resistance R_r; may be 0.
    pub r_r: f64,
    /// Aortic root compliance (state x1).
    pub c1: f64,
    /// Thoracic aorta compliance (state x3, where the 1D segment is inserted).
    pub c2: f64,
    /// Systemic venous compliance (state x5).
    pub c3: f64,
    /// Pulmonary arterial compliance (state x7).
    pub c4: f64,
    /// Pulmonary capillary compliance (state x9).
    pub c5: f64,
    /// Pulmonary venous (and left atrial) compliance (state x11).
    pub c6: f64,
    /// Aortic inertance (flow x2).
    pub l1: f64,
    /// Systemic arterial inertance (flow x4).
    pub l2: f64,
    /// Pulmonary arterial inertance (flow x8).
    pub l3: f64,
    /// Pulmonary venous inertance (flow x10).
    pub l4: f64,
    /// Left ventricle: isovolumic pressure amplitude U0 (Pa).
    pub u0_l: f64,
    /// Left ventricle: systolic elastance increment Es (Pa/m^3).
    pub es_l: f64,
    /// Left ventricle: diastolic elastance Ed (Pa/m^3).
    pub ed_l: f64,
    /// Left ventricle: unstressed volume V0 (m^3).
    pub v0_l: f64,
    /// Right ventricle: isovolumic pressure amplitude U0 (Pa).
    pub u0_r: f64,
    /// Right ventricle: systolic elastance increment Es (Pa/m^3).
    pub es_r: f64,
    /// Right ventricle: diastolic elastance Ed (Pa/m^3).
    pub ed_r: f64,
    /// Right ventricle: unstressed volume V0 (m^3).
    pub v0_r: f64,
    /// Duration of systole (s), 0 < t_s < t_c.
    pub t_s: f64,
    /// Cardiac period (s).
    pub t_c: f64,
    /// Largest internal step of the integrator (s).
    pub dt_max: f64,
    /// Initial state x1..x12 (x0[0] = x1), SI.
    pub x0: [f64; 12],
}

/// Paper names of the states x1..x12, used in error messages and docs.
pub const STATE_NAMES: [&str; 12] = ["x1", "x2", "x3", "x4", "x5", "x6", "x7", "x8", "x9", "x10", "x11", "x12"];

/// What each state is, for messages and docs.
pub const STATE_DESCRIPTIONS: [&str; 12] = [
    "aortic root pressure (C1)",
    "aortic flow (L1)",
    "thoracic aortic pressure (C2), p_u",
    "systemic arterial flow (L2), Q_d",
    "systemic venous pressure (C3)",
    "right-ventricular volume",
    "pulmonary arterial pressure (C4)",
    "pulmonary arterial flow (L3)",
    "pulmonary capillary pressure (C5)",
    "pulmonary venous flow (L4)",
    "pulmonary venous pressure (C6)",
    "left-ventricular volume",
];

impl Default for CirculationParams {
    /// The calibrated default set (see `docs/circulation-parameters.md` for the source or rationale of
    /// each value and the periodic steady state it gives). Values are written in display units
    /// (mmHg, ml, s) times the SI conversion factor. These are this project's values, not Avanzolini
    /// et al. (1988)'s, which are not reproduced.
    fn default() -> Self {
        Self {
            r1: 0.006 * MMHG_S_PER_ML,
            r2: 0.04 * MMHG_S_PER_ML,
            r3: 0.98 * MMHG_S_PER_ML,
            r4: 0.005 * MMHG_S_PER_ML,
            r5: 0.005 * MMHG_S_PER_ML,
            r6: 0.065 * MMHG_S_PER_ML,
            r7: 0.02 * MMHG_S_PER_ML,
            r8: 0.005 * MMHG_S_PER_ML,
            r_l: 0.3 * MMHG_S_PER_ML,
            r_r: 0.005 * MMHG_S_PER_ML,
            c1: 0.3 * ML_PER_MMHG,
            c2: 1.1 * ML_PER_MMHG,
            c3: 50.0 * ML_PER_MMHG,
            c4: 3.2 * ML_PER_MMHG,
            c5: 5.0 * ML_PER_MMHG,
            c6: 15.0 * ML_PER_MMHG,
            l1: 1.0e-3 * MMHG_S2_PER_ML,
            l2: 5.0e-3 * MMHG_S2_PER_ML,
            l3: 5.0e-4 * MMHG_S2_PER_ML,
            l4: 5.0e-4 * MMHG_S2_PER_ML,
            u0_l: 0.0 * MMHG,
            es_l: 4.2 * MMHG_PER_ML,
            ed_l: 0.07 * MMHG_PER_ML,
            v0_l: 10.0 * ML,
            u0_r: 0.0 * MMHG,
            es_r: 0.5 * MMHG_PER_ML,
            ed_r: 0.03 * MMHG_PER_ML,
            v0_r: 15.0 * ML,
            t_s: 0.4,
            t_c: 0.8,
            dt_max: 1.0e-4,
            // The periodic state at a beat start (t' = 0) of this parameter set, from
            // `cargo run --release --example calibrate_circulation` (x2, x4, x8, x10 in ml/s).
            x0: [
                79.6205891135 * MMHG, // x1 aortic root pressure
                16.6013716418 * ML,   // x2 aortic flow
                78.9688810486 * MMHG, // x3 thoracic aortic pressure, p_u
                76.9444661543 * ML,   // x4 systemic arterial flow, Q_d
                3.8478810900 * MMHG,  // x5 systemic venous pressure
                136.4172458196 * ML,  // x6 right-ventricular volume
                10.3383746892 * MMHG, // x7 pulmonary arterial pressure
                26.3810645007 * ML,   // x8 pulmonary arterial flow
                8.6768391736 * MMHG,  // x9 pulmonary capillary pressure
                34.0504174134 * ML,   // x10 pulmonary venous flow
                8.0657341825 * MMHG,  // x11 pulmonary venous pressure
                123.8192789435 * ML,  // x12 left-ventricular volume
            ],
        }
    }
}

impl CirculationParams {
    /// All scalar parameters by paper name, in a fixed order (the FMI layer and error messages use
    /// these names).
    pub fn named_values(&self) -> [(&'static str, f64); 31] {
        [
            ("R1", self.r1),
            ("R2", self.r2),
            ("R3", self.r3),
            ("R4", self.r4),
            ("R5", self.r5),
            ("R6", self.r6),
            ("R7", self.r7),
            ("R8", self.r8),
            ("R_l", self.r_l),
            ("R_r", self.r_r),
            ("C1", self.c1),
            ("C2", self.c2),
            ("C3", self.c3),
            ("C4", self.c4),
            ("C5", self.c5),
            ("C6", self.c6),
            ("L1", self.l1),
            ("L2", self.l2),
            ("L3", self.l3),
            ("L4", self.l4),
            ("U0_l", self.u0_l),
            ("Es_l", self.es_l),
            ("Ed_l", self.ed_l),
            ("V0_l", self.v0_l),
            ("U0_r", self.u0_r),
            ("Es_r", self.es_r),
            ("Ed_r", self.ed_r),
            ("V0_r", self.v0_r),
            ("t_s", self.t_s),
            ("t_c", self.t_c),
            ("dt_max", self.dt_max),
        ]
    }

    /// The scalar parameter or initial state called `name` (paper names: `R1`..`R8`, `R_l`, `R_r`,
    /// `C1`..`C6`, `L1`..`L4`, `U0_l`, `Es_l`, `Ed_l`, `V0_l`, the same with `_r`, `t_s`, `t_c`,
    /// `dt_max`, and `x1`..`x12` for the initial state), SI.
    pub fn field_mut(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "R1" => &mut self.r1,
            "R2" => &mut self.r2,
            "R3" => &mut self.r3,
            "R4" => &mut self.r4,
            "R5" => &mut self.r5,
            "R6" => &mut self.r6,
            "R7" => &mut self.r7,
            "R8" => &mut self.r8,
            "R_l" => &mut self.r_l,
            "R_r" => &mut self.r_r,
            "C1" => &mut self.c1,
            "C2" => &mut self.c2,
            "C3" => &mut self.c3,
            "C4" => &mut self.c4,
            "C5" => &mut self.c5,
            "C6" => &mut self.c6,
            "L1" => &mut self.l1,
            "L2" => &mut self.l2,
            "L3" => &mut self.l3,
            "L4" => &mut self.l4,
            "U0_l" => &mut self.u0_l,
            "Es_l" => &mut self.es_l,
            "Ed_l" => &mut self.ed_l,
            "V0_l" => &mut self.v0_l,
            "U0_r" => &mut self.u0_r,
            "Es_r" => &mut self.es_r,
            "Ed_r" => &mut self.ed_r,
            "V0_r" => &mut self.v0_r,
            "t_s" => &mut self.t_s,
            "t_c" => &mut self.t_c,
            "dt_max" => &mut self.dt_max,
            _ => {
                let i = STATE_NAMES.iter().position(|n| *n == name)?;
                &mut self.x0[i]
            }
        })
    }

    /// Value of the parameter or initial state `name` (see [`CirculationParams::field_mut`]).
    pub fn get(&self, name: &str) -> Option<f64> {
        self.clone().field_mut(name).map(|v| *v)
    }

    /// Sets the parameter or initial state `name` (SI; see [`CirculationParams::field_mut`]).
    /// Only refuses unknown names; call [`CirculationParams::validate`] for the values.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), CirculationError> {
        match self.field_mut(name) {
            Some(v) => {
                *v = value;
                Ok(())
            }
            None => Err(CirculationError::Parameter { name: name.to_string(), message: "no such parameter".to_string() }),
        }
    }

    /// Refuses nonsense, naming the parameter: non-finite values anywhere; R1..R8, C1..C6, L1..L4
    /// <= 0; R_l, R_r, Es, Ed, U0, V0 < 0; t_s <= 0 or t_s >= t_c; dt_max <= 0; negative initial
    /// ventricular volumes (x6, x12).
    pub fn validate(&self) -> Result<(), CirculationError> {
        let bad = |name: &str, message: String| Err(CirculationError::Parameter { name: name.to_string(), message });
        for (name, v) in self.named_values() {
            if !v.is_finite() {
                return bad(name, format!("must be finite, is {v}"));
            }
        }
        for (i, v) in self.x0.iter().enumerate() {
            if !v.is_finite() {
                return bad(STATE_NAMES[i], format!("initial {} must be finite, is {v}", STATE_DESCRIPTIONS[i]));
            }
        }
        for (name, v) in self.named_values() {
            let strictly_positive = matches!(name.as_bytes()[0], b'R' | b'C' | b'L') && name != "R_l" && name != "R_r";
            if strictly_positive && v <= 0.0 {
                return bad(name, format!("must be > 0, is {v}"));
            }
            let non_negative = matches!(name, "R_l" | "R_r" | "U0_l" | "Es_l" | "Ed_l" | "V0_l" | "U0_r" | "Es_r" | "Ed_r" | "V0_r");
            if non_negative && v < 0.0 {
                return bad(name, format!("must be >= 0, is {v}"));
            }
        }
        if self.t_c <= 0.0 {
            return bad("t_c", format!("cardiac period must be > 0, is {} s", self.t_c));
        }
        if self.t_s <= 0.0 || self.t_s >= self.t_c {
            return bad("t_s", format!("systole duration must satisfy 0 < t_s < t_c = {} s, is {} s", self.t_c, self.t_s));
        }
        if self.dt_max <= 0.0 {
            return bad("dt_max", format!("internal step must be > 0, is {} s", self.dt_max));
        }
        for i in [5, 11] {
            if self.x0[i] < 0.0 {
                return bad(STATE_NAMES[i], format!("initial {} must be >= 0, is {} m^3", STATE_DESCRIPTIONS[i], self.x0[i]));
            }
        }
        Ok(())
    }
}
