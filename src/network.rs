//! A small tree of 1D vessels with the standard tube law (or the membrane), a prescribed inflow at
//! the root, three-element Windkessel outlets at the leaves and junctions between them: the model
//! of the Boileau et al. 2015 benchmark (docs/benchmark.md). Each vessel is an [`Artery`] (the same
//! discrete equations and solver as the Artery1D FMU); the network is described by a JSON file
//! ([`NetworkSpec`]).
//!
//! **Junctions.** A parent's outlet node and its daughters' inlet nodes meet at a junction with the
//! pressure p_J. Mass is conserved exactly: the parent's outflow is the float sum of the daughters'
//! inflows, which are their inlet fluxes of the discrete mass balance (so the network's volume
//! changes by the root inflow minus the Windkessel outflows to round-off). Pressure: the total
//! pressure is continuous for a flow from the parent into the daughters (no junction loss), the
//! junction pressure being the parent's p_n + rho max(u_n, 0)^2/2 and each daughter's inlet
//! condition p_0 + rho max(u_0, 0)^2/2 = p_J (the inlet condition of the segment, docs/artery-
//! numerics.md section 11); for a flow back into the parent the daughters' static pressure is the
//! junction's. The junction conditions are solved with the vessels at every time step (Newton on
//! the junction pressures with a finite-difference Jacobian, kept while it converges, every
//! vessel's BDF2 step inside the residual): the step is that of one implicit scheme for the whole
//! tree, with its stability, and not a partitioned explicit coupling.

use std::collections::HashMap;
use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::artery::{Artery, ArteryError, ArteryParams, InletCondition, OutletCondition, WallLaw};

/// The prescribed root inflow Q(t) (m^3/s).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Inflow {
    /// scale (mean + sum_k a_k sin(2 pi k t/T + phi_k)), `harmonics` = [[k, a_k, phi_k], ...]
    Fourier { period: f64, mean: f64, harmonics: Vec<[f64; 3]>, scale: f64 },
    /// a periodic table [[t, Q], ...] over [t_0, t_0 + period), linear between the points
    Table { period: f64, points: Vec<[f64; 2]> },
    /// peak exp(-rate (t - t0)^2) (the single pulse of the benchmark)
    Gaussian { peak: f64, t0: f64, rate: f64 },
}

impl Inflow {
    pub fn at(&self, t: f64) -> f64 {
        match self {
            Inflow::Fourier { period, mean, harmonics, scale } => {
                let w = 2.0 * PI * t / period;
                scale * (mean + harmonics.iter().map(|&[k, a, phi]| a * (k * w + phi).sin()).sum::<f64>())
            }
            Inflow::Table { period, points } => {
                let t0 = points[0][0];
                let s = t0 + (t - t0).rem_euclid(*period);
                let i = points.partition_point(|p| p[0] <= s);
                let (a, b) = if i == 0 {
                    (points[points.len() - 1], [points[0][0] + period, points[0][1]])
                } else if i == points.len() {
                    (points[i - 1], [points[0][0] + period, points[0][1]])
                } else {
                    (points[i - 1], points[i])
                };
                let w = if b[0] > a[0] { (s - a[0]) / (b[0] - a[0]) } else { 0.0 };
                a[1] + w * (b[1] - a[1])
            }
            Inflow::Gaussian { peak, t0, rate } => peak * (-rate * (t - t0) * (t - t0)).exp(),
        }
    }

    pub fn period(&self) -> Option<f64> {
        match self {
            Inflow::Fourier { period, .. } | Inflow::Table { period, .. } => Some(*period),
            Inflow::Gaussian { .. } => None,
        }
    }

    fn validate(&self) -> Result<(), NetworkError> {
        let bad = |m: String| Err(NetworkError::Spec(format!("inflow: {m}")));
        match self {
            Inflow::Fourier { period, mean, harmonics, scale } => {
                if !(period.is_finite() && *period > 0.0) {
                    return bad(format!("period must be > 0, is {period}"));
                }
                if !(mean.is_finite() && scale.is_finite()) || harmonics.iter().flatten().any(|v| !v.is_finite()) {
                    return bad("mean, scale and harmonics must be finite".into());
                }
            }
            Inflow::Table { period, points } => {
                if !(period.is_finite() && *period > 0.0) {
                    return bad(format!("period must be > 0, is {period}"));
                }
                if points.len() < 2 {
                    return bad("the table needs at least 2 points".into());
                }
                if points.iter().flatten().any(|v| !v.is_finite()) {
                    return bad("the table must be finite".into());
                }
                if points.windows(2).any(|w| !(w[1][0] > w[0][0])) || !(points[points.len() - 1][0] - points[0][0] < *period) {
                    return bad("the table's times must increase and span less than the period".into());
                }
            }
            Inflow::Gaussian { peak, t0, rate } => {
                if !(peak.is_finite() && t0.is_finite() && rate.is_finite() && *rate > 0.0) {
                    return bad("peak, t0 must be finite and rate > 0".into());
                }
            }
        }
        Ok(())
    }
}

/// A three-element Windkessel R1 - C - R2 to p_out (SI).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Windkessel {
    #[serde(rename = "R1")]
    pub r1: f64,
    #[serde(rename = "C")]
    pub c: f64,
    #[serde(rename = "R2")]
    pub r2: f64,
    #[serde(default)]
    pub p_out: f64,
}

/// One vessel of the network (SI units). A vessel has daughters (a junction at its outlet) or a
/// Windkessel, not both; exactly one vessel (the root) is no one's daughter and takes the inflow.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct VesselSpec {
    pub name: String,
    #[serde(rename = "L")]
    pub length: f64,
    /// diastolic radius r_d (m), at the pressure `p_dia` of the network
    pub r_d: f64,
    #[serde(rename = "E")]
    pub e: f64,
    pub h: f64,
    pub n_cells: usize,
    #[serde(default)]
    pub daughters: Vec<String>,
    #[serde(default)]
    pub windkessel: Option<Windkessel>,
}

/// The network file: blood, wall-law constants common to the vessels, the time step, the inflow and
/// the vessels.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NetworkSpec {
    pub rho: f64,
    pub mu: f64,
    /// friction -2 (zeta + 2) pi mu U
    pub zeta: f64,
    /// momentum-flux coefficient
    #[serde(default = "one")]
    pub alpha: f64,
    /// diastolic pressure P_d (Pa): the tube law's reference and the initial pressure
    pub p_dia: f64,
    /// time step (s)
    pub dt: f64,
    pub inflow: Inflow,
    pub vessels: Vec<VesselSpec>,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, thiserror::Error)]
pub enum NetworkError {
    #[error("network description: {0}")]
    Spec(String),
    #[error("vessel {vessel}: {source}")]
    Vessel { vessel: String, source: ArteryError },
    #[error("junction at the outlet of {parent}, t = {time} s: {message}")]
    Junction { parent: String, time: f64, message: String },
}

/// The junction solve's tolerance on the pressure residual, relative to the diastolic pressure (or
/// 1 kPa when that is smaller). The vessels' Newton iterations stop at 1e-9 in their units (about
/// 1e-4 Pa for the benchmark's vessels), which bounds what the outer iteration can resolve.
const JUNCTION_RTOL: f64 = 1e-8;
const JUNCTION_MAX_EVALS: usize = 30;
/// finite-difference increment of the junction Jacobian, relative to the pressure scale
const JUNCTION_FD: f64 = 1e-5;

/// The network: the vessels (in the order of the file), their tree and the junction state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Network {
    pub spec: NetworkSpec,
    pub vessels: Vec<Artery>,
    /// per vessel: the junction at its inlet (index into `junctions`), None for the root
    inlet_junction: Vec<Option<usize>>,
    /// per vessel: the junction at its outlet, None for a Windkessel outlet
    outlet_junction: Vec<Option<usize>>,
    /// per junction: (parent, daughters)
    junctions: Vec<(usize, Vec<usize>)>,
    /// vessel indices with every daughter before its parent
    order: Vec<usize>,
    root: usize,
    /// junction pressures of the last two steps (extrapolation of the first guess)
    p_j: Vec<f64>,
    p_j_prev: Vec<f64>,
    /// the junction Jacobian dF/dp_J (row-major), kept while the iteration converges
    jac: Option<Vec<f64>>,
    pub time: f64,
    /// Some(Q): the root inflow of the next steps, instead of the file's (the Network1D FMU's input)
    #[serde(default)]
    pub inflow_override: Option<f64>,
    /// junction residual evaluations (each steps every vessel once) and Jacobian refreshes
    pub evals: u64,
    pub jacobians: u64,
    pub steps: u64,
}

impl Network {
    pub fn from_json(text: &str) -> Result<Network, NetworkError> {
        let spec: NetworkSpec = serde_json::from_str(text).map_err(|e| NetworkError::Spec(e.to_string()))?;
        Network::new(spec)
    }

    /// The vessel's [`ArteryParams`]: tube law, the network's blood and constants, a flow inlet at
    /// the root and a pressure inlet at a junction, a Windkessel or a flow outlet, dt_max = dt.
    pub fn vessel_params(spec: &NetworkSpec, v: &VesselSpec, is_root: bool) -> ArteryParams {
        let mut p = ArteryParams {
            wall_law: WallLaw::Tube,
            e_wall: v.e,
            h_wall: v.h,
            r_d: v.r_d,
            p_dia: spec.p_dia,
            zeta: spec.zeta,
            alpha: spec.alpha,
            length: v.length,
            l_star: v.length,
            rho: spec.rho,
            mu: spec.mu,
            n_cells: v.n_cells,
            dt_max: spec.dt,
            x_star: 0.5 * v.length,
            sigma: 0.1 * v.length,
            inlet: if is_root { InletCondition::Flow } else { InletCondition::Pressure },
            ..ArteryParams::default()
        };
        if let Some(w) = v.windkessel {
            p.outlet = OutletCondition::Windkessel;
            p.wk_r1 = w.r1;
            p.wk_c = w.c;
            p.wk_r2 = w.r2;
            p.wk_p_out = w.p_out;
        }
        p
    }

    pub fn new(spec: NetworkSpec) -> Result<Network, NetworkError> {
        let bad = |m: String| Err(NetworkError::Spec(m));
        spec.inflow.validate()?;
        if !(spec.dt.is_finite() && spec.dt > 0.0) {
            return bad(format!("dt must be > 0, is {}", spec.dt));
        }
        if spec.vessels.is_empty() {
            return bad("no vessels".into());
        }
        let index: HashMap<&str, usize> = spec.vessels.iter().enumerate().map(|(i, v)| (v.name.as_str(), i)).collect();
        if index.len() != spec.vessels.len() {
            return bad("two vessels have the same name".into());
        }
        let mut parent: Vec<Option<usize>> = vec![None; spec.vessels.len()];
        let mut junctions = Vec::new();
        let mut inlet_junction = vec![None; spec.vessels.len()];
        let mut outlet_junction = vec![None; spec.vessels.len()];
        for (i, v) in spec.vessels.iter().enumerate() {
            match (v.daughters.is_empty(), v.windkessel.is_some()) {
                (true, false) => return bad(format!("vessel {}: an outlet needs daughters or a windkessel", v.name)),
                (false, true) => return bad(format!("vessel {}: daughters and a windkessel at one outlet", v.name)),
                _ => {}
            }
            let mut ds = Vec::new();
            for d in &v.daughters {
                let &j = index.get(d.as_str()).ok_or_else(|| NetworkError::Spec(format!("vessel {}: no vessel named {d}", v.name)))?;
                if parent[j].is_some() || j == i {
                    return bad(format!("vessel {d} has two parents (or is its own daughter)"));
                }
                parent[j] = Some(i);
                inlet_junction[j] = Some(junctions.len());
                ds.push(j);
            }
            if !ds.is_empty() {
                outlet_junction[i] = Some(junctions.len());
                junctions.push((i, ds));
            }
        }
        let roots: Vec<usize> = (0..spec.vessels.len()).filter(|&i| parent[i].is_none()).collect();
        if roots.len() != 1 {
            return bad(format!("the network needs exactly one root vessel (no one's daughter), has {}", roots.len()));
        }
        let root = roots[0];
        // post-order from the root: daughters before parents; a cycle leaves vessels unvisited
        let mut order = Vec::new();
        fn visit(i: usize, spec: &NetworkSpec, index: &HashMap<&str, usize>, order: &mut Vec<usize>) {
            for d in &spec.vessels[i].daughters {
                visit(index[d.as_str()], spec, index, order);
            }
            order.push(i);
        }
        visit(root, &spec, &index, &mut order);
        if order.len() != spec.vessels.len() {
            return bad("the vessels do not form a tree".into());
        }
        let mut vessels = Vec::new();
        for (i, v) in spec.vessels.iter().enumerate() {
            let p = Network::vessel_params(&spec, v, i == root);
            let mut a = Artery::new(p).map_err(|e| NetworkError::Vessel { vessel: v.name.clone(), source: e })?;
            // the benchmark's initial state: P = P_d, Q = 0 everywhere (the tube law's reference)
            a.equilibrate(spec.p_dia, 0.0).map_err(|e| NetworkError::Vessel { vessel: v.name.clone(), source: e })?;
            vessels.push(a);
        }
        let nj = junctions.len();
        Ok(Network {
            vessels,
            inlet_junction,
            outlet_junction,
            junctions,
            order,
            root,
            p_j: vec![spec.p_dia; nj],
            p_j_prev: vec![spec.p_dia; nj],
            jac: None,
            time: 0.0,
            inflow_override: None,
            evals: 0,
            jacobians: 0,
            steps: 0,
            spec,
        })
    }

    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.spec.vessels.iter().position(|v| v.name == name)
    }

    /// The junction pressure a parent's outlet presents: p_n + rho max(u_n, 0)^2/2.
    fn outlet_total_pressure(a: &Artery, rho: f64) -> f64 {
        let n = a.params().n_cells;
        let u = a.u()[n].max(0.0);
        a.p()[n] + 0.5 * rho * u * u
    }

    /// Step every vessel once from the saved states with the junction pressures `pj`; returns the
    /// residuals F_J = p_J(parent) - pj_J.
    fn evaluate(&mut self, saved: &[Artery], pj: &[f64], q_in: f64) -> Result<Vec<f64>, NetworkError> {
        self.evals += 1;
        let dt = self.spec.dt;
        let mut q_u = vec![0.0; self.vessels.len()];
        for &i in &self.order {
            let a = &mut self.vessels[i];
            a.restore(&saved[i]);
            let inlet = match self.inlet_junction[i] {
                Some(j) => pj[j],
                None => q_in,
            };
            // the outflow into the junction: the float sum of the daughters' inflows (ignored with a
            // Windkessel outlet)
            let q_d: f64 = match self.outlet_junction[i] {
                Some(j) => self.junctions[j].1.iter().map(|&d| q_u[d]).sum(),
                None => 0.0,
            };
            a.advance(dt, inlet, q_d).map_err(|e| NetworkError::Vessel { vessel: self.spec.vessels[i].name.clone(), source: e })?;
            q_u[i] = a.q_u();
        }
        Ok(self
            .junctions
            .iter()
            .zip(pj)
            .map(|((parent, _), &p)| Network::outlet_total_pressure(&self.vessels[*parent], self.spec.rho) - p)
            .collect())
    }

    /// One time step of dt for the whole tree. On an error every vessel is back at the start of the
    /// step (the network stays consistent and can go on, with other inputs or parameters).
    pub fn step(&mut self) -> Result<(), NetworkError> {
        let t_end = self.time + self.spec.dt;
        let q_in = self.inflow_override.unwrap_or_else(|| self.spec.inflow.at(t_end));
        let saved: Vec<Artery> = self.vessels.iter().map(Artery::snapshot).collect();
        let nj = self.junctions.len();
        let r = if nj == 0 { self.evaluate(&saved, &[], q_in).map(|_| ()) } else { self.solve_junctions(&saved, q_in) };
        if let Err(e) = r {
            for (a, s) in self.vessels.iter_mut().zip(&saved) {
                a.restore(s);
            }
            return Err(e);
        }
        self.time = t_end;
        self.steps += 1;
        Ok(())
    }

    fn junction_error(&self, message: String) -> NetworkError {
        NetworkError::Junction { parent: self.spec.vessels[self.junctions[0].0].name.clone(), time: self.time, message }
    }

    /// Newton on the junction pressures: a finite-difference Jacobian (one evaluation a junction),
    /// kept over the steps while each iteration reduces the residual at least fourfold.
    fn solve_junctions(&mut self, saved: &[Artery], q_in: f64) -> Result<(), NetworkError> {
        let nj = self.junctions.len();
        let scale = self.spec.p_dia.abs().max(1e3);
        let tol = JUNCTION_RTOL * scale;
        let max_abs = |f: &[f64]| f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // first guess: linear extrapolation of the last two steps
        let mut x: Vec<f64> = (0..nj).map(|j| 2.0 * self.p_j[j] - self.p_j_prev[j]).collect();
        let mut f = self.evaluate(saved, &x, q_in)?;
        let mut norm = max_abs(&f);
        for _ in 0..JUNCTION_MAX_EVALS {
            if norm <= tol {
                self.p_j_prev = std::mem::replace(&mut self.p_j, x);
                return Ok(());
            }
            if self.jac.is_none() {
                let d = JUNCTION_FD * scale;
                let mut jac = vec![0.0; nj * nj];
                for c in 0..nj {
                    let mut xp = x.clone();
                    xp[c] += d;
                    let fp = self.evaluate(saved, &xp, q_in)?;
                    for r in 0..nj {
                        jac[r * nj + c] = (fp[r] - f[r]) / d;
                    }
                }
                self.jacobians += 1;
                self.jac = Some(jac);
            }
            let dx =
                solve_dense(self.jac.as_ref().unwrap(), &f, nj).ok_or_else(|| self.junction_error("singular junction Jacobian".into()))?;
            for j in 0..nj {
                x[j] -= dx[j];
            }
            f = self.evaluate(saved, &x, q_in)?;
            let new_norm = max_abs(&f);
            if !(new_norm <= 0.25 * norm) {
                // slow or diverging: a fresh Jacobian for the next iteration
                self.jac = None;
            }
            norm = new_norm;
        }
        Err(self.junction_error(format!("no convergence in {JUNCTION_MAX_EVALS} iterations (residual {norm:e} Pa, tolerance {tol:e} Pa)")))
    }

    /// The junction's mass balance: the parent's outflow minus the sum of the daughters' inflows
    /// (m^3/s), per junction: zero to round-off.
    pub fn junction_mass_defects(&self) -> Vec<f64> {
        self.junctions.iter().map(|(p, ds)| self.vessels[*p].q_out() - ds.iter().map(|&d| self.vessels[d].q_u()).sum::<f64>()).collect()
    }

    /// The junction pressure mismatch: parent's total outlet pressure minus each daughter's inlet
    /// total pressure (Pa), the largest magnitude per junction.
    pub fn junction_pressure_defects(&self) -> Vec<f64> {
        let rho = self.spec.rho;
        self.junctions
            .iter()
            .map(|(p, ds)| {
                let pj = Network::outlet_total_pressure(&self.vessels[*p], rho);
                ds.iter()
                    .map(|&d| {
                        let a = &self.vessels[d];
                        let u = a.u()[0].max(0.0);
                        pj - (a.p()[0] + 0.5 * rho * u * u)
                    })
                    .fold(0.0f64, |m, v| if v.abs() > m.abs() { v } else { m })
            })
            .collect()
    }

    /// The names of [`Network::sites`], in its order.
    pub const SITES: [&'static str; 8] = ["P_in", "P_mid", "P_out", "Q_in", "Q_mid", "Q_out", "r_mid", "r_out"];

    /// Vessel i's values at its inlet, mid-length and outlet: P_in, P_mid, P_out (Pa), Q_in (the
    /// inlet flux of the mass balance), Q_mid (pi R^2 u), Q_out (the outflow) (m^3/s), r_mid, r_out
    /// (m). Mid-length of an odd number of cells: the mean of the two middle nodes.
    pub fn sites(&self, i: usize) -> [f64; 8] {
        let a = &self.vessels[i];
        let n = a.params().n_cells;
        let mid = |x: &[f64]| if n.is_multiple_of(2) { x[n / 2] } else { 0.5 * (x[n / 2] + x[n / 2 + 1]) };
        let q = |k: usize| PI * a.r()[k] * a.r()[k] * a.u()[k];
        let q_mid = if n.is_multiple_of(2) { q(n / 2) } else { 0.5 * (q(n / 2) + q(n / 2 + 1)) };
        [a.p()[0], mid(a.p()), a.p()[n], a.q_u(), q_mid, a.q_out(), mid(a.r()), a.r()[n]]
    }

    /// The blood volume of all vessels (m^3).
    pub fn volume(&self) -> f64 {
        self.vessels.iter().map(Artery::volume).sum()
    }

    pub fn root(&self) -> usize {
        self.root
    }
}

/// Solve the dense n x n system J x = b (row-major J) by Gaussian elimination with partial pivoting;
/// None if singular.
fn solve_dense(j: &[f64], b: &[f64], n: usize) -> Option<Vec<f64>> {
    let m = nalgebra::DMatrix::from_row_slice(n, n, j);
    let v = nalgebra::DVector::from_column_slice(b);
    m.lu().solve(&v).map(|x| x.iter().copied().collect())
}
