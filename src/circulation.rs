//! TEMPORARY stand-in with the agreed API, so the FMI glue can be built and tested while the real
//! model is written on the `circulation` branch. Replaced on merge; not a deliverable.
#![allow(missing_docs)]
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CirculationParams {
    pub r1: f64, pub r2: f64, pub r3: f64, pub r4: f64, pub r5: f64, pub r6: f64, pub r7: f64, pub r8: f64,
    pub r_l: f64, pub r_r: f64,
    pub c1: f64, pub c2: f64, pub c3: f64, pub c4: f64, pub c5: f64, pub c6: f64,
    pub l1: f64, pub l2: f64, pub l3: f64, pub l4: f64,
    pub u0_l: f64, pub es_l: f64, pub ed_l: f64, pub v0_l: f64,
    pub u0_r: f64, pub es_r: f64, pub ed_r: f64, pub v0_r: f64,
    pub t_s: f64, pub t_c: f64, pub dt_max: f64,
    pub x0: [f64; 12],
}
impl Default for CirculationParams {
    fn default() -> Self {
        let r = 1.333e8; let c = 7.5e-9; let l = 1e5;
        CirculationParams { r1: 0.05*r, r2: 0.05*r, r3: 1.0*r, r4: 0.01*r, r5: 0.01*r, r6: 0.05*r, r7: 0.05*r, r8: 0.01*r,
            r_l: 0.0, r_r: 0.0, c1: 0.3*c, c2: 1.0*c, c3: 50.0*c, c4: 2.0*c, c5: 2.0*c, c6: 10.0*c, l1: l, l2: l, l3: l, l4: l,
            u0_l: 1.6e4, es_l: 1.5e8, ed_l: 1e7, v0_l: 1e-5, u0_r: 3e3, es_r: 3e7, ed_r: 5e6, v0_r: 1e-5,
            t_s: 0.3, t_c: 0.8, dt_max: 1e-4, x0: [1.2e4, 1e-5, 1.1e4, 1e-5, 600.0, 1e-4, 2000.0, 1e-5, 1500.0, 1e-5, 1000.0, 1.2e-4] }
    }
}
#[derive(Debug, Clone, thiserror::Error)]
pub enum CirculationError {
    #[error("invalid parameter {name}: {message}")] Parameter { name: String, message: String },
    #[error("invalid input {name}: {message}")] Input { name: String, message: String },
    #[error("solver failed at t = {time} s: {message}")] Solver { time: f64, message: String },
}
impl CirculationParams {
    pub fn validate(&self) -> Result<(), CirculationError> {
        if !(self.c1 > 0.0) { return Err(CirculationError::Parameter { name: "C1".into(), message: format!("must be > 0, is {}", self.c1) }); }
        Ok(())
    }
}
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Circulation { p: CirculationParams, x: [f64; 12], t: f64 }
impl Circulation {
    pub fn new(params: CirculationParams) -> Result<Self, CirculationError> { params.validate()?; Ok(Circulation { x: params.x0, p: params, t: 0.0 }) }
    pub fn advance(&mut self, h: f64, coupling: Option<(f64, f64)>) -> Result<(), CirculationError> {
        let n = (h / self.p.dt_max).ceil().max(1.0) as usize; let dt = h / n as f64;
        for _ in 0..n { let k = self.rhs(coupling); for i in 0..12 { self.x[i] += dt * k[i]; } self.t += dt; }
        Ok(())
    }
    fn rhs(&self, cpl: Option<(f64, f64)>) -> [f64; 12] {
        let p = &self.p; let x = &self.x;
        let (q_u, p_d) = cpl.unwrap_or((x[3], x[2]));
        let mut d = [0.0; 12];
        d[0] = (0.0 - x[1]) / p.c1; d[1] = (x[0] - p.r2 * x[1] - x[2]) / p.l1; d[2] = (x[1] - q_u) / p.c2;
        d[3] = (p_d - p.r3 * x[3] - x[4]) / p.l2; d[4] = x[3] / p.c3; d
    }
    pub fn time(&self) -> f64 { self.t }
    pub fn set_time(&mut self, t: f64) { self.t = t }
    pub fn state(&self) -> &[f64; 12] { &self.x }
    pub fn p_u(&self) -> f64 { self.x[2] } pub fn q_d(&self) -> f64 { self.x[3] } pub fn p_ao(&self) -> f64 { self.x[0] }
    pub fn p_lv(&self) -> f64 { 0.0 } pub fn v_lv(&self) -> f64 { self.x[11] } pub fn p_rv(&self) -> f64 { 0.0 } pub fn v_rv(&self) -> f64 { self.x[5] }
    pub fn p_sv(&self) -> f64 { self.x[4] } pub fn p_pa(&self) -> f64 { self.x[6] } pub fn p_pv(&self) -> f64 { self.x[10] }
    pub fn q_ao(&self) -> f64 { 0.0 } pub fn q_mv(&self) -> f64 { 0.0 } pub fn v_total(&self) -> f64 { 0.0 }
}
