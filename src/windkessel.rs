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
}
