//! Quasi-1D arterial segment: the paper's Zhou-Fung membrane coupled to cross-section averaged flow
//! (DESIGN.md section 2), solved implicitly (variable-step BDF2, Newton with an analytic Jacobian,
//! block-tridiagonal solves). Pure Rust, no FMI: the FMU glue calls the [`Artery`] API below.
//!
//! - [`physics`]: pure functions (stretches (2.6), Zhou-Fung tensions (2.9), (2.10), stent profile (7.1),
//!   Laplace's law (5.4), linear wave speeds);
//! - [`discrete`]: the discrete equations (residual and analytic Jacobian);
//! - [`numerics`]: BDF2 coefficients, block-tridiagonal solver;
//! - this module: parameters, errors, the time-stepping driver and the static initialisation.
//!
//! SI units at this API. Internally the solver works in nondimensional units
//! ([`physics::Scales`]), converted once on the way in and out. See docs/artery-numerics.md.

// Comparisons are written `!(x > 0.0)` on purpose throughout: they also refuse NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod discrete;
pub mod numerics;
pub mod physics;
pub mod stability;

use discrete::{Grid, Mid, Mode};
use nalgebra::Vector4;
use numerics::{BlockTridiag, bdf_coefficients};
use physics::{Material, Scales};
use std::f64::consts::PI;

/// Parameters of the segment, SI units. Field names follow the paper; errors name them by their FMI
/// variable names (`c0`, `c1`, `c2`, `c3`, `R_star`, `L`, `L_star`, `rho`, `mu`, `n_cells`, `dt_max`,
/// `c_s`, `x_star`, `sigma`, `input_ramp`, `eta_w`).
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
    /// constant. The BDF step evaluates the inputs at its end, so when h <= dt_max (one internal step,
    /// e.g. the paper's coupling at 1e-4 s) this is exactly zero-order hold. With large
    /// communication steps it replaces the staircase of held inputs by a continuous, piecewise-linear
    /// input lagging by h: a step in p_u makes the inlet radius jump, which the discrete free-end
    /// conditions cannot follow, and staircases of ~5 mmHg steps (fmpy-size steps of 12.8 ms) excite
    /// oscillations that drive the axial tension at the inlet below zero (see docs/artery-numerics.md).
    /// 0 = pure zero-order hold always. Default 1 s (i.e. ramp over the whole communication step).
    pub input_ramp: f64,
    /// Kelvin-Voigt wall viscosity eta_w (s), not in the paper: the circumferential tension gets the
    /// viscous part eta_w c0 dlambda2/dt. Default 0 (elastic wall, as in the paper). 1e-4 s removes the
    /// growing oscillation of stented segments with a mean flow against a reflecting outlet
    /// (docs/artery-numerics.md section 11) and changes p and R at mid-length of the unstented coupled
    /// run by < 1e-3 (relative).
    #[serde(default)]
    pub eta_w: f64,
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
        ];
        for (name, v) in reals {
            if !v.is_finite() {
                return Err(perr(name, format!("must be finite, got {v}")));
            }
        }
        if self.n_cells < 4 {
            return Err(perr("n_cells", format!("must be >= 4, got {}", self.n_cells)));
        }
        if self.n_cells > 1_000_000 {
            return Err(perr("n_cells", format!("must be <= 1000000, got {}", self.n_cells)));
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
                return Err(perr(name, format!("must be > 0, got {v} {unit}").trim_end().to_string()));
            }
        }
        if !(self.input_ramp >= 0.0) {
            return Err(perr("input_ramp", format!("must be >= 0, got {} s", self.input_ramp)));
        }
        if !(self.eta_w >= 0.0) {
            return Err(perr("eta_w", format!("must be >= 0, got {} s", self.eta_w)));
        }
        if !(self.mu >= 0.0) {
            return Err(perr("mu", format!("must be >= 0, got {} Pa s", self.mu)));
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
        if !(self.x_star >= 0.0 && self.x_star <= self.length) {
            return Err(perr("x_star", format!("must lie in [0, L] = [0, {}] m, got {} m", self.length, self.x_star)));
        }
        Ok(())
    }

    /// The solver's unit scales for these parameters.
    pub fn scales(&self) -> Scales {
        Scales::new(self.c0, self.r_star, self.rho)
    }

    fn material(&self) -> Material {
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

/// Errors of the segment model.
#[derive(Debug, Clone, thiserror::Error, serde::Serialize, serde::Deserialize)]
pub enum ArteryError {
    #[error("invalid parameter {name}: {message}")]
    Parameter { name: String, message: String },
    #[error("invalid input {name}: {message}")]
    Input { name: String, message: String },
    #[error("solver failed at t = {time} s: {message}")]
    Solver { time: f64, message: String },
}

/// Counters of the solver (cumulative since construction).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SolverStats {
    /// accepted internal time steps
    pub steps: u64,
    /// Newton iterations of accepted and rejected time steps (each one Jacobian + one linear solve)
    pub newton_iterations: u64,
    /// rejected internal steps (Newton failure, retried with a smaller step)
    pub rejected_steps: u64,
    /// Newton iterations of static solves (equilibrate)
    pub static_iterations: u64,
    /// largest number of Newton iterations of one accepted step
    pub max_iterations_per_step: u32,
    /// Jacobian evaluations + block factorisations (time steps and static solves)
    pub jacobians: u64,
}

/// Scratch space of the solver (not part of the state; rebuilt on demand).
/// Solver workspace, serialised with the state so that a restored FMU state continues bit for bit
/// (the kept Jacobian factors of the simplified Newton iteration shape the next iterates).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct Work {
    grid: Grid,
    sys: BlockTridiag,
    mids: Vec<Mid>,
    y: Vec<Vector4<f64>>,
    hist_u: Vec<f64>,
    hist_a: Vec<f64>,
    /// `sys` holds valid factors of the Jacobian for the step key below
    jac: bool,
    /// (h, a0) of the kept Jacobian (the time-derivative entries depend on them)
    jac_key: (f64, f64),
    /// last observed contraction rate of the simplified Newton iteration (1 = unknown)
    theta: f64,
    /// steps since the contraction rate was last measured
    since_theta: u32,
}

/// Newton tolerance on the max-norm of the update in solver units (all unknowns are O(1) there).
const NEWTON_TOL: f64 = 1e-9;
const NEWTON_MAX_IT: usize = 12;
/// contraction rate above which the kept Jacobian is refreshed
const REFRESH_RATE: f64 = 0.2;
/// steps between measurements of the Newton contraction rate
const THETA_REFRESH: u32 = 8;
/// smallest internal step after rejections, as a fraction of dt_max
const MIN_STEP_FRACTION: f64 = 1.0 / 64.0;

/// The arterial segment: parameters, state at the last accepted step, BDF2 history.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Artery {
    params: ArteryParams,
    scales: Scales,
    time: f64,
    /// node profiles at the last accepted step, SI
    u: Vec<f64>,
    p: Vec<f64>,
    r: Vec<f64>,
    s: Vec<f64>,
    /// state one accepted step earlier (BDF2 history, predictor), SI; None after new/equilibrate
    prev: Option<History>,
    /// state two accepted steps earlier (quadratic predictor only)
    prev2: Option<History>,
    /// size of the step before the last one (s)
    prev_h: Option<f64>,
    /// inlet flow Q_u (m^3/s) of the last accepted step: the inlet flux of the discrete mass balance
    q_u: f64,
    /// inputs applied in the last accepted step (start of the input ramp of the next `advance`)
    p_u_applied: f64,
    q_d_applied: f64,
    /// size of the last accepted step (s); None after new/equilibrate (next step is BDF1)
    last_h: Option<f64>,
    /// net inflow int (Q_u - Q_d) dt since the last reset, accumulated with the scheme's own BDF weights (m^3)
    inflow: f64,
    inflow_prev: f64,
    /// discrete volume at the last reset (m^3)
    volume_ref: f64,
    stats: SolverStats,
    work: Option<Box<Work>>,
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct History {
    u: Vec<f64>,
    p: Vec<f64>,
    r: Vec<f64>,
    s: Vec<f64>,
}

fn check_input(name: &str, v: f64) -> Result<(), ArteryError> {
    if v.is_finite() { Ok(()) } else { Err(ArteryError::Input { name: name.to_string(), message: format!("must be finite, got {v}") }) }
}

impl Artery {
    /// Validate the parameters and build the unstressed state: p = 0, R = R*, S = x L*/L, u = 0, time 0.
    /// (With L* != L this is not an equilibrium; call [`Artery::equilibrate`] before stepping.)
    pub fn new(params: ArteryParams) -> Result<Self, ArteryError> {
        params.validate()?;
        let n = params.n_cells;
        let scales = params.scales();
        let mut a = Artery {
            u: vec![0.0; n + 1],
            p: vec![0.0; n + 1],
            r: vec![params.r_star; n + 1],
            s: (0..=n).map(|i| params.l_star * i as f64 / n as f64).collect(),
            scales,
            time: 0.0,
            prev: None,
            prev2: None,
            prev_h: None,
            last_h: None,
            q_u: 0.0,
            p_u_applied: 0.0,
            q_d_applied: 0.0,
            inflow: 0.0,
            inflow_prev: 0.0,
            volume_ref: 0.0,
            stats: SolverStats::default(),
            work: None,
            params,
        };
        a.volume_ref = a.volume();
        Ok(a)
    }

    fn build_work(&self) -> Work {
        let pr = &self.params;
        let sc = &self.scales;
        let n = pr.n_cells;
        let dx = pr.length / n as f64 / sc.length;
        let delta = pr.stent_delta();
        let (xs, sg) = (pr.x_star / sc.length, pr.sigma / sc.length);
        let grid = Grid {
            n,
            dx,
            c_mid: (0..n).map(|j| physics::stent_profile((j as f64 + 0.5) * dx, delta, xs, sg)).collect(),
            c_end: [physics::stent_profile(0.0, delta, xs, sg), physics::stent_profile(n as f64 * dx, delta, xs, sg)],
            mu: pr.mu / (pr.rho * sc.velocity * sc.length),
            l_star: pr.l_star / sc.length,
            mat: pr.material(),
            eta_w: pr.eta_w / sc.time,
        };
        Work {
            grid,
            sys: BlockTridiag::new(n + 1),
            mids: Vec::with_capacity(n),
            y: vec![Vector4::zeros(); n + 1],
            hist_u: vec![0.0; n + 1],
            hist_a: vec![0.0; n + 1],
            jac: false,
            jac_key: (0.0, 0.0),
            theta: 1.0,
            since_theta: 0,
        }
    }

    fn take_work(&mut self) -> Box<Work> {
        match self.work.take() {
            Some(w) => w,
            None => Box::new(self.build_work()),
        }
    }

    fn to_solver(&self, u: &[f64], p: &[f64], r: &[f64], s: &[f64], y: &mut [Vector4<f64>]) {
        let sc = &self.scales;
        for i in 0..y.len() {
            y[i] = Vector4::new(u[i] / sc.velocity, p[i] / sc.pressure, r[i] / sc.length, s[i] / sc.length);
        }
    }

    fn store_solver(&mut self, y: &[Vector4<f64>]) {
        let sc = self.scales;
        for i in 0..y.len() {
            self.u[i] = y[i][0] * sc.velocity;
            self.p[i] = y[i][1] * sc.pressure;
            self.r[i] = y[i][2] * sc.length;
            self.s[i] = y[i][3] * sc.length;
        }
    }

    // ------------------------------------------------------------------ time stepping

    /// Advance by `h` > 0 seconds with the inputs held constant: inlet pressure `p_u` (Pa; the total
    /// pressure p + rho u^2/2 of an inflow, the transmural pressure of an outflow, see
    /// [`discrete::inlet_head`]), outlet flow `q_d` (m^3/s). Internal steps are equal, at most dt_max, at most twice the previous
    /// step (BDF2 zero-stability), and land exactly on time + h. A step whose Newton iteration fails is
    /// retried with half the step, down to dt_max/64; if that fails, returns `Err(Solver)` with the state
    /// at the last accepted internal step (see [`Artery::time`]), which is consistent and resumable.
    pub fn advance(&mut self, h: f64, p_u: f64, q_d: f64) -> Result<(), ArteryError> {
        check_input("h", h)?;
        if !(h > 0.0) {
            return Err(ArteryError::Input { name: "h".into(), message: format!("step size must be > 0, got {h}") });
        }
        check_input("p_u", p_u)?;
        check_input("Q_d", q_d)?;
        let t0 = self.time;
        let dt_max = self.params.dt_max;
        let dt_min = dt_max * MIN_STEP_FRACTION;
        let mut done = 0.0;
        let mut fail_cap = f64::INFINITY;
        let (p_from, q_from) = (self.p_u_applied, self.q_d_applied);
        let t_ramp = self.params.input_ramp.min(h);
        let mut work = self.take_work();
        let result = loop {
            let remaining = h - done;
            if remaining <= 1e-12 * h {
                break Ok(());
            }
            let mut cap = dt_max.min(fail_cap);
            if let Some(hp) = self.last_h {
                cap = cap.min(2.0 * hp);
            }
            let m = (remaining / cap * (1.0 - 1e-12)).ceil().max(1.0);
            let dt = remaining / m;
            // input ramp (see ArteryParams::input_ramp): weight 1 = the new inputs
            let w = if m == 1.0 || t_ramp <= 0.0 { 1.0 } else { ((done + dt) / t_ramp).min(1.0) };
            let (p_app, q_app) = if w == 1.0 { (p_u, q_d) } else { (p_from + w * (p_u - p_from), q_from + w * (q_d - q_from)) };
            match self.step(&mut work, dt, p_app, q_app) {
                Ok(()) => {
                    self.p_u_applied = p_app;
                    self.q_d_applied = q_app;
                    done = if m == 1.0 { h } else { done + dt };
                    self.time = if m == 1.0 { t0 + h } else { t0 + done };
                    // let the step grow back after a rejection (ratio <= 2 is enforced via last_h)
                    fail_cap = f64::INFINITY;
                }
                Err(msg) => {
                    self.stats.rejected_steps += 1;
                    if dt * 0.5 < dt_min {
                        break Err(ArteryError::Solver {
                            time: self.time,
                            message: format!(
                                "Newton failed with internal step {dt:e} s (smallest allowed {dt_min:e} s = dt_max/64): {msg}{}",
                                self.compression_note()
                            ),
                        });
                    }
                    fail_cap = dt * 0.5;
                }
            }
        };
        self.work = Some(work);
        result
    }

    /// One implicit step of size `dt` (s). On success the state, history and inflow integral are
    /// updated; on failure nothing of `self` but the counters changes.
    fn step(&mut self, work: &mut Work, dt: f64, p_u: f64, q_d: f64) -> Result<(), String> {
        let sc = self.scales;
        let n = self.params.n_cells;
        let omega = match (&self.prev, self.last_h) {
            (Some(_), Some(hp)) => Some(dt / hp),
            _ => None,
        };
        let (a0, a1, a2) = bdf_coefficients(omega);
        let hs = dt / sc.time;
        let (uv, rv) = (sc.velocity, sc.length);
        // history terms and predictor (extrapolation through the last three, two or one states)
        {
            let Work { y, hist_u, hist_a, .. } = work;
            let (iu, ip, ir) = (1.0 / uv, 1.0 / sc.pressure, 1.0 / rv);
            let nd = |u: f64, p: f64, r: f64, s: f64| Vector4::new(u * iu, p * ip, r * ir, s * ir);
            let quad = match (&self.prev2, self.prev_h, self.last_h) {
                (Some(_), Some(h2), Some(h1)) if self.prev.is_some() => {
                    let h = dt;
                    Some(((h + h1) * (h + h1 + h2) / (h1 * (h1 + h2)), -h * (h + h1 + h2) / (h1 * h2), h * (h + h1) / ((h1 + h2) * h2)))
                }
                _ => None,
            };
            for i in 0..=n {
                let yn = nd(self.u[i], self.p[i], self.r[i], self.s[i]);
                let (un, rn) = (yn[0], yn[2]);
                match (&self.prev, omega) {
                    (Some(pv), Some(w)) => {
                        let ym = nd(pv.u[i], pv.p[i], pv.r[i], pv.s[i]);
                        let (um, rm) = (ym[0], ym[2]);
                        hist_u[i] = a1 * un + a2 * um;
                        hist_a[i] = a1 * rn * rn + a2 * rm * rm;
                        y[i] = match (quad, &self.prev2) {
                            (Some((l0, l1, l2)), Some(p2)) => yn * l0 + ym * l1 + nd(p2.u[i], p2.p[i], p2.r[i], p2.s[i]) * l2,
                            _ => yn + (yn - ym) * w,
                        };
                    }
                    _ => {
                        hist_u[i] = a1 * un;
                        hist_a[i] = a1 * rn * rn;
                        y[i] = yn;
                    }
                }
            }
            y[0][1] = p_u / sc.pressure - discrete::inlet_head(y[0][0]).0;
        }
        let mode = Mode::Dynamic { h: hs, a0, hist_u: &work.hist_u, hist_a: &work.hist_a, p_u: p_u / sc.pressure, q_d: q_d / sc.flow };
        let key = (hs, a0);
        if (key.0 - work.jac_key.0).abs() > 1e-10 * hs || (key.1 - work.jac_key.1).abs() > 1e-10 {
            work.jac = false;
        }
        work.jac_key = key;
        // the one-correction acceptance relies on the measured contraction rate: re-measure it (no
        // early acceptance) every THETA_REFRESH steps
        work.since_theta += 1;
        if work.since_theta >= THETA_REFRESH {
            work.theta = 1.0;
            work.since_theta = 0;
        }
        let its = newton(
            &work.grid,
            mode,
            &mut work.y,
            &mut work.sys,
            &mut work.mids,
            NEWTON_MAX_IT,
            NEWTON_TOL,
            &mut work.jac,
            true,
            &mut self.stats.jacobians,
            &mut work.theta,
        );
        let mut g_in = 0.0;
        if its.is_ok() {
            // the outlet condition pi R_n^2 u_n = Q_d exactly (Newton leaves it to the tolerance)
            let rn = work.y[n][2];
            work.y[n][0] = q_d / sc.flow / (PI * rn * rn);
            // inlet flux of the discrete mass balance (see discrete::inlet_flux)
            g_in = discrete::inlet_flux(&work.grid, hs, a0, &work.hist_a, &work.y);
            let r0 = work.y[0][2];
            // lumped inlet half cell: G_{1/2} + (dx/2) D_t A_0
            let half_cell = 0.5 * (r0 * r0 * work.y[0][0] + work.y[1][2] * work.y[1][2] * work.y[1][0])
                + 0.5 * work.grid.dx * (a0 * r0 * r0 + work.hist_a[0]) / hs;
            if !((g_in - half_cell).abs() <= 1e3 * NEWTON_TOL * (1.0 + half_cell.abs())) {
                return Err(format!(
                    "inlet flux inconsistent with the inlet half cell ({g_in:e} vs {half_cell:e}): Newton result not converged"
                ));
            }
        }
        match its {
            Ok(k) => {
                self.stats.newton_iterations += k as u64;
                self.stats.steps += 1;
                self.stats.max_iterations_per_step = self.stats.max_iterations_per_step.max(k as u32);
            }
            Err((k, msg)) => {
                self.stats.newton_iterations += k as u64;
                return Err(msg);
            }
        }
        // accept: rotate the history (prev2 <- prev <- current), reusing buffers
        let mut h = self.prev2.take().unwrap_or_else(|| History {
            u: vec![0.0; n + 1],
            p: vec![0.0; n + 1],
            r: vec![0.0; n + 1],
            s: vec![0.0; n + 1],
        });
        h.u.copy_from_slice(&self.u);
        h.p.copy_from_slice(&self.p);
        h.r.copy_from_slice(&self.r);
        h.s.copy_from_slice(&self.s);
        self.prev2 = self.prev.replace(h);
        self.prev_h = self.last_h;
        self.store_solver(&work.y);
        self.q_u = PI * g_in * sc.flow;
        // net inflow with the same BDF weights as the mass balance:
        // (a0 I_{n+1} + a1 I_n + a2 I_{n-1}) / h = Q_u^{n+1} - Q_d
        let qnet = self.q_u() - q_d;
        let inew = (dt * qnet - a1 * self.inflow - a2 * self.inflow_prev) / a0;
        self.inflow_prev = self.inflow;
        self.inflow = inew;
        self.last_h = Some(dt);
        Ok(())
    }

    // ------------------------------------------------------------------ static equilibrium

    /// Static equilibrium for the inputs `p_u` (Pa) and `q_d` (m^3/s), the paper's initialisation.
    /// Unstented inviscid wall: the uniform Laplace radius for p_u (scalar root of R p = T2 with
    /// lambda1 = L/L*), u = Q_d/(pi R^2), S = x L*/L (an exact steady state of the discrete equations).
    /// Otherwise (stent or mu > 0): Newton on the static equations, by continuation from the
    /// unstressed state: first the axial prestretch from L* = L to the given L* at p = 0, then the
    /// pressure (and flow) from 0 to the inputs. Resets the BDF history (next step is BDF1), the
    /// inflow integral and the reference volume. Time is unchanged.
    pub fn equilibrate(&mut self, p_u: f64, q_d: f64) -> Result<(), ArteryError> {
        check_input("p_u", p_u)?;
        check_input("Q_d", q_d)?;
        let sc = self.scales;
        let pr = self.params.clone();
        let n = pr.n_cells;
        let mat = pr.material();
        let mut work = self.take_work();
        let res = (|| -> Result<(), String> {
            let dx = work.grid.dx;
            let l1 = pr.length / pr.l_star;
            let lap = physics::laplace_stretch(p_u / sc.pressure, l1, 1.0, &mat);
            let uniform_ok = pr.stent_delta() == 0.0;
            if uniform_ok {
                let mut l2 = lap
                    .ok_or_else(|| format!("the wall collapses: no positive radius satisfies Laplace's law R p = T2 at p_u = {p_u} Pa"))?;
                // inflow: p_u is the total pressure at the inlet, p = p_u - rho u^2/2 with u = Q_d/(pi R^2)
                // (fixed point; the dynamic head is ~1e-3 of p, so it contracts at once)
                let pt = p_u / sc.pressure;
                let mut u = q_d / sc.flow / (PI * l2 * l2);
                let mut p = pt - discrete::inlet_head(u).0;
                for _ in 0..100 {
                    let l2n = physics::laplace_stretch(p, l1, 1.0, &mat)
                        .ok_or_else(|| format!("the wall collapses: no positive radius satisfies Laplace's law R p = T2 at p = {} Pa (p_u = {p_u} Pa minus the dynamic head)", p * sc.pressure))?;
                    let done = (l2n - l2).abs() <= 1e-15 * l2;
                    l2 = l2n;
                    u = q_d / sc.flow / (PI * l2 * l2);
                    p = pt - discrete::inlet_head(u).0;
                    if done {
                        break;
                    }
                }
                let ls = pr.l_star / sc.length;
                for i in 0..=n {
                    work.y[i] = Vector4::new(u, p, l2, ls * i as f64 / n as f64);
                }
                if pr.mu == 0.0 {
                    return Ok(());
                }
                // viscous through-flow: Newton from the uniform state
                let mode = Mode::Steady { p_u: p_u / sc.pressure, q_d: q_d / sc.flow };
                let mut y = work.y.clone();
                if let Ok(k) = newton(
                    &work.grid,
                    mode,
                    &mut y,
                    &mut work.sys,
                    &mut work.mids,
                    30,
                    1e-11,
                    &mut work.jac,
                    false,
                    &mut self.stats.jacobians,
                    &mut work.theta,
                ) {
                    self.stats.static_iterations += k as u64;
                    work.y = y;
                    return Ok(());
                }
            }
            // continuation from the unstressed state (uniform for any stiffness profile when L* = L)
            let l_target = pr.l_star / sc.length;
            let l_len = pr.length / sc.length;
            for i in 0..=n {
                work.y[i] = Vector4::new(0.0, 0.0, 1.0, i as f64 * dx);
            }
            let (pt, qt) = (p_u / sc.pressure, q_d / sc.flow);
            // phase 0: axial prestretch at p = 0; phase 1: pressure and flow
            for phase in 0..2 {
                if phase == 0 && l_target == l_len {
                    continue;
                }
                let mut s: f64 = 0.0;
                let mut ds: f64 = 0.125;
                while s < 1.0 {
                    let s_new = (s + ds).min(1.0);
                    let (pp, qq) = if phase == 0 { (0.0, 0.0) } else { (s_new * pt, s_new * qt) };
                    work.grid.l_star = if phase == 0 { l_len + s_new * (l_target - l_len) } else { l_target };
                    let mode = Mode::Steady { p_u: pp, q_d: qq };
                    let mut y = work.y.clone();
                    if phase == 0 {
                        for i in 0..=n {
                            y[i][3] = work.y[i][3] * work.grid.l_star / work.y[n][3];
                        }
                    }
                    y[0][1] = pp;
                    match newton(
                        &work.grid,
                        mode,
                        &mut y,
                        &mut work.sys,
                        &mut work.mids,
                        25,
                        1e-11,
                        &mut work.jac,
                        false,
                        &mut self.stats.jacobians,
                        &mut work.theta,
                    ) {
                        Ok(k) => {
                            self.stats.static_iterations += k as u64;
                            work.y = y;
                            s = s_new;
                            if k <= 5 {
                                ds = (ds * 1.5).min(0.25);
                            }
                        }
                        Err((k, msg)) => {
                            self.stats.static_iterations += k as u64;
                            ds *= 0.5;
                            if ds < 1e-5 {
                                return Err(format!(
                                    "static continuation stalled at {} = {:.6} of the target: {msg}",
                                    if phase == 0 { "prestretch" } else { "pressure" },
                                    s
                                ));
                            }
                        }
                    }
                }
            }
            work.grid.l_star = l_target;
            Ok(())
        })();
        let out = match res {
            Ok(()) => {
                self.store_solver(&work.y);
                // steady state: the flux is uniform, Q_u = pi R_0^2 u_0 = Q_d
                self.q_u = PI * self.r[0] * self.r[0] * self.u[0];
                self.p_u_applied = p_u;
                self.q_d_applied = q_d;
                self.prev = None;
                self.prev2 = None;
                self.prev_h = None;
                self.last_h = None;
                self.inflow = 0.0;
                self.inflow_prev = 0.0;
                self.volume_ref = self.volume();
                Ok(())
            }
            Err(message) => {
                work.grid.l_star = pr.l_star / sc.length;
                Err(ArteryError::Solver { time: self.time, message: format!("equilibrate(p_u = {p_u} Pa, Q_d = {q_d} m^3/s): {message}") })
            }
        };
        self.work = Some(work);
        out
    }

    // ------------------------------------------------------------------ outputs

    pub fn time(&self) -> f64 {
        self.time
    }
    /// Set the model time (e.g. the FMU start time); the state and history are unchanged.
    pub fn set_time(&mut self, t: f64) {
        self.time = t;
    }
    /// Inlet flow Q_u (m^3/s): the flux into the inlet half cell [0, dx/2] of the discrete mass
    /// balance, Q_u = pi ((R_0^2 u_0 + R_1^2 u_1)/2 + (dx/2) d(R_0^2)/dt) (BDF derivative), evaluated
    /// as dV/dt + Q_d so that the discrete volume changes exactly by the boundary fluxes. It differs
    /// from pi R_0^2 u_0 by O(dx) (see [`Artery::q_u_node`]). After `equilibrate`: pi R_0^2 u_0 = Q_d.
    pub fn q_u(&self) -> f64 {
        self.q_u
    }
    /// pi R_0^2 u_0 (m^3/s), the inlet node's own flow (diagnostic).
    pub fn q_u_node(&self) -> f64 {
        PI * self.r[0] * self.r[0] * self.u[0]
    }
    /// Outlet transmural pressure p_d = p_n (Pa).
    pub fn p_d(&self) -> f64 {
        self.p[self.params.n_cells]
    }
    fn mid(&self, v: &[f64]) -> f64 {
        let n = self.params.n_cells;
        if n.is_multiple_of(2) { v[n / 2] } else { 0.5 * (v[n / 2] + v[n / 2 + 1]) }
    }
    pub fn u_mid(&self) -> f64 {
        self.mid(&self.u)
    }
    pub fn p_mid(&self) -> f64 {
        self.mid(&self.p)
    }
    pub fn r_mid(&self) -> f64 {
        self.mid(&self.r)
    }
    pub fn s_mid(&self) -> f64 {
        self.mid(&self.s)
    }
    /// Discrete segment volume V = pi dx sum_i w_i R_i^2 (m^3), w = (3/8, 9/8, 1, ..., 1, 9/8, 3/8): the
    /// sum over the control volumes of the mass balance (inner cells [x_{i-1/2}, x_{i+1/2}], end half
    /// cells with the average of a linear profile), the quantity it conserves.
    pub fn volume(&self) -> f64 {
        let n = self.params.n_cells;
        let dx = self.params.length / n as f64;
        let mut s = 0.0;
        for (i, w) in discrete::volume_weights(n) {
            s += w * self.r[i] * self.r[i];
        }
        PI * dx * s
    }
    /// Net inflow int (Q_u - Q_d) dt (m^3) since the last reset (`new` or `equilibrate`), accumulated with
    /// the BDF weights of the scheme, so that `volume() - volume_at_reset() == net_inflow()` to round-off
    /// and the Newton tolerance.
    pub fn net_inflow(&self) -> f64 {
        self.inflow
    }
    /// The discrete volume at the last reset (m^3).
    pub fn volume_at_reset(&self) -> f64 {
        self.volume_ref
    }
    pub fn x(&self) -> Vec<f64> {
        let n = self.params.n_cells;
        (0..=n).map(|i| self.params.length * i as f64 / n as f64).collect()
    }
    pub fn u(&self) -> &[f64] {
        &self.u
    }
    pub fn p(&self) -> &[f64] {
        &self.p
    }
    pub fn r(&self) -> &[f64] {
        &self.r
    }
    pub fn s(&self) -> &[f64] {
        &self.s
    }
    pub fn params(&self) -> &ArteryParams {
        &self.params
    }
    pub fn stats(&self) -> SolverStats {
        self.stats
    }

    /// A note for error messages when the last good state has (almost) no axial tension somewhere.
    fn compression_note(&self) -> String {
        let t1 = self.axial_tension();
        let (j, tmin) = t1.iter().enumerate().fold((0, f64::INFINITY), |m, (j, &v)| if v < m.1 { (j, v) } else { m });
        let tmax = t1.iter().cloned().fold(0.0f64, f64::max);
        if tmin < 0.05 * tmax {
            let x = (j as f64 + 0.5) * self.params.length / self.params.n_cells as f64;
            format!(
                "; at the last good time the axial tension T1 is {tmin:.3e} N/m at x = {x:.4e} m (max {tmax:.3e} N/m): a membrane without axial tension is ill-posed (-R'' T1 anti-diffusive); an axial prestretch L_star < L keeps T1 > 0"
            )
        } else {
            String::new()
        }
    }

    /// Axial tension T1 (N/m) at the n mid-points of the current state (diagnostic: T1 < 0 means axial
    /// compression, where the membrane equations are ill-posed).
    pub fn axial_tension(&self) -> Vec<f64> {
        let w = self.build_work();
        let mut y = vec![Vector4::zeros(); self.params.n_cells + 1];
        self.to_solver(&self.u, &self.p, &self.r, &self.s, &mut y);
        (0..self.params.n_cells)
            .map(|j| match discrete::midpoint(&y[j], &y[j + 1], w.grid.dx, w.grid.c_mid[j], &w.grid.mat, false) {
                Ok(m) => m.t1 * self.scales.tension,
                Err(_) => f64::NAN,
            })
            .collect()
    }
}

/// Damped Newton's method (error-oriented, after Deuflhard's NLEQ-ERR) on the assembled system, with
/// the analytic Jacobian and its block factorisation kept between calls while it works (simplified
/// Newton). `jac` tells whether `sys` holds valid factors.
///
/// Each iteration: correction d = -J^{-1} F(y); trial y + lambda d; simplified correction
/// d' = -J^{-1} F(y + lambda d) with the same factors. The trial is accepted if the natural
/// monotonicity test |d'| <= (1 - lambda/4) |d| holds; otherwise the Jacobian is refreshed at y (if
/// it was not fresh) or lambda is halved (down to 1/64). After acceptance, d' is the next correction
/// (no new residual needed) unless the contraction rate |d'|/|d| exceeds `REFRESH_RATE` (or
/// `reuse` is false), in which case the Jacobian is refreshed. Converged when, with a full step,
/// |d'| < tol or the estimated remaining error rate/(1-rate) |d'| < tol; d' is then applied.
/// The count returned (and used against `max_it`) is the number of residual evaluations.
#[allow(clippy::too_many_arguments)]
fn newton(
    g: &Grid,
    mode: Mode,
    y: &mut [Vector4<f64>],
    sys: &mut BlockTridiag,
    mids: &mut Vec<Mid>,
    max_it: usize,
    tol: f64,
    jac: &mut bool,
    reuse: bool,
    nfac: &mut u64,
    theta_prev: &mut f64,
) -> Result<usize, (usize, String)> {
    let norm = |d: &[Vector4<f64>]| d.iter().fold(0.0f64, |m, v| m.max(v.amax()));
    let mut evals = 0usize;
    // the correction -J^{-1} F(y) into `out`, refreshing the Jacobian if asked or needed
    let mut correction = |y: &[Vector4<f64>],
                          refresh: bool,
                          sys: &mut BlockTridiag,
                          mids: &mut Vec<Mid>,
                          jac: &mut bool,
                          evals: &mut usize,
                          out: &mut Vec<Vector4<f64>>|
     -> Result<(), String> {
        let refresh = refresh || !*jac;
        *evals += 1;
        if let Err(m) = discrete::assemble(g, mode, y, sys, mids, refresh) {
            if refresh {
                *jac = false;
            }
            return Err(m);
        }
        if refresh {
            if !sys.factor() {
                *jac = false;
                return Err("singular or non-finite Newton matrix".into());
            }
            *jac = true;
            *nfac += 1;
        }
        let mut b = std::mem::take(&mut sys.rhs);
        let ok = sys.solve_factored(&mut b);
        std::mem::swap(out, &mut b);
        sys.rhs = b;
        if ok { Ok(()) } else { Err("non-finite Newton correction".into()) }
    };
    let m = y.len();
    let mut d = vec![Vector4::zeros(); m];
    let mut dbar = vec![Vector4::zeros(); m];
    let mut trial = vec![Vector4::zeros(); m];
    let mut fresh = !*jac || !reuse;
    correction(y, !reuse, sys, mids, jac, &mut evals, &mut d).map_err(|e| (evals, e))?;
    let mut nd = norm(&d);
    // first correction: accept with the contraction rate of the previous iterations (Hairer & Wanner's
    // estimate eta |d|, eta = theta/(1 - theta)) when the kept Jacobian is in use
    let th = *theta_prev;
    if nd < tol || (reuse && !fresh && th < 0.5 && th / (1.0 - th) * nd < tol) {
        for (yi, di) in y.iter_mut().zip(&d) {
            *yi += di;
        }
        return Ok(evals);
    }
    let mut lambda: f64 = 1.0;
    loop {
        if evals >= max_it {
            *jac = false;
            return Err((evals, format!("Newton did not converge in {max_it} residual evaluations (last correction {nd:.3e})")));
        }
        for ((t, yi), di) in trial.iter_mut().zip(y.iter()).zip(&d) {
            *t = yi + di * lambda;
        }
        let theta = match correction(&trial, false, sys, mids, jac, &mut evals, &mut dbar) {
            Ok(()) => norm(&dbar) / nd,
            Err(_) => f64::INFINITY,
        };
        if lambda == 1.0 && theta.is_finite() {
            *theta_prev = theta.min(1.0);
        }
        if theta <= 1.0 - lambda / 4.0 {
            y.copy_from_slice(&trial);
            let nbar = theta * nd;
            if lambda == 1.0 && (nbar < tol || (theta < 0.5 && theta / (1.0 - theta) * nbar < tol)) {
                for (yi, di) in y.iter_mut().zip(&dbar) {
                    *yi += di;
                }
                return Ok(evals);
            }
            if theta > REFRESH_RATE || lambda < 1.0 || !reuse {
                correction(y, true, sys, mids, jac, &mut evals, &mut d).map_err(|e| (evals, e))?;
                fresh = true;
            } else {
                std::mem::swap(&mut d, &mut dbar);
                fresh = false;
            }
            nd = norm(&d);
            if nd < tol {
                for (yi, di) in y.iter_mut().zip(&d) {
                    *yi += di;
                }
                return Ok(evals);
            }
            lambda = (2.0 * lambda).min(1.0);
        } else if !fresh {
            correction(y, true, sys, mids, jac, &mut evals, &mut d).map_err(|e| (evals, e))?;
            nd = norm(&d);
            fresh = true;
        } else {
            lambda *= 0.5;
            if lambda < 1.0 / 64.0 {
                *jac = false;
                return Err((
                    evals,
                    format!(
                        "damped Newton failed: no acceptable step down to lambda = 1/64 (correction {nd:.3e}, contraction {theta:.3e})"
                    ),
                ));
            }
        }
    }
}
