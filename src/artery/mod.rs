//! Quasi-1D arterial segment: the paper's Zhou-Fung membrane coupled to cross-section averaged flow
//! (../shared/DESIGN.md section 2), solved implicitly (variable-step BDF2, Newton with an analytic Jacobian,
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

pub mod discrete;
mod equilibrium;
pub mod newton;
pub mod numerics;
mod params;
pub mod physics;
pub mod stability;

pub use params::{ArteryParams, InletCondition, OutletCondition, WallLaw};

use discrete::{Grid, Mode};
use nalgebra::Vector4;
use newton::{NewtonCount, NewtonOptions, NewtonWork};
use numerics::bdf_coefficients;
use physics::Scales;
use std::f64::consts::PI;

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
    /// steps rejected by the local error test (error control, `rtol` > 0); included in `rejected_steps`
    pub error_test_failures: u64,
    /// smallest and largest accepted internal step (s); 0 before the first step
    pub smallest_step: f64,
    pub largest_step: f64,
}

impl SolverStats {
    /// Counts a Newton solve of a time step (accepted or rejected).
    fn record_step_newton(&mut self, c: &NewtonCount) {
        self.newton_iterations += c.evals as u64;
        self.jacobians += c.factorisations;
    }
    /// Counts a Newton solve of the static equilibrium.
    fn record_static_newton(&mut self, c: &NewtonCount) {
        self.static_iterations += c.evals as u64;
        self.jacobians += c.factorisations;
    }
    /// Counts an accepted step of size `dt`.
    fn record_step_size(&mut self, dt: f64) {
        self.smallest_step = if self.smallest_step == 0.0 { dt } else { self.smallest_step.min(dt) };
        self.largest_step = self.largest_step.max(dt);
    }
}

/// Solver workspace, serialised with the state so that a restored FMU state continues bit for bit
/// (the kept Jacobian factors of the simplified Newton iteration shape the next iterates).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct Work {
    grid: Grid,
    newton: NewtonWork,
    y: Vec<Vector4<f64>>,
    hist_u: Vec<f64>,
    hist_a: Vec<f64>,
    /// (h, a0) of the kept Jacobian (the time-derivative entries depend on them)
    jac_key: (f64, f64),
    /// steps since the contraction rate was last measured
    since_theta: u32,
    /// the predictor of the step being solved (error control only; scratch, not state)
    #[serde(skip)]
    pred: Vec<Vector4<f64>>,
    /// (unit tests only) a looser Newton tolerance than NEWTON_TOL, so that a test can make Newton
    /// return a state that is not converged and reach the guard on the inlet flux
    #[cfg(test)]
    #[serde(skip)]
    newton_tol: Option<f64>,
}

/// Newton tolerance on the max-norm of the update in solver units (all unknowns are O(1) there).
const NEWTON_TOL: f64 = 1e-9;
const NEWTON_MAX_IT: usize = 12;
/// steps between measurements of the Newton contraction rate
const THETA_REFRESH: u32 = 8;
/// smallest internal step after rejections, as a fraction of dt_max
const MIN_STEP_FRACTION: f64 = 1.0 / 64.0;
/// Relative tolerance of the sub-step count of a communication step: h <= m dt_max (1 + SUBSTEP_TOL)
/// is m equal sub-steps (each then up to SUBSTEP_TOL longer than dt_max).
const SUBSTEP_TOL: f64 = 1e-9;

/// Error control (`rtol` > 0): the first internal step after a reset is dt_max times this (the
/// first two steps have no error estimate: BDF1, then BDF2 with a linear predictor).
const START_FRACTION: f64 = 1.0 / 16.0;
/// Error control: safety factor and the bounds of the step-size ratio of the controller
/// h_new = h min(MAX_GROWTH, max(MIN_SHRINK, SAFETY err^(-1/3))); MAX_GROWTH 2 is also the BDF2
/// zero-stability bound the fixed-step driver keeps.
const SAFETY: f64 = 0.9;
const MAX_GROWTH: f64 = 2.0;
const MIN_SHRINK: f64 = 0.2;
/// Error control: smallest internal step as a fraction of dt_max.
const MIN_STEP_FRACTION_CONTROLLED: f64 = 1.0 / 1048576.0;

/// The outlet Windkessel's step ([`Artery::windkessel_step`]): (p0, r_eff, Some((k1, k2)) or None
/// when p_c = p_out).
type WindkesselStep = (f64, f64, Option<(f64, f64)>);

/// Why an internal step was not accepted.
enum StepRejection {
    /// the Newton iteration failed (message)
    Newton(String),
    /// the local error estimate (weighted RMS, 1 = the tolerance) was too large
    ErrorTest(f64),
}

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
    /// Q_u of the two accepted steps before (the states `prev`, `prev2`): the backward derivative
    /// of the output Q_u ([`Artery::q_u_rate`])
    q_u_hist: [f64; 2],
    /// inputs applied in the last accepted step (start of the input ramp of the next `advance`)
    p_u_applied: f64,
    q_d_applied: f64,
    /// size of the last accepted step (s); None after new/equilibrate (next step is BDF1)
    last_h: Option<f64>,
    /// error control: the step the controller proposes next (s); None after new/equilibrate
    h_next: Option<f64>,
    /// the outflow of the last accepted step (m^3/s): the input Q_d, or the Windkessel's
    q_out: f64,
    /// the outlet Windkessel's compliance pressure at the last two accepted steps (Pa): [now, before]
    wk_pc: [f64; 2],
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
    if v.is_finite() { Ok(()) } else { Err(ArteryError::Input { name: name.to_string(), message: format!("must be finite, is {v}") }) }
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
            s: (0..=n).map(|i| params.wall_length() * i as f64 / n as f64).collect(),
            scales,
            time: 0.0,
            prev: None,
            prev2: None,
            prev_h: None,
            last_h: None,
            h_next: None,
            q_u: 0.0,
            q_u_hist: [0.0; 2],
            p_u_applied: 0.0,
            q_d_applied: 0.0,
            q_out: 0.0,
            wk_pc: [0.0; 2],
            inflow: 0.0,
            inflow_prev: 0.0,
            volume_ref: 0.0,
            stats: SolverStats::default(),
            work: None,
            params,
        };
        if a.params.wall_law == WallLaw::Tube {
            // the tube law's reference: R = r_d at P_d
            a.r.fill(a.params.r_d);
            a.p.fill(a.params.p_dia);
        }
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
            l_star: pr.wall_length() / sc.length,
            mat: pr.material(),
            eta_w: pr.eta_w / sc.time,
            zc: pr.reference_impedance(),
            wall: match pr.wall_law {
                WallLaw::Membrane => discrete::Wall::Membrane,
                // p = P_d + k (R - r_d) with k = (4/3) E h/r_d^2, which is 4/3 in units of E h/r_d and r_d
                WallLaw::Tube => {
                    discrete::Wall::Tube { k: pr.tube_stiffness() * sc.length / sc.pressure, rd: 1.0, pd: pr.p_dia / sc.pressure }
                }
            },
            fric: match pr.wall_law {
                WallLaw::Membrane => 8.0,
                WallLaw::Tube => 2.0 * (pr.zeta + 2.0),
            },
            alpha: pr.alpha,
        };
        Work {
            grid,
            newton: NewtonWork::new(n + 1),
            y: vec![Vector4::zeros(); n + 1],
            hist_u: vec![0.0; n + 1],
            hist_a: vec![0.0; n + 1],
            jac_key: (0.0, 0.0),
            since_theta: 0,
            pred: Vec::new(),
            #[cfg(test)]
            newton_tol: None,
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
        for (i, yi) in y.iter().enumerate() {
            self.u[i] = yi[0] * sc.velocity;
            self.p[i] = yi[1] * sc.pressure;
            self.r[i] = yi[2] * sc.length;
            self.s[i] = yi[3] * sc.length;
        }
    }

    // ------------------------------------------------------------------ time stepping

    /// Advance by `h` > 0 seconds with the inputs held constant: inlet pressure `p_u` (Pa; the total
    /// pressure p + rho u^2/2 of an inflow, the transmural pressure of an outflow, see
    /// [`discrete::inlet_head`]), outlet flow `q_d` (m^3/s). Internal steps are equal, at most dt_max (a step within a relative 1e-9 of m dt_max is m
    /// steps), at most twice the previous
    /// step (BDF2 zero-stability), and land exactly on time + h. A step whose Newton iteration fails is
    /// retried with half the step, down to dt_max/64; if that fails, returns `Err(Solver)` with the state
    /// at the last accepted internal step (see [`Artery::time`]), which is consistent and resumable.
    pub fn advance(&mut self, h: f64, p_u: f64, q_d: f64) -> Result<(), ArteryError> {
        self.advance_extrapolated(h, p_u, q_d, [None, None])
    }

    /// [`Artery::advance`] with input derivatives: an input with a slope `Some(d)` (the first
    /// element for `p_u`, Pa/s, the second for `q_d`, m^3/s^2) follows u(t0 + s) = u + d s over the
    /// step (t0 the current time): each internal step applies it at its own end, the last one
    /// u + d h exactly. An input with `None` is ramped or held as in [`Artery::advance`], which is
    /// this function with `[None, None]`.
    pub fn advance_extrapolated(&mut self, h: f64, p_u: f64, q_d: f64, slopes: [Option<f64>; 2]) -> Result<(), ArteryError> {
        check_input("h", h)?;
        if !(h > 0.0) {
            return Err(ArteryError::Input { name: "h".into(), message: format!("step size must be > 0, is {h}") });
        }
        let flow_in = self.params.inlet == InletCondition::Flow;
        check_input(if flow_in { "Q_in" } else { "p_u" }, p_u)?;
        check_input("Q_d", q_d)?;
        for (name, d) in [(if flow_in { "dQ_in/dt" } else { "dp_u/dt" }, slopes[0]), ("dQ_d/dt", slopes[1])] {
            if let Some(d) = d {
                check_input(name, d)?;
            }
        }
        // a state set from outside (a deserialised FMU state, or one the master extrapolated,
        // `cosim run --periodic`) may carry step sizes that are no step sizes: restart the BDF
        // history (BDF1, then BDF2) rather than form coefficients from them
        let bad = |h: Option<f64>| h.is_some_and(|h| !(h.is_finite() && h > 0.0));
        if bad(self.last_h) || bad(self.prev_h) || bad(self.h_next) {
            self.prev = None;
            self.prev2 = None;
            self.prev_h = None;
            self.last_h = None;
            self.h_next = None;
        }
        let t0 = self.time;
        let dt_max = self.params.dt_max;
        let controlled = self.params.rtol > 0.0;
        let dt_min = dt_max * if controlled { MIN_STEP_FRACTION_CONTROLLED } else { MIN_STEP_FRACTION };
        let mut done = 0.0;
        let mut fail_cap = f64::INFINITY;
        // error control: a rejection in this step forbids growth at the next accepted step
        let mut rejected_before = false;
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
            // `whole`: this internal step ends the communication step (lands exactly on t0 + h)
            let (dt, whole) = if controlled {
                // the controller's step, capped; the rest of the communication step when it is within
                // SUBSTEP_TOL of it, half the rest when less than two steps are left (no sliver step)
                let target = self.h_next.unwrap_or(dt_max * START_FRACTION).min(cap);
                if remaining <= target * (1.0 + SUBSTEP_TOL) {
                    (remaining, true)
                } else if remaining < 2.0 * target {
                    (0.5 * remaining, false)
                } else {
                    (target, false)
                }
            } else {
                // a step within SUBSTEP_TOL of m caps is m sub-steps, not m + 1 (masters compute h from
                // their own time points, one rounding error off k dt_max)
                let m = (remaining / cap * (1.0 - SUBSTEP_TOL)).ceil().max(1.0);
                (remaining / m, m == 1.0)
            };
            // input ramp (see ArteryParams::input_ramp): weight 1 = the new inputs
            let w = if whole || t_ramp <= 0.0 { 1.0 } else { ((done + dt) / t_ramp).min(1.0) };
            let ramp = |from: f64, to: f64| if w == 1.0 { to } else { from + w * (to - from) };
            // with a slope: the input's line at the end of this internal step (exactly h at the last)
            let s_end = if whole { h } else { done + dt };
            let p_app = match slopes[0] {
                Some(d) => p_u + d * s_end,
                None => ramp(p_from, p_u),
            };
            let q_app = match slopes[1] {
                Some(d) => q_d + d * s_end,
                None => ramp(q_from, q_d),
            };
            match self.step(&mut work, dt, p_app, q_app) {
                Ok(err) => {
                    self.p_u_applied = p_app;
                    self.q_d_applied = q_app;
                    done = if whole { h } else { done + dt };
                    self.time = if whole { t0 + h } else { t0 + done };
                    // let the step grow back after a rejection (ratio <= 2 is enforced via last_h)
                    fail_cap = f64::INFINITY;
                    if controlled {
                        // err: None for the first two steps after a reset (no estimate): keep the step
                        let grow = match err {
                            Some(e) if e > 0.0 => (SAFETY * e.powf(-1.0 / 3.0)).clamp(MIN_SHRINK, MAX_GROWTH),
                            Some(_) => MAX_GROWTH,
                            None => 1.0,
                        };
                        let grow = if rejected_before { grow.min(1.0) } else { grow };
                        rejected_before = false;
                        // a step cut short by the end of the communication step keeps the
                        // controller's step when it passed the test (no growth without evidence)
                        let proposed = dt * grow;
                        let kept = if whole && grow >= 1.0 { self.h_next.unwrap_or(0.0) } else { 0.0 };
                        self.h_next = Some(proposed.max(kept).min(dt_max));
                    }
                }
                Err(rej) => {
                    self.stats.rejected_steps += 1;
                    let (next, msg) = match rej {
                        StepRejection::Newton(msg) => (dt * 0.5, msg),
                        StepRejection::ErrorTest(e) => {
                            self.stats.error_test_failures += 1;
                            let f = (SAFETY * e.powf(-1.0 / 3.0)).clamp(MIN_SHRINK, 0.9);
                            (dt * f, format!("local error {e:.3e} times the tolerance (rtol = {:e})", self.params.rtol))
                        }
                    };
                    if next < dt_min {
                        let what = if controlled { "dt_max/2^20" } else { "dt_max/64" };
                        let why = if controlled { "rejected" } else { "Newton failed" };
                        break Err(ArteryError::Solver {
                            time: self.time,
                            message: format!(
                                "{why} with internal step {dt:e} s (smallest allowed {dt_min:e} s = {what}): {msg}{}",
                                self.compression_note()
                            ),
                        });
                    }
                    fail_cap = next;
                    rejected_before = true;
                    if controlled {
                        self.h_next = Some(next);
                    }
                }
            }
        };
        self.work = Some(work);
        result
    }

    /// One implicit step of size `dt` (s). On success the state, history and inflow integral are
    /// updated and the local error estimate is returned (error control; in units of the tolerance,
    /// None when there is none: fixed steps, or the first two steps after a reset); on failure nothing
    /// of `self` but the counters changes.
    fn step(&mut self, work: &mut Work, dt: f64, p_u: f64, q_d: f64) -> Result<Option<f64>, StepRejection> {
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
            if self.params.inlet == InletCondition::Pressure {
                y[0][1] = p_u / sc.pressure - discrete::inlet_head(y[0][0]).0;
            }
        }
        let flow_in = self.params.inlet == InletCondition::Flow;
        // the outlet Windkessel's implicit step: Q_d = (p_n - p0)/r_eff (see `windkessel_step`)
        let wk = self.windkessel_step(omega, dt);
        let wk_solver = wk.map(|(p0, r_eff, _)| (p0 / sc.pressure, r_eff * sc.flow / sc.pressure));
        // error control: keep the predictor (the quadratic through the last three states) to compare
        let estimate = self.params.rtol > 0.0 && self.prev2.is_some() && self.prev_h.is_some() && self.prev.is_some();
        if estimate {
            work.pred.clear();
            work.pred.extend_from_slice(&work.y);
        }
        let mode = Mode::Dynamic {
            h: hs,
            a0,
            hist_u: &work.hist_u,
            hist_a: &work.hist_a,
            p_u: if flow_in { 0.0 } else { p_u / sc.pressure },
            q_d: q_d / sc.flow,
            q_u: if flow_in { Some(p_u / sc.flow) } else { None },
            wk: wk_solver,
        };
        let key = (hs, a0);
        if (key.0 - work.jac_key.0).abs() > 1e-10 * hs || (key.1 - work.jac_key.1).abs() > 1e-10 {
            work.newton.factored = false;
        }
        work.jac_key = key;
        // the one-correction acceptance relies on the measured contraction rate: re-measure it (no
        // early acceptance) every THETA_REFRESH steps
        work.since_theta += 1;
        if work.since_theta >= THETA_REFRESH {
            work.newton.theta = 1.0;
            work.since_theta = 0;
        }
        #[cfg(test)]
        let tol = work.newton_tol.unwrap_or(NEWTON_TOL);
        #[cfg(not(test))]
        let tol = NEWTON_TOL;
        let its = work.newton.solve(&work.grid, mode, &mut work.y, &NewtonOptions { max_evals: NEWTON_MAX_IT, tol, reuse: true });
        let mut g_in = 0.0;
        // the outflow of the converged state (solver units)
        let q_out = discrete::outflow(&mode, work.y[n][1]).0;
        if its.is_ok() {
            // inlet flux of the discrete mass balance (see discrete::inlet_flux)
            g_in = discrete::inlet_flux(&work.grid, hs, a0, &work.hist_a, &work.y, q_out);
            let r0 = work.y[0][2];
            // lumped inlet half cell: G_{1/2} + (dx/2) D_t A_0
            let half_cell = 0.5 * (r0 * r0 * work.y[0][0] + work.y[1][2] * work.y[1][2] * work.y[1][0])
                + 0.5 * work.grid.dx * (a0 * r0 * r0 + work.hist_a[0]) / hs;
            if !((g_in - half_cell).abs() <= 1e3 * NEWTON_TOL * (1.0 + half_cell.abs())) {
                return Err(StepRejection::Newton(format!(
                    "inlet flux inconsistent with the inlet half cell ({g_in:e} vs {half_cell:e}): Newton result not converged"
                )));
            }
        }
        let c = match its {
            Ok(c) => {
                self.stats.record_step_newton(&c);
                c
            }
            Err(f) => {
                self.stats.record_step_newton(&f.count);
                return Err(StepRejection::Newton(f.message));
            }
        };
        let err = if estimate { Some(self.local_error(work, dt)) } else { None };
        if let Some(e) = err
            && !(e <= 1.0)
        {
            return Err(StepRejection::ErrorTest(e));
        }
        self.stats.steps += 1;
        self.stats.max_iterations_per_step = self.stats.max_iterations_per_step.max(c.evals as u32);
        self.stats.record_step_size(dt);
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
        self.q_u_hist = [self.q_u, self.q_u_hist[0]];
        self.q_u = PI * g_in * sc.flow;
        // net inflow with the same BDF weights as the mass balance:
        // (a0 I_{n+1} + a1 I_n + a2 I_{n-1}) / h = Q_u^{n+1} - Q_d
        // the outflow in SI: the input itself without a Windkessel (bit for bit the old driver)
        let q_d = if wk.is_some() { q_out * sc.flow } else { q_d };
        self.q_out = q_d;
        if let Some((_, _, k)) = wk {
            // the compliance pressure of the step: C D_t p_c = Q_d - (p_c - p_out)/R2
            let pc = match k {
                Some((k1, k2)) => (q_d + k1) / k2,
                None => self.params.wk_p_out,
            };
            self.wk_pc = [pc, self.wk_pc[0]];
        }
        let qnet = self.q_u() - q_d;
        let inew = (dt * qnet - a1 * self.inflow - a2 * self.inflow_prev) / a0;
        self.inflow_prev = self.inflow;
        self.inflow = inew;
        self.last_h = Some(dt);
        Ok(err)
    }

    /// The outlet Windkessel's implicit BDF step of size `dt` (step ratio `omega`, None: BDF1), when
    /// the outlet is one: R1 - C - R2 to p_out with C D_t p_c = Q_d - (p_c - p_out)/R2 and
    /// Q_d = (p_n - p_c)/R1 at the new time. With D_t p_c = (a0 p_c + hist)/dt the compliance pressure
    /// is p_c = (Q_d + k1)/k2, k1 = p_out/R2 - C hist/dt, k2 = C a0/dt + 1/R2, so the outflow is the
    /// affine Q_d = (p_n - p0)/r_eff, p0 = k1/k2, r_eff = R1 + 1/k2, solved with the segment (a
    /// monolithic step: no coupling iteration, the stability of the implicit scheme). C = 0 is the
    /// resistance R1 + R2 (p_c = p_out + R2 Q_d); R2 = 0 holds p_c = p_out. Returns (p0, r_eff,
    /// (k1, k2)) in SI units, the last None when p_c = p_out.
    fn windkessel_step(&self, omega: Option<f64>, dt: f64) -> Option<WindkesselStep> {
        if self.params.outlet != OutletCondition::Windkessel {
            return None;
        }
        let pr = &self.params;
        let (r1, c, r2, p_out) = (pr.wk_r1, pr.wk_c, pr.wk_r2, pr.wk_p_out);
        if r2 == 0.0 {
            // the compliance shorted to p_out: Q_d = (p_n - p_out)/R1
            return Some((p_out, r1, None));
        }
        let (k1, k2) = if c == 0.0 {
            (p_out / r2, 1.0 / r2)
        } else {
            let (a0, a1, a2) = bdf_coefficients(omega);
            let hist = match (omega, self.prev.is_some()) {
                (Some(_), true) => a1 * self.wk_pc[0] + a2 * self.wk_pc[1],
                _ => a1 * self.wk_pc[0],
            };
            (p_out / r2 - c * hist / dt, c * a0 / dt + 1.0 / r2)
        };
        Some((k1 / k2, r1 + 1.0 / k2, Some((k1, k2))))
    }

    /// The local error estimate of the step just solved (in `work.y`, predictor in `work.pred`), in
    /// units of the tolerance: the weighted RMS over all unknowns (solver units) of
    /// C (y - y_pred), weights 1/(rtol |y| + atol). C = h/(a0 (h + h1 + h2) + h) is the variable-step
    /// BDF2 error constant over that of the quadratic predictor (the two errors are y_ttt times
    /// h^2 (h + h1)/(6 a0) and h (h + h1)(h + h1 + h2)/6, y_ttt the third time derivative), as in
    /// DASSL and SUNDIALS IDA; with equal steps C = 2/11. Needs the two earlier step sizes.
    fn local_error(&self, work: &Work, dt: f64) -> f64 {
        let (Some(h1), Some(h2)) = (self.last_h, self.prev_h) else { return 0.0 };
        let (a0, _, _) = bdf_coefficients(Some(dt / h1));
        let c = dt / (a0 * (dt + h1 + h2) + dt);
        let rtol = self.params.rtol;
        let atol = self.params.atol_effective();
        let mut sum = 0.0;
        for (y, yp) in work.y.iter().zip(&work.pred) {
            for k in 0..4 {
                let e = c * (y[k] - yp[k]) / (rtol * y[k].abs() + atol);
                sum += e * e;
            }
        }
        (sum / (4 * work.y.len()) as f64).sqrt()
    }

    /// The state without the solver's workspace (to [`Artery::restore`] later: a step tried again
    /// with other inputs, as the network's junction iteration does).
    pub fn snapshot(&self) -> Artery {
        self.clone_without_work()
    }

    fn clone_without_work(&self) -> Artery {
        Artery {
            params: self.params.clone(),
            scales: self.scales,
            time: self.time,
            u: self.u.clone(),
            p: self.p.clone(),
            r: self.r.clone(),
            s: self.s.clone(),
            prev: self.prev.clone(),
            prev2: self.prev2.clone(),
            prev_h: self.prev_h,
            q_u: self.q_u,
            q_u_hist: self.q_u_hist,
            p_u_applied: self.p_u_applied,
            q_d_applied: self.q_d_applied,
            last_h: self.last_h,
            h_next: self.h_next,
            q_out: self.q_out,
            wk_pc: self.wk_pc,
            inflow: self.inflow,
            inflow_prev: self.inflow_prev,
            volume_ref: self.volume_ref,
            stats: self.stats,
            work: None,
        }
    }

    /// Back to a [`Artery::snapshot`] of this segment (the same parameters), keeping the solver's
    /// workspace (its factored Jacobian stays valid for the same step size) and the counters.
    pub fn restore(&mut self, s: &Artery) {
        let stats = self.stats;
        let work = self.work.take();
        *self = s.clone_without_work();
        self.work = work;
        self.stats = stats;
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
    /// Weights (w0, w1, w2) of the backward derivative at the current time from the last three
    /// internal states, dy/dt = w0 y_n + w1 y_{n-1} + w2 y_{n-2}: the variable-step BDF2 formula
    /// (the derivative of the quadratic through the three points), first order (w2 = 0) with only
    /// two states; `None` right after [`Artery::new`] or [`Artery::equilibrate`].
    fn backward_weights(&self) -> Option<(f64, f64, f64)> {
        let h1 = self.last_h?;
        self.prev.as_ref()?;
        let omega = match (&self.prev2, self.prev_h) {
            (Some(_), Some(h2)) => Some(h1 / h2),
            _ => None,
        };
        let (a0, a1, a2) = bdf_coefficients(omega);
        Some((a0 / h1, a1 / h1, a2 / h1))
    }

    /// The backward derivative ([`Artery::backward_weights`]) of `f` of the node profiles (u, p, R,
    /// S); 0 right after the static equilibrium.
    fn rate_of(&self, f: impl Fn(&Self, &[f64], &[f64], &[f64], &[f64]) -> f64) -> f64 {
        let (Some((w0, w1, w2)), Some(pv)) = (self.backward_weights(), &self.prev) else { return 0.0 };
        let mut d = w0 * f(self, &self.u, &self.p, &self.r, &self.s) + w1 * f(self, &pv.u, &pv.p, &pv.r, &pv.s);
        if let Some(p2) = &self.prev2
            && w2 != 0.0
        {
            d += w2 * f(self, &p2.u, &p2.p, &p2.r, &p2.s);
        }
        d
    }

    /// dQ_u/dt (m^3/s^2) at the current time: the backward derivative of the inlet fluxes of the
    /// last three internal steps (0 right after the static equilibrium).
    pub fn q_u_rate(&self) -> f64 {
        match self.backward_weights() {
            Some((w0, w1, w2)) => w0 * self.q_u + w1 * self.q_u_hist[0] + if w2 != 0.0 { w2 * self.q_u_hist[1] } else { 0.0 },
            None => 0.0,
        }
    }
    /// dp_0/dt (Pa/s), the backward derivative of the inlet node pressure.
    pub fn p_in_rate(&self) -> f64 {
        self.rate_of(|_, _, p, _, _| p[0])
    }
    /// dQ_out/dt (m^3/s^2) of the outlet Windkessel: (dp_n/dt - dp_c/dt)/R1 with
    /// C dp_c/dt = Q_out - (p_c - p_out)/R2 (dp_n/dt/(R1 + R2) for C = 0, dp_n/dt/R1 for R2 = 0);
    /// 0 without a Windkessel outlet (the flow is the partner's input then).
    pub fn q_out_rate(&self) -> f64 {
        let pr = &self.params;
        if pr.outlet != OutletCondition::Windkessel {
            return 0.0;
        }
        let dpn = self.p_d_rate();
        if pr.wk_r2 == 0.0 {
            dpn / pr.wk_r1
        } else if pr.wk_c == 0.0 {
            dpn / (pr.wk_r1 + pr.wk_r2)
        } else {
            let dpc = (self.q_out - (self.wk_pc[0] - pr.wk_p_out) / pr.wk_r2) / pr.wk_c;
            (dpn - dpc) / pr.wk_r1
        }
    }
    /// dp_d/dt (Pa/s), the backward derivative of the outlet node pressure.
    pub fn p_d_rate(&self) -> f64 {
        self.rate_of(|a, _, p, _, _| p[a.params.n_cells])
    }
    /// du_mid/dt (m/s^2), of the mid-length value as [`Artery::u_mid`] forms it.
    pub fn u_mid_rate(&self) -> f64 {
        self.rate_of(|a, u, _, _, _| a.mid(u))
    }
    /// dp_mid/dt (Pa/s).
    pub fn p_mid_rate(&self) -> f64 {
        self.rate_of(|a, _, p, _, _| a.mid(p))
    }
    /// dR_mid/dt (m/s).
    pub fn r_mid_rate(&self) -> f64 {
        self.rate_of(|a, _, _, r, _| a.mid(r))
    }
    /// dS_mid/dt (m/s).
    pub fn s_mid_rate(&self) -> f64 {
        self.rate_of(|a, _, _, _, s| a.mid(s))
    }
    /// dV/dt (m^3/s) = Q_u - Q_d with the Q_d of the last internal step: the discrete mass balance
    /// (the BDF derivative of the volume is exactly the net boundary flux, to the Newton tolerance);
    /// 0 right after the static equilibrium.
    pub fn volume_rate(&self) -> f64 {
        if self.backward_weights().is_none() { 0.0 } else { self.q_u - self.q_out }
    }
    /// The outflow of the last accepted step (m^3/s): the input Q_d, or the outlet Windkessel's.
    pub fn q_out(&self) -> f64 {
        self.q_out
    }
    /// The pressure at the inlet node p_0 (Pa).
    pub fn p_in(&self) -> f64 {
        self.p[0]
    }
    /// The outlet Windkessel's compliance pressure (Pa; 0 without one).
    pub fn windkessel_pressure(&self) -> f64 {
        self.wk_pc[0]
    }

    /// Discrete segment volume V = pi dx sum_i w_i R_i^2 (m^3), w = (1/2, 1, ..., 1, 1/2) (the trapezoid rule):
    /// the sum over the control volumes of the mass balance (inner cells [x_{i-1/2}, x_{i+1/2}], end
    /// half cells with lumped mass), the quantity it conserves.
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
        if self.params.wall_law == WallLaw::Tube {
            return String::new();
        }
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
        if self.params.wall_law == WallLaw::Tube {
            // the tube law's wall carries no axial tension (no axial motion)
            return vec![0.0; self.params.n_cells];
        }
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

#[cfg(test)]
mod error_control_tests {
    use super::*;
    use crate::units::MMHG;

    /// Everything of the segment but the counters and the solver workspace, serialised.
    fn state_bytes(a: &Artery) -> Vec<u8> {
        let mut c = a.clone();
        c.stats = SolverStats::default();
        c.work = None;
        postcard::to_stdvec(&c).unwrap()
    }

    #[test]
    fn a_history_with_step_sizes_that_are_none_restarts_the_bdf_history() {
        let p = ArteryParams { n_cells: 20, rtol: 1e-6, dt_max: 1e-3, ..ArteryParams::default() };
        let mut a = Artery::new(p).unwrap();
        a.equilibrate(90.0 * MMHG, 5e-5).unwrap();
        for k in 0..5 {
            a.advance(1e-3, (90.0 + k as f64) * MMHG, 5e-5).unwrap();
        }
        let mut b = a.clone();
        b.last_h = Some(-2e-4);
        b.h_next = Some(f64::NAN);
        b.advance(1e-3, 95.0 * MMHG, 5e-5).unwrap();
        // restarted: BDF1 at dt_max/16, then on; the state stays finite and near the intact run's
        a.advance(1e-3, 95.0 * MMHG, 5e-5).unwrap();
        assert!(b.last_h.unwrap() > 0.0 && b.h_next.unwrap() > 0.0);
        assert!(b.p().iter().all(|v| v.is_finite()));
        assert!((b.p_mid() - a.p_mid()).abs() < 1e-2 * a.p_mid());
    }

    #[test]
    fn a_step_rejected_by_the_error_test_leaves_the_state_as_it_was() {
        let p = ArteryParams { n_cells: 40, rtol: 1e-8, dt_max: 1e-2, ..ArteryParams::default() };
        let mut a = Artery::new(p).unwrap();
        a.equilibrate(90.0 * MMHG, 5e-5).unwrap();
        for k in 0..10 {
            a.advance(1e-4, (90.0 + 0.2 * k as f64) * MMHG, 5e-5).unwrap();
        }
        let before = state_bytes(&a);
        let stats = a.stats();
        let mut work = a.take_work();
        // a 2 ms step that ends the rise (2000 mmHg/s) in a jump cannot pass rtol = 1e-8
        match a.step(&mut work, 2e-3, 94.0 * MMHG, 5e-5) {
            Err(StepRejection::ErrorTest(e)) => assert!(e > 1.0),
            Err(StepRejection::Newton(m)) => panic!("wanted an error-test rejection, Newton failed: {m}"),
            Ok(e) => panic!("wanted an error-test rejection, the step passed with {e:?}"),
        }
        a.work = Some(work);
        assert_eq!(state_bytes(&a), before, "the rejected step changed the state");
        assert_eq!(a.stats().steps, stats.steps);
        assert!(a.stats().newton_iterations > stats.newton_iterations);
    }
}

#[cfg(test)]
#[path = "stepper_tests.rs"]
mod stepper_tests;
