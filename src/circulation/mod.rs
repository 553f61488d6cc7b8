//! Closed-loop lumped circulation: six compartments, two ventricles, four ideal-diode valves
//! (../shared/DESIGN.md section 3; the paper's section "Boundary conditions and lumped parameter models" with
//! its misprints in (4.1) corrected, and the coupled lines (5.1)-(5.2)).
//!
//! Layers:
//! - [`params`]: the SI parameter set, its calibrated default and validation;
//! - [`physics`]: pure functions (activation a(t), ventricle law (4.3)-(4.4), right-hand side);
//! - this module: [`Circulation`], the time stepper, and the outputs;
//! - [`metrics`]: beat metrics (aortic pressures, cardiac output, EDV/ESV/EF, ...).
//!
//! # Numerics
//! Classical fourth-order Runge-Kutta with steps of at most `dt_max`. The right-hand side is smooth
//! inside a step because (i) steps never straddle a kink of a(t) (t' = 0 and t' = t_s are step
//! ends), and (ii) the valve states are frozen over a step; when a valve drive z_i changes sign
//! inside a step, the crossing is located on the step fraction by the Illinois (modified regula
//! falsi) method, the state is advanced to just past the crossing, and stepping continues from there
//! with the new valve state. The measured order is 4 (see the convergence test). Because every RK
//! stage conserves the linear invariant V_total exactly, volume is conserved to round-off whatever
//! the step.

pub mod metrics;
pub mod params;
pub mod physics;

#[cfg(test)]
mod tests;

use serde::{Deserialize, Serialize};

pub use crate::units::{ML, ML_PER_MMHG, MMHG, MMHG_PER_ML, MMHG_S_PER_ML, MMHG_S2_PER_ML};
pub use metrics::{BeatMetrics, BeatSample, beat_metrics, measure_beat};
pub use params::{CirculationParams, STATE_DESCRIPTIONS, STATE_NAMES};
use physics::{Phase, State, activation, rhs, valve_drives, valve_resistances, valve_states};
pub use physics::{VALVE_NAMES, total_volume};

/// Errors of the circulation model. `name` is the paper's name of the parameter (`R1`, `C2`, `t_s`,
/// `x6`, ...) or the input (`h`, `Q_u`, `p_d`).
#[derive(Debug, Clone, thiserror::Error)]
pub enum CirculationError {
    #[error("parameter {name}: {message}")]
    Parameter { name: String, message: String },
    #[error("input {name}: {message}")]
    Input { name: String, message: String },
    #[error("solver failed at t = {time} s: {message}")]
    Solver { time: f64, message: String },
}

/// Absolute tolerance on a valve drive z_i (Pa) at a located switching point.
const Z_TOL: f64 = 1.0e-9;
/// Tolerance on the located step fraction.
const THETA_TOL: f64 = 1.0e-13;
/// Relative tolerance of the internal step count: a span up to n dt_max (1 + SUBSTEP_TOL) is n steps.
const SUBSTEP_TOL: f64 = 1.0e-9;
/// Consecutive switching events without time progress before giving up (valve chattering).
const MAX_STALLED_EVENTS: u32 = 16;

/// The closed-loop circulation at one instant: parameters, time, state x1..x12, and the volume
/// exchanged with a coupled partner.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Circulation {
    params: CirculationParams,
    time: f64,
    x: State,
    /// Integral of (q_u - x4) dt since construction: the net volume handed to the coupled partner
    /// (the 1D segment). Zero standalone. V_total + exchanged is invariant.
    exchanged: f64,
    /// Number of valve switching points located (diagnostic).
    events: u64,
    /// Number of internal RK4 steps accepted (diagnostic).
    steps: u64,
    /// Evaluations of the valve drives spent locating switching points (diagnostic of the Illinois
    /// iteration; not part of the saved state: counted since construction or restore).
    #[serde(skip)]
    locate_evaluations: u64,
    /// Locate valve switching inside steps (always true in use; false only to measure what the
    /// location buys, in the tests).
    #[serde(skip, default = "yes")]
    locate_switches: bool,
}

fn yes() -> bool {
    true
}

impl Circulation {
    /// Validates the parameters and starts at time 0 with state `params.x0`.
    pub fn new(params: CirculationParams) -> Result<Self, CirculationError> {
        params.validate()?;
        Ok(Self { x: params.x0, params, time: 0.0, exchanged: 0.0, events: 0, steps: 0, locate_evaluations: 0, locate_switches: true })
    }

    /// The parameters.
    pub fn params(&self) -> &CirculationParams {
        &self.params
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Sets the current time (s); the state is kept. The phase of the beat follows t mod t_c.
    pub fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    /// State x1..x12 (`state()[0]` = x1), SI.
    pub fn state(&self) -> &[f64; 12] {
        &self.x
    }

    /// Replaces the state (e.g. FMU start values); refuses non-finite values and negative
    /// ventricular volumes, naming the state.
    pub fn set_state(&mut self, x: [f64; 12]) -> Result<(), CirculationError> {
        let mut p = self.params.clone();
        p.x0 = x;
        p.validate()?;
        self.x = x;
        Ok(())
    }

    /// Net volume handed to the coupled partner since construction, the integral of (Q_u - Q_d) dt
    /// with Q_d = x4 (m^3), integrated by the same Runge-Kutta weights as the state, so that
    /// `v_total() + exchanged_volume()` is invariant to round-off. Zero standalone.
    pub fn exchanged_volume(&self) -> f64 {
        self.exchanged
    }

    /// Switches valve-crossing location off (tests only: to measure the order without it).
    #[cfg(test)]
    pub(crate) fn without_switch_location(mut self) -> Self {
        self.locate_switches = false;
        self
    }

    /// Number of valve switching points located so far.
    pub fn switch_count(&self) -> u64 {
        self.events
    }

    /// Number of internal steps accepted so far.
    pub fn step_count(&self) -> u64 {
        self.steps
    }

    /// Evaluations of the valve drives spent locating switching points since construction (or
    /// since the state was restored): the cost of the event location, a few per switching point.
    pub fn locate_evaluations(&self) -> u64 {
        self.locate_evaluations
    }

    /// Advances by `h` > 0 with internal steps of at most `dt_max`, landing exactly on time + h.
    ///
    /// `coupling` = `None`: standalone (original C2 and L2 lines). `Some((q_u, p_d))`: coupled mode
    /// (5.1)-(5.2), C2 x3' = x2 - q_u and L2 x4' = p_d - R3 x4 - x5, with q_u (m^3/s) and p_d (Pa)
    /// held constant over h.
    ///
    /// Errors: `Input` for h <= 0 or non-finite h, q_u, p_d (nothing changes); `Solver` if the state
    /// becomes non-finite or a ventricular volume negative, or valves chatter; then the state stays
    /// at the last accepted internal step, whose time is [`Circulation::time`] and the error's
    /// `time`.
    pub fn advance(&mut self, h: f64, coupling: Option<(f64, f64)>) -> Result<(), CirculationError> {
        let coupling = coupling.map(|(q_u, p_d)| Coupling { t0: self.time, q_u, dq_u: 0.0, p_d, dp_d: 0.0 });
        self.advance_coupled(h, coupling)
    }

    /// [`Circulation::advance`] with coupling inputs linear in time over the step: q_u(t) = q_u +
    /// dq_u (t - t0), p_d(t) = p_d + dp_d (t - t0), t0 the current time, evaluated at every RK
    /// stage time (the valve location included). With both slopes 0 this is [`Circulation::advance`]
    /// with the inputs held, bit for bit. The slopes must be finite.
    pub fn advance_linear(&mut self, h: f64, coupling: Option<LinearCoupling>) -> Result<(), CirculationError> {
        if let Some(c) = coupling {
            for (name, v) in [("dQ_u/dt", c.dq_u), ("dp_d/dt", c.dp_d)] {
                if !v.is_finite() {
                    return Err(CirculationError::Input { name: name.into(), message: format!("input derivative must be finite, is {v}") });
                }
            }
        }
        let coupling = coupling.map(|c| Coupling { t0: self.time, q_u: c.q_u, dq_u: c.dq_u, p_d: c.p_d, dp_d: c.dp_d });
        self.advance_coupled(h, coupling)
    }

    fn advance_coupled(&mut self, h: f64, coupling: Option<Coupling>) -> Result<(), CirculationError> {
        if !h.is_finite() || h <= 0.0 {
            return Err(CirculationError::Input { name: "h".into(), message: format!("step size must be finite and > 0, is {h}") });
        }
        if let Some(c) = coupling {
            for (name, v) in [("Q_u", c.q_u), ("p_d", c.p_d)] {
                if !v.is_finite() {
                    return Err(CirculationError::Input { name: name.into(), message: format!("coupling input must be finite, is {v}") });
                }
            }
        }
        if !self.time.is_finite() {
            return Err(CirculationError::Input {
                name: "time".into(),
                message: format!("current time must be finite, is {} (set_time)", self.time),
            });
        }
        let t_end = self.time + h;
        let mut stalled = 0u32;
        loop {
            let eps = time_eps(&self.params, t_end);
            if t_end - self.time <= eps {
                break;
            }
            let (phase, seg_end) = self.segment(self.time);
            let stop = if seg_end < t_end - eps { seg_end } else { t_end };
            let span = stop - self.time;
            // relative tolerance: a span one rounding error longer than n dt_max is n steps
            let n = (span / self.params.dt_max * (1.0 - SUBSTEP_TOL)).ceil().max(1.0);
            // The step ends on a representable time and its length is exactly the clock's
            // increment, so that the state's elapsed time never drifts from the clock.
            let t_next = if n <= 1.0 { stop } else { self.time + span / n };
            let (t_new, switched) = self.try_step(phase, t_next, coupling)?;
            self.steps += 1;
            if switched {
                self.events += 1;
                if t_new - self.time <= time_eps(&self.params, t_new) {
                    stalled += 1;
                    if stalled > MAX_STALLED_EVENTS {
                        return Err(CirculationError::Solver {
                            time: self.time,
                            message: format!(
                                "{MAX_STALLED_EVENTS} valve switchings without time progress \
                                 (chattering valve)"
                            ),
                        });
                    }
                } else {
                    stalled = 0;
                }
            } else {
                stalled = 0;
            }
            self.time = t_new;
        }
        self.time = t_end;
        Ok(())
    }

    /// The smooth piece of the beat that starts at (or just after) t: its phase and end time.
    fn segment(&self, t: f64) -> (Phase, f64) {
        let p = &self.params;
        let eps = time_eps(p, t);
        let mut n = (t / p.t_c).floor();
        if t - n * p.t_c >= p.t_c - eps {
            n += 1.0;
        }
        let beat_start = n * p.t_c;
        let systole_end = beat_start + p.t_s;
        if t < systole_end - eps {
            (Phase { systole: true, beat_start }, systole_end)
        } else {
            (Phase { systole: false, beat_start }, (n + 1.0) * p.t_c)
        }
    }

    /// One RK4 step from the current time to `t_next` with the valves frozen at their current
    /// states. If a valve drive changes sign, the state is advanced only to just past the earliest
    /// crossing. Returns the time reached and whether it stopped at a crossing.
    fn try_step(&mut self, phase: Phase, t_next: f64, coupling: Option<Coupling>) -> Result<(f64, bool), CirculationError> {
        let p = &self.params;
        let t0 = self.time;
        let dt = t_next - t0;
        let x0 = self.x;
        let s = valve_states(&valve_drives(p, activation(p, phase.systole, t0 - phase.beat_start), &x0));
        let state_after = |h: f64| -> (State, f64, [f64; 4]) {
            let (x, ex) = rk4_step(p, phase, t0, h, &s, coupling, &x0);
            let tau = t0 + h - phase.beat_start;
            let z = valve_drives(p, activation(p, phase.systole, tau), &x);
            (x, ex, z)
        };
        let drives_at = |theta: f64| state_after(theta * dt);
        let (x1, ex1, z1) = drives_at(1.0);
        let check = |x: &State| -> Result<(), CirculationError> {
            if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                return Err(CirculationError::Solver {
                    time: t0,
                    message: format!(
                        "state {} ({}) became non-finite in a step of {dt} s; dt_max = {} s may be \
                         too large for these parameters",
                        STATE_NAMES[i], STATE_DESCRIPTIONS[i], p.dt_max
                    ),
                });
            }
            for i in [5, 11] {
                if x[i] < 0.0 {
                    return Err(CirculationError::Solver {
                        time: t0,
                        message: format!("{} {} became negative ({} m^3)", STATE_DESCRIPTIONS[i], STATE_NAMES[i], x[i]),
                    });
                }
            }
            Ok(())
        };
        // A valve is "violated" at the end when its frozen state disagrees with (4.2) there.
        let violated: Vec<usize> = (0..4).filter(|&i| s[i] != (z1[i] > 0.0)).collect();
        if violated.is_empty() || !self.locate_switches {
            check(&x1)?;
            self.x = x1;
            self.exchanged += ex1;
            return Ok((t_next, false));
        }
        // Locate each violated valve's crossing; f(theta) <= 0 on the good side, > 0 (closed valve)
        // or >= 0 (open valve) on the violated side.
        let mut theta_min = 1.0_f64;
        let mut evaluations = 0u64;
        for &i in &violated {
            let sign = if s[i] { -1.0 } else { 1.0 };
            let is_violated = |f: f64| if s[i] { f >= 0.0 } else { f > 0.0 };
            let f0 = sign * valve_drives(p, activation(p, phase.systole, t0 - phase.beat_start), &x0)[i];
            let (mut lo, mut f_lo) = (0.0_f64, f0);
            let (mut hi, mut f_hi) = (1.0_f64, sign * z1[i]);
            let mut side = 0i8;
            for _ in 0..200 {
                if hi - lo <= THETA_TOL || f_hi.abs() <= Z_TOL {
                    break;
                }
                let mut m = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
                if !(m > lo && m < hi) {
                    m = 0.5 * (lo + hi);
                }
                let f_m = sign * drives_at(m).2[i];
                evaluations += 1;
                if is_violated(f_m) {
                    hi = m;
                    f_hi = f_m;
                    if side == 1 {
                        f_lo *= 0.5;
                    }
                    side = 1;
                } else {
                    lo = m;
                    f_lo = f_m;
                    if side == -1 {
                        f_hi *= 0.5;
                    }
                    side = -1;
                }
            }
            theta_min = theta_min.min(hi);
        }
        // Land on a representable time at or just past the crossing, and integrate exactly to it.
        let (t_new, (x, ex, _)) = if theta_min >= 1.0 {
            (t_next, (x1, ex1, z1))
        } else {
            let mut t_ev = t0 + theta_min * dt;
            if t_ev - t0 < theta_min * dt {
                t_ev = t_ev.next_up();
            }
            let t_ev = t_ev.min(t_next);
            (t_ev, state_after(t_ev - t0))
        };
        self.locate_evaluations += evaluations;
        check(&x)?;
        self.x = x;
        self.exchanged += ex;
        Ok((t_new, true))
    }

    // ----- outputs -----

    fn current_activation(&self) -> (bool, f64) {
        let ph = physics::phase_of(&self.params, self.time);
        (ph.systole, activation(&self.params, ph.systole, self.time - ph.beat_start))
    }

    /// Valve flows (aortic, tricuspid, pulmonary, mitral) at the current time (m^3/s): s_i z_i / R,
    /// exactly zero through a closed valve and never negative.
    pub fn valve_flows(&self) -> [f64; 4] {
        let (_, a) = self.current_activation();
        let z = valve_drives(&self.params, a, &self.x);
        let r = valve_resistances(&self.params);
        std::array::from_fn(|i| if z[i] > 0.0 { z[i] / r[i] } else { 0.0 })
    }

    /// Valve states s1..s4 (aortic, tricuspid, pulmonary, mitral) at the current time, (4.2).
    pub fn valves_open(&self) -> [bool; 4] {
        let (_, a) = self.current_activation();
        valve_states(&valve_drives(&self.params, a, &self.x))
    }

    /// Inlet pressure of the segment p_u = x3 (Pa).
    pub fn p_u(&self) -> f64 {
        self.x[2]
    }
    /// Outlet flow of the segment Q_d = x4 (m^3/s).
    pub fn q_d(&self) -> f64 {
        self.x[3]
    }
    /// Aortic root pressure x1 (Pa).
    pub fn p_ao(&self) -> f64 {
        self.x[0]
    }
    /// Left-ventricular pressure (Pa), (4.3) read consistently with the flows of (4.1):
    /// p_lv = P_l - R_l q_ao with P_l = U0_l a + E_l(t) (V_l - V0_l) the isovolumic pressure. While
    /// the aortic valve is open this is P_l + R_l V_l' (systole, V_l' = -q_ao) and the aortic flow
    /// is (p_lv - x1)/R1; otherwise it is P_l, which in diastole (a = 0) is Ed_l (V_l - V0_l) and
    /// drives the mitral flow (x11 - p_lv)/R8. The R_l V' term is not applied to filling flow,
    /// because the mitral line of (4.1) uses the isovolumic P_l (see docs/circulation-parameters.md).
    pub fn p_lv(&self) -> f64 {
        let (_, a) = self.current_activation();
        let (pl, _) = physics::isovolumic_pressures(&self.params, a, &self.x);
        pl - self.params.r_l * self.valve_flows()[0]
    }
    /// Left-ventricular volume x12 (m^3).
    pub fn v_lv(&self) -> f64 {
        self.x[11]
    }
    /// Right-ventricular pressure (Pa): p_rv = P_r - R_r q_pv, as [`Circulation::p_lv`].
    pub fn p_rv(&self) -> f64 {
        let (_, a) = self.current_activation();
        let (_, pr) = physics::isovolumic_pressures(&self.params, a, &self.x);
        pr - self.params.r_r * self.valve_flows()[2]
    }
    /// Right-ventricular volume x6 (m^3).
    pub fn v_rv(&self) -> f64 {
        self.x[5]
    }
    /// Systemic venous pressure x5 (Pa).
    pub fn p_sv(&self) -> f64 {
        self.x[4]
    }
    /// Pulmonary arterial pressure x7 (Pa).
    pub fn p_pa(&self) -> f64 {
        self.x[6]
    }
    /// Pulmonary venous pressure x11 (Pa).
    pub fn p_pv(&self) -> f64 {
        self.x[10]
    }
    /// Aortic valve flow s1 z1 / (R_l + R1) (m^3/s).
    pub fn q_ao(&self) -> f64 {
        self.valve_flows()[0]
    }
    /// Mitral valve flow s4 z4 / R8 (m^3/s).
    pub fn q_mv(&self) -> f64 {
        self.valve_flows()[3]
    }
    /// Tricuspid valve flow s2 z2 / R4 (m^3/s).
    pub fn q_tv(&self) -> f64 {
        self.valve_flows()[1]
    }
    /// Pulmonary valve flow s3 z3 / (R_r + R5) (m^3/s).
    pub fn q_pv(&self) -> f64 {
        self.valve_flows()[2]
    }
    /// V_total = C1 x1 + C2 x3 + C3 x5 + C4 x7 + C5 x9 + C6 x11 + x6 + x12 (m^3).
    pub fn v_total(&self) -> f64 {
        total_volume(&self.params, &self.x)
    }

    /// Time derivatives of the outputs at the current time with the coupling inputs `coupling` (as
    /// in [`Circulation::advance`]; their values at this time), exactly: the states from the
    /// right-hand side with the valves in their current states (those of [`Circulation::valves_open`]),
    /// the ventricular pressures and valve flows by the chain rule through the activation a(t) and
    /// the states with the valves frozen (a closed valve's flow stays 0), V_total as the same linear
    /// combination of dx/dt (x4 - q_u coupled, 0 standalone, to round-off).
    pub fn rates(&self, coupling: Option<(f64, f64)>) -> Rates {
        let p = &self.params;
        let x = &self.x;
        let ph = physics::phase_of(p, self.time);
        let tau = self.time - ph.beat_start;
        let a = activation(p, ph.systole, tau);
        // a = (1 - cos(2 pi tau/t_s))/2 in systole, 0 in diastole
        let da = if ph.systole { std::f64::consts::PI / p.t_s * (2.0 * std::f64::consts::PI * tau / p.t_s).sin() } else { 0.0 };
        let z = valve_drives(p, a, x);
        let s = valve_states(&z);
        let (dx, _) = rhs(p, a, &s, coupling, x);
        // P_v = U0 a + (Ed + Es a)(V - V0)
        let dpl = (p.u0_l + p.es_l * (x[11] - p.v0_l)) * da + (p.ed_l + p.es_l * a) * dx[11];
        let dpr = (p.u0_r + p.es_r * (x[5] - p.v0_r)) * da + (p.ed_r + p.es_r * a) * dx[5];
        let dz = [dpl - dx[0], dx[4] - dpr, dpr - dx[6], dx[10] - dpl];
        let r = valve_resistances(p);
        let dq: [f64; 4] = std::array::from_fn(|i| if z[i] > 0.0 { dz[i] / r[i] } else { 0.0 });
        Rates { dx, dq_valves: dq, dp_lv: dpl - p.r_l * dq[0], dp_rv: dpr - p.r_r * dq[2], dv_total: total_volume(p, &dx) }
    }
}

/// Coupling inputs linear in time over one [`Circulation::advance_linear`]: the values at the start
/// of the step and their slopes (m^3/s^2 and Pa/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearCoupling {
    pub q_u: f64,
    pub dq_u: f64,
    pub p_d: f64,
    pub dp_d: f64,
}

/// The coupling inputs of one `advance`: values at `t0` and slopes.
#[derive(Clone, Copy, Debug)]
struct Coupling {
    t0: f64,
    q_u: f64,
    dq_u: f64,
    p_d: f64,
    dp_d: f64,
}

impl Coupling {
    /// (q_u, p_d) at time t; a zero slope gives the value itself (the held path, bit for bit).
    fn at(&self, t: f64) -> (f64, f64) {
        let line = |v: f64, d: f64| if d == 0.0 { v } else { v + d * (t - self.t0) };
        (line(self.q_u, self.dq_u), line(self.p_d, self.dp_d))
    }
}

/// Time derivatives of the outputs at the current time ([`Circulation::rates`]), SI per second.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rates {
    /// dx/dt of the states x1..x12 (the right-hand side)
    pub dx: State,
    /// d/dt of the valve flows (aortic, tricuspid, pulmonary, mitral), valves frozen
    pub dq_valves: [f64; 4],
    pub dp_lv: f64,
    pub dp_rv: f64,
    pub dv_total: f64,
}

/// Time resolution: differences below this are treated as the same instant.
fn time_eps(p: &CirculationParams, t: f64) -> f64 {
    16.0 * f64::EPSILON * t.abs().max(p.t_c)
}

/// One classical RK4 step with frozen valve states, on one smooth branch of a(t). Returns the new
/// state and the increment of the exchanged volume.
fn rk4_step(p: &CirculationParams, phase: Phase, t0: f64, dt: f64, s: &[bool; 4], coupling: Option<Coupling>, x0: &State) -> (State, f64) {
    let f = |t: f64, x: &State| rhs(p, activation(p, phase.systole, t - phase.beat_start), s, coupling.map(|c| c.at(t)), x);
    let axpy = |x: &State, k: &State, c: f64| -> State { std::array::from_fn(|i| x[i] + c * k[i]) };
    let (k1, e1) = f(t0, x0);
    let (k2, e2) = f(t0 + 0.5 * dt, &axpy(x0, &k1, 0.5 * dt));
    let (k3, e3) = f(t0 + 0.5 * dt, &axpy(x0, &k2, 0.5 * dt));
    let (k4, e4) = f(t0 + dt, &axpy(x0, &k3, dt));
    let w = dt / 6.0;
    let x = std::array::from_fn(|i| x0[i] + w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    (x, w * (e1 + 2.0 * e2 + 2.0 * e3 + e4))
}
