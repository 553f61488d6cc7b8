//! Parameters of the segment ([`ArteryParams`]): SI values, defaults of the paper, validation that
//! names the FMI variable, and the derived quantities (solver scales, stent contrast, Laplace state and
//! linear wave speeds).

use super::ArteryError;
use super::physics::{self, Material, Scales};

/// Parameters of the segment, SI units. Field names follow the paper; errors name them by their FMI
/// variable names (`c0`, `c1`, `c2`, `c3`, `R_star`, `L`, `L_star`, `rho`, `mu`, `n_cells`, `dt_max`,
/// `c_s`, `x_star`, `sigma`, `input_ramp`, `eta_w`, `rtol`, `atol`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ArteryParams {
    /// Zhou-Fung stiffness c0 (N/m); paper 2e5 dyn/cm = 200 N/m
    pub c0: f64,
    /// Zhou-Fung constants (nondimensional): 0.38, 0.26, 0.046
    pub c1: f64,
    pub c2: f64,
    pub c3: f64,
    /// unstressed radius R* (m): 0.008
    pub r_star: f64,
    /// segment length L (m): 0.08
    pub length: f64,
    /// undeformed wall length L* (m): S(L) = L*. L* = L (paper) means no axial prestretch;
    /// L* = L/1.2 is the axial prestretch recommended for stented runs (docs/artery-numerics.md)
    pub l_star: f64,
    /// blood density rho (kg/m^3): 1050
    pub rho: f64,
    /// blood viscosity mu (Pa s): 0 (paper)
    pub mu: f64,
    /// number of cells n (n + 1 nodes): 800
    pub n_cells: usize,
    /// largest internal time step (s): 1e-4
    pub dt_max: f64,
    /// stent stiffness c_s (N/m); c_s = c0 means no stent
    pub c_s: f64,
    /// stent centre x* (m): 0.04
    pub x_star: f64,
    /// stent half-length sigma (m): 0.01
    pub sigma: f64,
    /// input ramp T_r (s), not in the paper: within one `advance(h, ..)` the inputs go linearly from
    /// the previously applied values to the new ones over the first min(T_r, h) seconds, then stay
    /// constant. The BDF step evaluates the inputs at its end, so when h <= dt_max (one internal step)
    /// this is exactly zero-order hold; with larger communication steps the held staircase becomes a
    /// continuous, piecewise-linear input lagging by h. 0 = pure zero-order hold always. Default 1 s
    /// (ramp over the whole communication step). Why, and what it measures: docs/artery-numerics.md
    /// section 4.
    pub input_ramp: f64,
    /// Kelvin-Voigt wall viscosity eta_w (s), not in the paper: the circumferential tension gets the
    /// viscous part eta_w c0 dlambda2/dt. Default 0 (elastic wall, as in the paper). What it does to
    /// stented and unstented coupled runs, measured: docs/artery-numerics.md section 11.
    pub eta_w: f64,
    /// Relative tolerance of the error-controlled time stepping, not in the paper. 0 (default):
    /// fixed internal steps of dt_max as in the paper (a communication step of h is
    /// ceil(h/dt_max) equal steps). > 0: the variable-step BDF2 controls its local error
    /// (predictor-corrector estimate, weighted RMS over all unknowns in the solver's units) to
    /// rtol |y| + atol, dt_max stays the largest step. docs/artery-numerics.md section 12.
    pub rtol: f64,
    /// Absolute tolerance of the error control, in the solver's units (velocity in units of
    /// sqrt(c0/(rho R*)), pressure of c0/R*, R and S of R*: the unknowns are O(1) there).
    /// 0 (default): equal to rtol. Only with rtol > 0.
    pub atol: f64,
    /// The wall law (not in the paper's model): the Zhou-Fung membrane (default) or the standard
    /// tube law of the 1D literature (Boileau et al. 2015; docs/benchmark.md).
    pub wall_law: WallLaw,
    /// Tube law: Young's modulus E (Pa), wall thickness h (m), diastolic radius r_d (m) and pressure
    /// P_d (Pa): P = P_d + beta/A_d (sqrt(A) - sqrt(A_d)), beta = (4/3) sqrt(pi) E h, A_d = pi r_d^2.
    pub e_wall: f64,
    pub h_wall: f64,
    pub r_d: f64,
    pub p_dia: f64,
    /// Tube law: friction -2 (zeta + 2) pi mu U per unit length (zeta = 2: Poiseuille, the membrane's).
    pub zeta: f64,
    /// Tube law: momentum-flux coefficient alpha (1: flat profile).
    pub alpha: f64,
    /// The inlet condition: the pressure p_u (the paper's) or a prescribed flow.
    pub inlet: InletCondition,
    /// The outlet condition: the flow Q_d (the paper's) or a three-element Windkessel in the unit.
    pub outlet: OutletCondition,
    /// The outlet Windkessel R1 - C - R2 to the pressure p_out (SI: Pa s/m^3, m^3/Pa, Pa s/m^3, Pa);
    /// C = 0 is the resistance R1 + R2.
    pub wk_r1: f64,
    pub wk_c: f64,
    pub wk_r2: f64,
    pub wk_p_out: f64,
}

/// The wall law of [`ArteryParams::wall_law`] (FMI Integer `wall_law`: 0, 1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum WallLaw {
    /// 0: the paper's Zhou-Fung membrane, moving radially and axially
    #[default]
    Membrane,
    /// 1: the tube law P = P_d + beta/A_d (sqrt(A) - sqrt(A_d)), no axial wall motion
    Tube,
}

/// The inlet condition of [`ArteryParams::inlet`] (FMI Integer `inlet`: 0, 1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum InletCondition {
    /// 0: the inlet pressure p_u (total pressure of an inflow)
    #[default]
    Pressure,
    /// 1: the inlet flow Q_in, imposed weakly with a half-cell mass balance (exact influx)
    Flow,
}

/// The outlet condition of [`ArteryParams::outlet`] (FMI Integer `outlet`: 0, 1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum OutletCondition {
    /// 0: the outlet flow Q_d from the partner
    #[default]
    Flow,
    /// 1: the three-element Windkessel wk_r1, wk_c, wk_r2, wk_p_out, solved with the segment
    Windkessel,
}

impl Default for ArteryParams {
    fn default() -> Self {
        ArteryParams {
            c0: 200.0,
            c1: 0.38,
            c2: 0.26,
            c3: 0.046,
            r_star: 0.008,
            length: 0.08,
            l_star: 0.08,
            rho: 1050.0,
            mu: 0.0,
            n_cells: 800,
            dt_max: 1e-4,
            c_s: 200.0,
            x_star: 0.04,
            sigma: 0.01,
            input_ramp: 1.0,
            eta_w: 0.0,
            rtol: 0.0,
            atol: 0.0,
            wall_law: WallLaw::Membrane,
            e_wall: 400e3,
            h_wall: 1.5e-3,
            r_d: 0.01,
            p_dia: 0.0,
            zeta: 2.0,
            alpha: 1.0,
            inlet: InletCondition::Pressure,
            outlet: OutletCondition::Flow,
            wk_r1: 0.0,
            wk_c: 0.0,
            wk_r2: 0.0,
            wk_p_out: 0.0,
        }
    }
}

fn perr(name: &str, message: impl Into<String>) -> ArteryError {
    ArteryError::Parameter { name: name.to_string(), message: message.into() }
}

impl ArteryParams {
    /// Refuse every parameter set that makes no sense, naming the (FMI) parameter.
    pub fn validate(&self) -> Result<(), ArteryError> {
        let reals = [
            ("c0", self.c0),
            ("c1", self.c1),
            ("c2", self.c2),
            ("c3", self.c3),
            ("R_star", self.r_star),
            ("L", self.length),
            ("L_star", self.l_star),
            ("rho", self.rho),
            ("mu", self.mu),
            ("dt_max", self.dt_max),
            ("c_s", self.c_s),
            ("x_star", self.x_star),
            ("sigma", self.sigma),
            ("input_ramp", self.input_ramp),
            ("eta_w", self.eta_w),
            ("rtol", self.rtol),
            ("atol", self.atol),
            ("E", self.e_wall),
            ("h", self.h_wall),
            ("r_d", self.r_d),
            ("P_dia", self.p_dia),
            ("zeta", self.zeta),
            ("alpha", self.alpha),
            ("R1", self.wk_r1),
            ("C", self.wk_c),
            ("R2", self.wk_r2),
            ("p_out", self.wk_p_out),
        ];
        for (name, v) in reals {
            if !v.is_finite() {
                return Err(perr(name, format!("must be finite, is {v}")));
            }
        }
        if self.n_cells < 4 {
            return Err(perr("n_cells", format!("must be at least 4, is {}", self.n_cells)));
        }
        if self.n_cells > 1_000_000 {
            return Err(perr("n_cells", format!("must be <= 1000000, is {}", self.n_cells)));
        }
        let positive = [
            ("c0", self.c0, "N/m"),
            ("c1", self.c1, ""),
            ("R_star", self.r_star, "m"),
            ("L", self.length, "m"),
            ("L_star", self.l_star, "m"),
            ("rho", self.rho, "kg/m^3"),
            ("dt_max", self.dt_max, "s"),
            ("c_s", self.c_s, "N/m"),
            ("sigma", self.sigma, "m"),
        ];
        for (name, v, unit) in positive {
            if !(v > 0.0) {
                return Err(perr(name, format!("must be > 0, is {v} {unit}").trim_end().to_string()));
            }
        }
        if !(self.input_ramp >= 0.0) {
            return Err(perr("input_ramp", format!("must be >= 0, is {} s", self.input_ramp)));
        }
        if !(self.eta_w >= 0.0) {
            return Err(perr("eta_w", format!("must be >= 0, is {} s", self.eta_w)));
        }
        if !(self.rtol >= 0.0 && self.rtol <= 0.1) {
            return Err(perr("rtol", format!("must lie in [0, 0.1] (0: fixed steps of dt_max), is {}", self.rtol)));
        }
        if !(self.atol >= 0.0 && self.atol <= 0.1) {
            return Err(perr("atol", format!("must lie in [0, 0.1] (0: equal to rtol), is {}", self.atol)));
        }
        if self.atol > 0.0 && self.rtol == 0.0 {
            return Err(perr(
                "atol",
                format!("is {} but rtol is 0 (fixed steps): the absolute tolerance is used only with error control (rtol > 0)", self.atol),
            ));
        }
        if !(self.mu >= 0.0) {
            return Err(perr("mu", format!("must be >= 0, is {} Pa s", self.mu)));
        }
        let det = self.c1 * self.c2 - self.c3 * self.c3;
        if !(det > 0.0) {
            return Err(perr(
                "c3",
                format!(
                    "the strain energy must be convex at the unstressed state: c1 c2 - c3^2 = {det} must be > 0 (c1 = {}, c2 = {}, c3 = {})",
                    self.c1, self.c2, self.c3
                ),
            ));
        }
        self.validate_tube_and_ends()?;
        if !(self.x_star >= 0.0 && self.x_star <= self.length) {
            return Err(perr("x_star", format!("must lie in [0, L] = [0, {}] m, is {} m", self.length, self.x_star)));
        }
        Ok(())
    }

    /// The checks of the tube law and of the end conditions: positive E, h, r_d; zeta > -1 (a
    /// friction that does not accelerate); 1 <= alpha <= 4/3 (flat to Poiseuille profile); the tube
    /// law's parameters at their defaults with the membrane (they would be ignored); a Windkessel
    /// with R1 > 0 and C, R2 >= 0.
    fn validate_tube_and_ends(&self) -> Result<(), ArteryError> {
        if self.wall_law == WallLaw::Tube {
            for (name, v, unit) in [("E", self.e_wall, "Pa"), ("h", self.h_wall, "m"), ("r_d", self.r_d, "m")] {
                if !(v > 0.0) {
                    return Err(perr(name, format!("must be > 0, is {v} {unit}")));
                }
            }
            if !(self.zeta > -1.0) {
                return Err(perr("zeta", format!("must be > -1 (friction -2 (zeta + 2) pi mu U must resist the flow), is {}", self.zeta)));
            }
            if !(self.alpha >= 1.0 && self.alpha <= 4.0 / 3.0) {
                return Err(perr("alpha", format!("must lie in [1, 4/3] (flat to Poiseuille velocity profile), is {}", self.alpha)));
            }
            if self.c_s != self.c0 {
                return Err(perr(
                    "c_s",
                    "the stent (c_s != c0) is a stiffening of the Zhou-Fung membrane; the tube law has none (wall_law = 1)",
                ));
            }
            if self.eta_w != 0.0 {
                return Err(perr(
                    "eta_w",
                    "the Kelvin-Voigt wall viscosity is a term of the membrane; the tube law is elastic (wall_law = 1)",
                ));
            }
        } else {
            let defaults = ArteryParams::default();
            for (name, v, d) in [("zeta", self.zeta, defaults.zeta), ("alpha", self.alpha, defaults.alpha)] {
                if v != d {
                    return Err(perr(
                        name,
                        format!(
                            "is {v}, but only the tube law (wall_law = 1) uses it: the membrane has the Poiseuille friction (zeta = 2) and alpha = 1"
                        ),
                    ));
                }
            }
        }
        if self.outlet == OutletCondition::Windkessel {
            for (name, v) in [("R1", self.wk_r1), ("C", self.wk_c), ("R2", self.wk_r2)] {
                if !(v >= 0.0) {
                    return Err(perr(name, format!("must be >= 0, is {v}")));
                }
            }
            if !(self.wk_r1 > 0.0) {
                return Err(perr(
                    "R1",
                    format!(
                        "must be > 0 with the Windkessel outlet (outlet = 1), is {}: the proximal resistance carries the outflow (a two-element Windkessel is not supported)",
                        self.wk_r1
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The tube law's stiffness dP/dR = (4/3) E h / r_d^2 (Pa/m): P = P_d + k (R - r_d) for A = pi R^2.
    pub fn tube_stiffness(&self) -> f64 {
        4.0 / 3.0 * self.e_wall * self.h_wall / (self.r_d * self.r_d)
    }

    /// The tube law's linear wave speed at the radius r (m/s): c^2 = (A/rho) dP/dA = k r/(2 rho).
    pub fn tube_wave_speed(&self, r: f64) -> f64 {
        (self.tube_stiffness() * r / (2.0 * self.rho)).sqrt()
    }

    /// The absolute tolerance of the error control: `atol`, or `rtol` when `atol` is 0.
    pub fn atol_effective(&self) -> f64 {
        if self.atol > 0.0 { self.atol } else { self.rtol }
    }

    /// The solver's unit scales for these parameters.
    /// The membrane's are c0, R*; the tube law's the tension E h and the diastolic radius r_d (so that
    /// the tube law reads p = p_d + (4/3)(R - 1) in them).
    pub fn scales(&self) -> Scales {
        match self.wall_law {
            WallLaw::Membrane => Scales::new(self.c0, self.r_star, self.rho),
            WallLaw::Tube => Scales::new(self.e_wall * self.h_wall, self.r_d, self.rho),
        }
    }

    /// The undeformed length of the wall: L* (membrane), L (tube law: no axial motion).
    pub fn wall_length(&self) -> f64 {
        match self.wall_law {
            WallLaw::Membrane => self.l_star,
            WallLaw::Tube => self.length,
        }
    }

    pub(crate) fn material(&self) -> Material {
        Material { c1: self.c1, c2: self.c2, c3: self.c3 }
    }

    /// Stent contrast delta = (c_s - c0)/c0 of (7.1).
    pub fn stent_delta(&self) -> f64 {
        (self.c_s - self.c0) / self.c0
    }

    /// Linear wave speed about the unstressed state, paper (3.11), m/s:
    /// gamma = sqrt(c0 (c1 c2 - c3^2)/(c1 rho R*)).
    pub fn gamma_unstressed(&self) -> f64 {
        physics::gamma_unstressed(&self.material()) * self.scales().velocity
    }

    /// Uniform Laplace state of the unstented wall at transmural pressure `p` (Pa) with the axial stretch
    /// L/L*: returns the radius (m), or None if the wall collapses (no positive root).
    pub fn laplace_radius(&self, p: f64) -> Option<f64> {
        let sc = self.scales();
        physics::laplace_stretch(p / sc.pressure, self.length / self.l_star, 1.0, &self.material()).map(|l2| l2 * self.r_star)
    }

    /// The reference characteristic impedance c/R^2 of the outlet penalty (solver units: rho = 1,
    /// A = R^2): c and R of the uniform Laplace state at `discrete::ZC_REFERENCE_PRESSURE` (at the
    /// unstressed state, pressure 0, if the wall has no Laplace root there).
    pub fn reference_impedance(&self) -> f64 {
        let sc = self.scales();
        if self.wall_law == WallLaw::Tube {
            // c/R^2 at the diastolic state, R = r_d = 1 in solver units
            return self.tube_wave_speed(self.r_d) / sc.velocity;
        }
        let p = super::discrete::ZC_REFERENCE_PRESSURE;
        let (p, (c, _)) = match self.laplace_wave_speed(p) {
            Some(v) => (p, v),
            None => (0.0, self.laplace_wave_speed(0.0).unwrap_or((sc.velocity, 0.0))),
        };
        let r = self.laplace_radius(p).unwrap_or(self.r_star);
        (c / sc.velocity) / (r / sc.length).powi(2)
    }

    /// Long-wave linear speed (m/s) about the uniform Laplace state at pressure `p` (Pa), unstented
    /// wall, zero mean flow (docs/artery-linearisation.md). Also returns the axial tension T1 (N/m)
    /// of that state. None if the wall collapses.
    pub fn laplace_wave_speed(&self, p: f64) -> Option<(f64, f64)> {
        let sc = self.scales();
        let l1 = self.length / self.l_star;
        let l2 = physics::laplace_stretch(p / sc.pressure, l1, 1.0, &self.material())?;
        let (c, _, t1) = physics::prestressed_speed(l1, l2, 1.0, &self.material());
        Some((c * sc.velocity, t1 * sc.tension))
    }
}
