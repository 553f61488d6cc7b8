//! The model of the `Windkessel` FMU (glue: [`crate::fmus::windkessel`]), a drop-in replacement for
//! the 0D side:
//!
//! - Inlet: a prescribed periodic pressure (period `t_c`, systole `t_s`, `t' = t mod t_c`):
//!   `p_u(t) = p_dia + (p_sys - p_dia) sin^2(pi t'/t_s)` for `t' < t_s`, `p_u(t) = p_dia` in diastole.
//!   The curve and its first derivative are continuous (the sin^2 pulse starts and ends with zero
//!   slope at `p_dia`), so a partner FMU sees no jumps.
//! - Outlet: a three-element Windkessel (Westerhof; the paper's reference [11]) driven by the
//!   segment's outlet pressure `p_d`: characteristic resistance `R_c` in series with the parallel
//!   compliance `C` and peripheral resistance `R_p` draining to `p_out`:
//!   `Q_d = (p_d - P_c)/R_c`, `C dP_c/dt = Q_d - (P_c - p_out)/R_p`.
//!   With `p_d` held over a communication step (FMI inputs are piecewise constant) the ODE is linear
//!   with constant coefficients and is integrated exactly:
//!   `P_c(t+h) = P_inf + (P_c(t) - P_inf) exp(-h/tau)`,
//!   `P_inf = (p_d/R_c + p_out/R_p)/(1/R_c + 1/R_p)`, `tau = C R_c R_p/(R_c + R_p)`.
//!   With an input derivative, p_d is linear over the step, `p_d(t+s) = p_d + p_d' s`, and the ODE is
//!   still integrated exactly ([`WindkesselState::advance_linear`]): `P_inf(s) = P_inf + k s` with
//!   `k = p_d'/(R_c g)`, `g = 1/R_c + 1/R_p`, has the particular solution `P_inf + k (s - tau)`, so
//!   `P_c(t+h) = P_inf + k (h - tau (1 - E)) + (P_c(t) - P_inf) E`, `E = exp(-h/tau)`.

use serde::{Deserialize, Serialize};

use crate::units::{ML, MMHG, MMHG_S_PER_ML};

/// Parameters (SI).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WindkesselParams {
    pub p_sys: f64,
    pub p_dia: f64,
    pub t_s: f64,
    pub t_c: f64,
    pub r_c: f64,
    pub c: f64,
    pub r_p: f64,
    pub p_out: f64,
    pub p_c0: f64,
    pub p_d_max: f64,
}

impl Default for WindkesselParams {
    /// Typical adult values (Westerhof et al., "The arterial Windkessel", Med Biol Eng Comput 2009):
    /// 120/80 mmHg, t_c = 0.8 s with systole 0.3 s as in the Circulation0D FMU; R_c = 0.05,
    /// R_p = 1.05 mmHg.s/ml (total ~ 1.1 mmHg.s/ml: mean 93 mmHg over ~ 5 l/min), C = 1.5 ml/mmHg.
    /// P_c0 = p_dia: a segment initialised at rest at the inlet pressure p_u(0) = p_dia has its
    /// outlet at p_dia too, so the run starts without flow through R_c.
    fn default() -> Self {
        WindkesselParams {
            p_sys: 120.0 * MMHG,
            p_dia: 80.0 * MMHG,
            t_s: 0.3,
            t_c: 0.8,
            r_c: 0.05 * MMHG_S_PER_ML,
            c: 1.5 * ML / MMHG,
            r_p: 1.05 * MMHG_S_PER_ML,
            p_out: 0.0,
            p_c0: 80.0 * MMHG,
            p_d_max: 400.0 * MMHG,
        }
    }
}

impl WindkesselParams {
    /// Refuses parameters the model cannot run with, naming the variable.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [("t_s", self.t_s), ("t_c", self.t_c), ("R_c", self.r_c), ("C", self.c), ("R_p", self.r_p)];
        for (name, v) in positive {
            if !(v > 0.0) {
                return Err(format!("invalid parameter {name}: must be > 0, is {v}"));
            }
        }
        if self.t_s > self.t_c {
            return Err(format!(
                "invalid parameter t_s: must be <= t_c = {} s (the systole lies within the period), is {} s",
                self.t_c, self.t_s
            ));
        }
        if self.p_sys < self.p_dia {
            return Err(format!("invalid parameter p_sys: must be >= p_dia = {} Pa, is {} Pa", self.p_dia, self.p_sys));
        }
        Ok(())
    }

    /// d/dt of [`WindkesselParams::inlet_pressure`] at time `t`:
    /// (p_sys - p_dia) (pi/t_s) sin(2 pi t'/t_s) in systole, 0 in diastole (continuous).
    pub fn inlet_pressure_rate(&self, t: f64) -> f64 {
        let tp = t.rem_euclid(self.t_c);
        if tp < self.t_s {
            let w = std::f64::consts::PI / self.t_s;
            (self.p_sys - self.p_dia) * w * (2.0 * w * tp).sin()
        } else {
            0.0
        }
    }

    /// The prescribed inlet pressure at time `t`.
    pub fn inlet_pressure(&self, t: f64) -> f64 {
        let tp = t.rem_euclid(self.t_c);
        if tp < self.t_s {
            let s = (std::f64::consts::PI * tp / self.t_s).sin();
            self.p_dia + (self.p_sys - self.p_dia) * s * s
        } else {
            self.p_dia
        }
    }
}

/// The model state: capacitor pressure, received volume, the outlet pressure of the last step.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WindkesselState {
    pub params: WindkesselParams,
    pub t: f64,
    pub p_c: f64,
    pub v_in: f64,
    pub p_d_last: f64,
}

impl WindkesselState {
    pub fn p_u(&self) -> f64 {
        self.params.inlet_pressure(self.t)
    }
    pub fn q_d(&self) -> f64 {
        (self.p_d_last - self.p_c) / self.params.r_c
    }
    pub fn q_p(&self) -> f64 {
        (self.p_c - self.params.p_out) / self.params.r_p
    }

    /// dP_c/dt (Pa/s) at the current time, from the ODE with the p_d of the last step:
    /// ((p_d - P_c)/R_c - (P_c - p_out)/R_p)/C.
    pub fn p_c_rate(&self) -> f64 {
        let p = &self.params;
        ((self.p_d_last - self.p_c) / p.r_c - (self.p_c - p.p_out) / p.r_p) / p.c
    }

    /// Advances from `self.t` by `h` with the inputs linear in time, q_u(t+s) = q_u + dq_u s and
    /// p_d(t+s) = p_d + dp_d s, integrated exactly (module documentation); `p_d_last` becomes
    /// p_d + dp_d h. With both slopes 0 this is [`WindkesselState::advance`], bit for bit.
    pub fn advance_linear(&mut self, h: f64, q_u: f64, dq_u: f64, p_d: f64, dp_d: f64) {
        if dq_u == 0.0 && dp_d == 0.0 {
            return self.advance(h, q_u, p_d);
        }
        let p = &self.params;
        let g = 1.0 / p.r_c + 1.0 / p.r_p;
        let p_inf = (p_d / p.r_c + p.p_out / p.r_p) / g;
        let tau = p.c / g;
        let k = dp_d / (p.r_c * g);
        let x = h / tau;
        let e = (-x).exp();
        // h - tau (1 - E), with 1 - E = -expm1(-h/tau) (no cancellation in 1 - E for a short step)
        let lag = h + tau * (-x).exp_m1();
        self.p_c = p_inf + k * lag + (self.p_c - p_inf) * e;
        self.v_in += q_u * h + 0.5 * dq_u * h * h;
        self.p_d_last = p_d + dp_d * h;
        self.t += h;
    }

    /// Advances from `self.t` by `h` with the outlet pressure `p_d` and the inlet flow `q_u` held.
    pub fn advance(&mut self, h: f64, q_u: f64, p_d: f64) {
        let p = &self.params;
        let g = 1.0 / p.r_c + 1.0 / p.r_p;
        let p_inf = (p_d / p.r_c + p.p_out / p.r_p) / g;
        let tau = p.c / g;
        self.p_c = p_inf + (self.p_c - p_inf) * (-h / tau).exp();
        self.v_in += q_u * h;
        self.p_d_last = p_d;
        self.t += h;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inlet_pressure_is_periodic_and_continuous() {
        let p = WindkesselParams::default();
        assert!((p.inlet_pressure(0.0) - p.p_dia).abs() < 1e-9);
        assert!((p.inlet_pressure(p.t_s / 2.0) - p.p_sys).abs() < 1e-9);
        assert!((p.inlet_pressure(p.t_s - 1e-12) - p.p_dia).abs() < 1e-6);
        assert!((p.inlet_pressure(0.1234) - p.inlet_pressure(0.1234 + 3.0 * p.t_c)).abs() < 1e-6);
    }

    #[test]
    fn exact_integration_matches_fine_explicit_steps_and_steady_state() {
        let p = WindkesselParams::default();
        let mut a = WindkesselState { params: p.clone(), t: 0.0, p_c: p.p_c0, v_in: 0.0, p_d_last: p.p_c0 };
        let mut b = a.clone();
        let p_d = 100.0 * MMHG;
        a.advance(0.5, 0.0, p_d);
        // forward Euler with a tiny step on C dP/dt = (p_d - P)/R_c - (P - p_out)/R_p
        let n = 500_000;
        let dt = 0.5 / n as f64;
        for _ in 0..n {
            let d = ((p_d - b.p_c) / p.r_c - (b.p_c - p.p_out) / p.r_p) / p.c;
            b.p_c += dt * d;
        }
        assert!((a.p_c - b.p_c).abs() / a.p_c < 1e-5, "{} vs {}", a.p_c, b.p_c);
        // long run: flow through R_c equals flow through R_p
        a.advance(100.0, 0.0, p_d);
        let q_c = (p_d - a.p_c) / p.r_c;
        assert!((q_c - a.q_p()).abs() < 1e-12 * q_c.abs().max(1e-9));
    }

    /// The closed form for p_d linear in time against classical RK4 with 20000 steps over 0.5 s (a
    /// step of 2.5e-5 s = tau/2900: its error ~ (dt/tau)^4 ~ 1e-14 relative), for a rising and a
    /// falling slope, a short and a long step; and both slopes 0 give `advance` bit for bit.
    #[test]
    fn linear_input_closed_form_matches_a_fine_explicit_integration() {
        let p = WindkesselParams::default();
        let start = WindkesselState { params: p.clone(), t: 0.0, p_c: 90.0 * MMHG, v_in: 0.0, p_d_last: p.p_c0 };
        let p_d = 100.0 * MMHG;
        for (h, dp_d, dq_u) in [(0.5, 60.0 * MMHG, 2.0 * ML), (0.5, -80.0 * MMHG, -ML), (1e-3, 5000.0 * MMHG, 0.0)] {
            let mut a = start.clone();
            a.advance_linear(h, 3.0 * ML, dq_u, p_d, dp_d);
            let n = 20_000;
            let dt = h / n as f64;
            let f = |s: f64, pc: f64| ((p_d + dp_d * s - pc) / p.r_c - (pc - p.p_out) / p.r_p) / p.c;
            let mut pc = start.p_c;
            for i in 0..n {
                let s = i as f64 * dt;
                let k1 = f(s, pc);
                let k2 = f(s + 0.5 * dt, pc + 0.5 * dt * k1);
                let k3 = f(s + 0.5 * dt, pc + 0.5 * dt * k2);
                let k4 = f(s + dt, pc + dt * k3);
                pc += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            }
            let rel = (a.p_c - pc).abs() / pc;
            eprintln!("h = {h}, dp_d = {dp_d}: closed form {} vs RK4 {pc}, relative {rel:e}", a.p_c);
            assert!(rel < 1e-11, "h = {h}: {} vs {pc} ({rel:e})", a.p_c);
            assert_eq!(a.p_d_last, p_d + dp_d * h);
            let v = 3.0 * ML * h + 0.5 * dq_u * h * h;
            assert!((a.v_in - v).abs() <= 1e-15 * v.abs().max(1e-12));
            // the held path is the same step with the slope set: a different result
            let mut held = start.clone();
            held.advance(h, 3.0 * ML, p_d);
            assert!((held.p_c - a.p_c).abs() > 1e3 * rel * pc, "the slope changed nothing at h = {h}");
        }
        let (mut a, mut b) = (start.clone(), start.clone());
        a.advance(0.01, 1e-6, p_d);
        b.advance_linear(0.01, 1e-6, 0.0, p_d, 0.0);
        assert_eq!((a.p_c.to_bits(), a.v_in.to_bits(), a.p_d_last.to_bits()), (b.p_c.to_bits(), b.v_in.to_bits(), b.p_d_last.to_bits()));
    }

    #[test]
    fn inlet_pressure_rate_is_the_derivative_of_the_inlet_pressure() {
        let p = WindkesselParams::default();
        for t in [0.01, 0.1, 0.15, 0.29, 0.5, 0.8 + 0.07] {
            let e = 1e-6;
            let fd = (p.inlet_pressure(t + e) - p.inlet_pressure(t - e)) / (2.0 * e);
            let d = p.inlet_pressure_rate(t);
            assert!((fd - d).abs() < 1e-6 * (p.p_sys - p.p_dia) / p.t_s, "t = {t}: {d} vs {fd}");
        }
    }
}
