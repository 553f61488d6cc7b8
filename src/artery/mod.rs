//! TEMPORARY stand-in with the agreed API so the Artery1D FMU glue builds while the real solver is
//! written on the `artery` branch. Replaced on merge; not a deliverable.
#![allow(missing_docs)]
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArteryParams {
    pub c0: f64, pub c1: f64, pub c2: f64, pub c3: f64, pub r_star: f64, pub length: f64, pub l_star: f64,
    pub rho: f64, pub mu: f64, pub n_cells: usize, pub dt_max: f64, pub c_s: f64, pub x_star: f64, pub sigma: f64,
}
impl Default for ArteryParams {
    fn default() -> Self {
        ArteryParams { c0: 200.0, c1: 0.38, c2: 0.26, c3: 0.046, r_star: 0.008, length: 0.08, l_star: 0.08, rho: 1050.0,
            mu: 0.0, n_cells: 800, dt_max: 1e-4, c_s: 200.0, x_star: 0.04, sigma: 0.01 }
    }
}
#[derive(Debug, Clone, thiserror::Error, Serialize, Deserialize)]
pub enum ArteryError {
    #[error("invalid parameter {name}: {message}")] Parameter { name: String, message: String },
    #[error("invalid input {name}: {message}")] Input { name: String, message: String },
    #[error("solver failed at t = {time} s: {message}")] Solver { time: f64, message: String },
}
impl ArteryParams {
    pub fn validate(&self) -> Result<(), ArteryError> {
        if self.n_cells < 4 { return Err(ArteryError::Parameter { name: "n_cells".into(), message: "must be >= 4".into() }); }
        Ok(())
    }
}
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Artery { p: ArteryParams, t: f64, pu: f64, qd: f64 }
impl Artery {
    pub fn new(params: ArteryParams) -> Result<Self, ArteryError> { params.validate()?; Ok(Artery { p: params, t: 0.0, pu: 0.0, qd: 0.0 }) }
    pub fn equilibrate(&mut self, p_u: f64, q_d: f64) -> Result<(), ArteryError> { self.pu = p_u; self.qd = q_d; Ok(()) }
    pub fn advance(&mut self, h: f64, p_u: f64, q_d: f64) -> Result<(), ArteryError> { self.pu = p_u; self.qd = q_d; self.t += h; Ok(()) }
    pub fn time(&self) -> f64 { self.t }
    pub fn set_time(&mut self, t: f64) { self.t = t }
    pub fn q_u(&self) -> f64 { self.qd } pub fn p_d(&self) -> f64 { self.pu }
    pub fn u_mid(&self) -> f64 { 0.0 } pub fn p_mid(&self) -> f64 { self.pu } pub fn r_mid(&self) -> f64 { self.p.r_star } pub fn s_mid(&self) -> f64 { 0.04 }
    pub fn volume(&self) -> f64 { 0.0 }
    pub fn params(&self) -> &ArteryParams { &self.p }
}
