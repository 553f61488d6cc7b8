//! Damped Newton's method (error-oriented, after Deuflhard's NLEQ-ERR) on the assembled discrete
//! equations, with the analytic Jacobian and its block factorisation kept between calls while it
//! works (simplified Newton).
//!
//! Each iteration: correction d = -J^{-1} F(y); trial y + lambda d; simplified correction
//! d' = -J^{-1} F(y + lambda d) with the same factors. The trial is accepted if the natural
//! monotonicity test |d'| <= (1 - lambda/4) |d| holds; otherwise the Jacobian is refreshed at y (if
//! it was not fresh) or lambda is halved (down to 1/64). After acceptance, d' is the next correction
//! (no new residual needed) unless the contraction rate |d'|/|d| exceeds [`REFRESH_RATE`], the step
//! was damped, or [`NewtonOptions::reuse`] is false, in which case the Jacobian is refreshed (and
//! its correction, if below tol, is the answer); lambda is doubled (at most 1). Converged when, with
//! a full step, |d'| < tol or the estimated remaining error rate/(1-rate) |d'| < tol; d' is then
//! applied. With kept factors, the first correction d is the answer if |d| < tol or if the rate
//! kept from the last full step says rate/(1-rate) |d| < tol. The count of residual evaluations is
//! what `max_evals` limits. The tolerance bounds an estimate: measured in the unit tests, the answer
//! lies within 5.8 tol of the root (from starts 0.25-0.4 away, n = 16).

use nalgebra::Vector4;
use serde::{Deserialize, Serialize};

use super::discrete::{self, Grid, Mid, Mode};
use super::numerics::BlockTridiag;

/// Contraction rate above which the kept Jacobian is refreshed.
pub const REFRESH_RATE: f64 = 0.2;

/// What one Newton solve may do.
#[derive(Clone, Copy, Debug)]
pub struct NewtonOptions {
    /// Largest number of residual evaluations.
    pub max_evals: usize,
    /// Tolerance on the max-norm of the correction, in solver units (all unknowns are O(1) there).
    pub tol: f64,
    /// Keep the Jacobian factors between iterations and calls (simplified Newton), and accept the first
    /// correction with the contraction rate of the previous solve. False: a fresh Jacobian at every
    /// correction that the monotonicity test does not accept at once (static solves).
    pub reuse: bool,
}

/// What a solve cost: residual evaluations and Jacobian factorisations.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NewtonCount {
    pub evals: usize,
    pub factorisations: u64,
}

/// A solve that did not converge: its cost and why.
#[derive(Clone, Debug)]
pub struct NewtonFailure {
    pub count: NewtonCount,
    pub message: String,
}

/// The matrix, its kept factors and the scratch of the Newton solver. Serialised with the segment's
/// state, so that a restored FMU state continues bit for bit (the kept factors shape the next iterates).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NewtonWork {
    /// Jacobian (factored in place) and right-hand side.
    pub sys: BlockTridiag,
    /// Tensions at the mid-points (scratch of `assemble`).
    pub mids: Vec<Mid>,
    /// `sys` holds valid factors of a Jacobian.
    pub factored: bool,
    /// Last observed contraction rate of the simplified iteration (1 = unknown).
    pub theta: f64,
    #[serde(skip)]
    scratch: Scratch,
}

/// Correction vectors, rebuilt on demand (not part of the state).
#[derive(Clone, Debug, Default)]
struct Scratch {
    d: Vec<Vector4<f64>>,
    dbar: Vec<Vector4<f64>>,
    trial: Vec<Vector4<f64>>,
}

fn add(y: &mut [Vector4<f64>], d: &[Vector4<f64>]) {
    for (yi, di) in y.iter_mut().zip(d) {
        *yi += di;
    }
}

impl NewtonWork {
    /// Work for `rows` nodes; no factors yet.
    pub fn new(rows: usize) -> Self {
        NewtonWork {
            sys: BlockTridiag::new(rows),
            mids: Vec::with_capacity(rows.saturating_sub(1)),
            factored: false,
            theta: 1.0,
            scratch: Scratch::default(),
        }
    }

    /// The correction -J^{-1} F(y) into `out`, refreshing the Jacobian if asked or if no factors are
    /// kept. Returns its max-norm (computed in the backward sweep, [`BlockTridiag::back_substitute`]:
    /// no extra pass over the vector).
    fn correction(
        &mut self,
        g: &Grid,
        mode: Mode,
        y: &[Vector4<f64>],
        refresh: bool,
        count: &mut NewtonCount,
        out: &mut Vec<Vector4<f64>>,
    ) -> Result<f64, String> {
        let refresh = refresh || !self.factored;
        count.evals += 1;
        if refresh {
            if let Err(m) = discrete::assemble(g, mode, y, &mut self.sys, &mut self.mids, true) {
                self.factored = false;
                return Err(m);
            }
            if !self.sys.factor() {
                self.factored = false;
                return Err("singular or non-finite Newton matrix".into());
            }
            self.factored = true;
            count.factorisations += 1;
            // the forward sweep row by row, as fused below (the same arithmetic as solve_factored)
            for i in 0..self.sys.rows() {
                self.sys.forward_row(i);
            }
        } else {
            // kept factors: the residual with the forward sweep fused into its assembly
            discrete::assemble_residual_forward(g, mode, y, &mut self.sys, &mut self.mids)?;
        }
        let mut b = std::mem::take(&mut self.sys.rhs);
        let norm = self.sys.back_substitute(&mut b);
        std::mem::swap(out, &mut b);
        self.sys.rhs = b;
        norm.ok_or_else(|| "non-finite Newton correction".into())
    }

    /// Solves F(y) = 0 from the initial guess `y` (overwritten by the solution). On failure `y` holds the
    /// last accepted iterate and the kept factors are dropped.
    pub fn solve(&mut self, g: &Grid, mode: Mode, y: &mut [Vector4<f64>], opt: &NewtonOptions) -> Result<NewtonCount, NewtonFailure> {
        let mut s = std::mem::take(&mut self.scratch);
        let out = self.iterate(g, mode, y, opt, &mut s);
        self.scratch = s;
        out
    }

    fn iterate(
        &mut self,
        g: &Grid,
        mode: Mode,
        y: &mut [Vector4<f64>],
        opt: &NewtonOptions,
        s: &mut Scratch,
    ) -> Result<NewtonCount, NewtonFailure> {
        let NewtonOptions { max_evals, tol, reuse } = *opt;
        let mut count = NewtonCount::default();
        let m = y.len();
        // every entry of the three vectors is written before it is read (d and dbar by `correction`,
        // trial from y and d), so they are only sized here, not cleared: zeroing them was three
        // memsets of the whole state a solve
        for v in [&mut s.d, &mut s.dbar, &mut s.trial] {
            if v.len() != m {
                v.clear();
                v.resize(m, Vector4::zeros());
            }
        }
        let fail = |count: NewtonCount, message: String| NewtonFailure { count, message };
        let mut fresh = !self.factored || !reuse;
        let mut nd = self.correction(g, mode, y, !reuse, &mut count, &mut s.d).map_err(|e| fail(count, e))?;
        // first correction: accept with the contraction rate of the previous iterations (Hairer & Wanner's
        // estimate eta |d|, eta = theta/(1 - theta)) when the kept Jacobian is in use
        let th = self.theta;
        if nd < tol || (reuse && !fresh && th < 0.5 && th / (1.0 - th) * nd < tol) {
            add(y, &s.d);
            return Ok(count);
        }
        let mut lambda: f64 = 1.0;
        loop {
            if count.evals >= max_evals {
                self.factored = false;
                return Err(fail(count, format!("Newton did not converge in {max_evals} residual evaluations (last correction {nd:.3e})")));
            }
            for ((t, yi), di) in s.trial.iter_mut().zip(y.iter()).zip(&s.d) {
                *t = yi + di * lambda;
            }
            // |dbar| (exactly, not theta |d|: it becomes |d| if dbar is the next correction)
            let mut ndbar = f64::INFINITY;
            let theta = match self.correction(g, mode, &s.trial, false, &mut count, &mut s.dbar) {
                Ok(nb) => {
                    ndbar = nb;
                    nb / nd
                }
                Err(_) => f64::INFINITY,
            };
            if lambda == 1.0 && theta.is_finite() {
                self.theta = theta.min(1.0);
            }
            if theta <= 1.0 - lambda / 4.0 {
                y.copy_from_slice(&s.trial);
                let nbar = theta * nd;
                if lambda == 1.0 && (nbar < tol || (theta < 0.5 && theta / (1.0 - theta) * nbar < tol)) {
                    add(y, &s.dbar);
                    return Ok(count);
                }
                if theta > REFRESH_RATE || lambda < 1.0 || !reuse {
                    nd = self.correction(g, mode, y, true, &mut count, &mut s.d).map_err(|e| fail(count, e))?;
                    fresh = true;
                } else {
                    std::mem::swap(&mut s.d, &mut s.dbar);
                    nd = ndbar;
                    fresh = false;
                }
                if nd < tol {
                    add(y, &s.d);
                    return Ok(count);
                }
                lambda = (2.0 * lambda).min(1.0);
            } else if !fresh {
                nd = self.correction(g, mode, y, true, &mut count, &mut s.d).map_err(|e| fail(count, e))?;
                fresh = true;
            } else {
                lambda *= 0.5;
                if lambda < 1.0 / 64.0 {
                    self.factored = false;
                    return Err(fail(
                        count,
                        format!(
                            "damped Newton failed: no acceptable step down to lambda = 1/64 (correction {nd:.3e}, contraction {theta:.3e})"
                        ),
                    ));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    //! The solver against a plain Newton iteration written out here (fresh Jacobian, full steps, to
    //! round-off): its answer to the tolerance, and its cost against the rules of the module's doc
    //! (which corrections reuse the kept factors, when the first correction is accepted on the kept
    //! rate, when the Jacobian is refreshed, how steps are damped).
    use super::*;
    use crate::artery::discrete::Wall;
    use crate::artery::physics::{Material, stent_profile};

    const N: usize = 16;

    type State = Vec<Vector4<f64>>;
    const TOL: f64 = 1e-10;

    /// A stented, viscous segment of 16 cells (solver units).
    fn grid() -> Grid {
        let dx = 10.0 / N as f64;
        Grid {
            n: N,
            dx,
            c_mid: (0..N).map(|j| stent_profile((j as f64 + 0.5) * dx, 4.0, 5.0, 1.25)).collect(),
            c_end: [1.0, 1.0],
            mu: 0.05,
            l_star: 10.0 / 1.2,
            mat: Material { c1: 0.38, c2: 0.26, c3: 0.046 },
            eta_w: 0.0,
            zc: 0.7,
            wall: Wall::Membrane,
            fric: 8.0,
            alpha: 1.0,
        }
    }

    /// The state of the previous time level, and the start of every solve: smooth, non-uniform,
    /// moving, far from the step's solution (0.25-0.4 in the max-norm).
    fn previous(g: &Grid) -> Vec<Vector4<f64>> {
        (0..=g.n)
            .map(|i| {
                let x = i as f64 * g.dx;
                Vector4::new(0.1 + 0.05 * (0.7 * x).sin(), 0.4 + 0.02 * (1.3 * x).cos(), 1.3 + 0.1 * (0.9 * x).sin(), x / 1.2)
            })
            .collect()
    }

    /// The BDF1 step of size h from `prev` (hist = -y^n) with the inlet pressure p_u.
    struct Step {
        h: f64,
        p_u: f64,
        hist_u: Vec<f64>,
        hist_a: Vec<f64>,
    }

    impl Step {
        fn new(prev: &[Vector4<f64>], h: f64, p_u: f64) -> Self {
            Step { h, p_u, hist_u: prev.iter().map(|y| -y[0]).collect(), hist_a: prev.iter().map(|y| -y[2] * y[2]).collect() }
        }
        fn mode(&self) -> Mode<'_> {
            Mode::Dynamic { h: self.h, a0: 1.0, hist_u: &self.hist_u, hist_a: &self.hist_a, p_u: self.p_u, q_d: 0.05, q_u: None, wk: None }
        }
    }

    /// Steps whose full Newton steps are all accepted (no damping), from `previous`.
    const UNDAMPED: [(f64, f64); 5] = [(0.01, 0.41), (1.0, 0.5), (10.0, 0.6), (10.0, 0.1), (10.0, -0.2)];
    /// Steps that need damping from `previous`: (100, 3) and (100, 30) fold the wall with plain Newton.
    const DAMPED: [(f64, f64); 4] = [(10.0, 1.0), (10.0, 2.0), (100.0, 3.0), (100.0, 30.0)];
    /// A step where no trial down to lambda = 1/64 is acceptable.
    const HOPELESS: (f64, f64) = (1e4, 100.0);

    fn opts(tol: f64, reuse: bool) -> NewtonOptions {
        NewtonOptions { max_evals: 60, tol, reuse }
    }

    fn max_norm(v: &[Vector4<f64>]) -> f64 {
        v.iter().map(|d| d.abs().max()).fold(0.0, f64::max)
    }

    fn max_diff(a: &[Vector4<f64>], b: &[Vector4<f64>]) -> f64 {
        a.iter().zip(b).map(|(x, y)| (x - y).abs().max()).fold(0.0, f64::max)
    }

    /// The Newton correction -J(y)^{-1} F(y) with a fresh Jacobian, by the plain assembly and solve.
    fn newton_correction(g: &Grid, mode: Mode, y: &[Vector4<f64>]) -> Result<Vec<Vector4<f64>>, String> {
        let mut sys = BlockTridiag::new(y.len());
        discrete::assemble(g, mode, y, &mut sys, &mut Vec::new(), true)?;
        if !sys.solve_in_place() {
            return Err("singular".into());
        }
        Ok(sys.rhs)
    }

    /// Plain Newton: a fresh Jacobian and a full step every iteration, until the correction is at
    /// round-off (1e-14). The root and the number of corrections not below `tol`; Err if it fails.
    fn plain_newton(g: &Grid, mode: Mode, y0: &[Vector4<f64>], tol: f64) -> Result<(Vec<Vector4<f64>>, usize), String> {
        let mut y = y0.to_vec();
        let mut above = 0;
        for _ in 0..30 {
            let d = newton_correction(g, mode, &y)?;
            let nd = max_norm(&d);
            add(&mut y, &d);
            above += usize::from(nd >= tol);
            if nd < 1e-14 {
                return Ok((y, above));
            }
        }
        Err("plain Newton did not converge in 30 iterations".into())
    }

    /// The error of `y` as a root: its distance to plain Newton's root from `y`.
    fn root_error(g: &Grid, mode: Mode, y: &[Vector4<f64>]) -> f64 {
        let (root, _) = plain_newton(g, mode, y, TOL).unwrap();
        max_diff(y, &root)
    }

    /// The factors a reference solve starts from, and its cost so far.
    struct Kept {
        sys: Option<BlockTridiag>,
        count: NewtonCount,
    }

    impl Kept {
        /// The correction at y with the kept factors, or with fresh ones (refresh, or none kept);
        /// None where the residual, the factorisation or the solve fails.
        fn correction(&mut self, g: &Grid, mode: Mode, y: &[Vector4<f64>], refresh: bool) -> Option<(State, f64)> {
            self.count.evals += 1;
            let mut sys = BlockTridiag::new(y.len());
            let d = match self.sys.as_ref().filter(|_| !refresh) {
                Some(kept) => {
                    discrete::assemble(g, mode, y, &mut sys, &mut Vec::new(), false).ok()?;
                    let mut d = sys.rhs;
                    kept.solve_factored(&mut d).then_some(d)?
                }
                None => {
                    self.sys = None;
                    discrete::assemble(g, mode, y, &mut sys, &mut Vec::new(), true).ok()?;
                    if !sys.factor() {
                        return None;
                    }
                    self.count.factorisations += 1;
                    let mut d = sys.rhs.clone();
                    let ok = sys.solve_factored(&mut d);
                    self.sys = Some(sys);
                    ok.then_some(d)?
                }
            };
            let nd = max_norm(&d);
            Some((d, nd))
        }
    }

    /// The solver's decisions written out from the module doc, with the plain assembly and solve,
    /// from the factors and rate `w` keeps. At y: the correction d, with fresh factors if `reuse` is
    /// false; the answer y + d if |d| < tol, or, with kept factors, if the kept rate theta says
    /// theta/(1 - theta) |d| < tol. Else trials y + lambda d (lambda = 1 first) and their simplified
    /// corrections dbar with the same factors, theta = |dbar|/|d| (infinite where the trial's residual
    /// fails), kept as the rate at full steps. A trial is accepted if theta <= 1 - lambda/4;
    /// otherwise the factors are refreshed at y if they were not fresh, else lambda is halved, and
    /// the solve fails below 1/64. An accepted full step is the answer plus dbar if |dbar| < tol or
    /// theta/(1 - theta) |dbar| < tol (theta < 1/2). Else dbar is the next correction, unless theta
    /// exceeds REFRESH_RATE, the step was damped or `reuse` is false: then a fresh correction, the
    /// answer if below tol. Lambda is doubled (at most 1) after an accepted step. Returns the answer
    /// (or the error and the last accepted iterate), the cost, and the kept rate.
    fn reference(
        g: &Grid,
        mode: Mode,
        y0: &[Vector4<f64>],
        opt: &NewtonOptions,
        w: &NewtonWork,
    ) -> (Result<State, State>, NewtonCount, f64) {
        let NewtonOptions { max_evals, tol, reuse } = *opt;
        let mut k = Kept { sys: w.factored.then(|| w.sys.clone()), count: NewtonCount::default() };
        let mut rate = w.theta;
        let mut y = y0.to_vec();
        let mut fresh = k.sys.is_none() || !reuse;
        let Some((mut d, mut nd)) = k.correction(g, mode, &y, !reuse) else { return (Err(y), k.count, rate) };
        let eta = |theta: f64| theta / (1.0 - theta);
        if nd < tol || (!fresh && rate < 0.5 && eta(rate) * nd < tol) {
            add(&mut y, &d);
            return (Ok(y), k.count, rate);
        }
        let mut lambda: f64 = 1.0;
        while k.count.evals < max_evals {
            let trial: State = y.iter().zip(&d).map(|(yi, di)| yi + di * lambda).collect();
            let simplified = k.correction(g, mode, &trial, false);
            let theta = simplified.as_ref().map_or(f64::INFINITY, |(_, nb)| nb / nd);
            if lambda == 1.0 && theta.is_finite() {
                rate = theta.min(1.0);
            }
            if theta <= 1.0 - lambda / 4.0 {
                let (dbar, nbar) = simplified.unwrap();
                y = trial;
                if lambda == 1.0 && (nbar < tol || (theta < 0.5 && eta(theta) * nbar < tol)) {
                    add(&mut y, &dbar);
                    return (Ok(y), k.count, rate);
                }
                if theta > REFRESH_RATE || lambda < 1.0 || !reuse {
                    let Some(c) = k.correction(g, mode, &y, true) else { return (Err(y), k.count, rate) };
                    (d, nd, fresh) = (c.0, c.1, true);
                } else {
                    (d, nd, fresh) = (dbar, nbar, false);
                }
                if nd < tol {
                    add(&mut y, &d);
                    return (Ok(y), k.count, rate);
                }
                lambda = (2.0 * lambda).min(1.0);
            } else if !fresh {
                let Some(c) = k.correction(g, mode, &y, true) else { return (Err(y), k.count, rate) };
                (d, nd, fresh) = (c.0, c.1, true);
            } else {
                lambda /= 2.0;
                if lambda < 1.0 / 64.0 {
                    return (Err(y), k.count, rate);
                }
            }
        }
        (Err(y), k.count, rate)
    }

    /// The solve of `w` against the reference from the same factors and rate: the same cost, the
    /// same answer (to round-off) or the same failure and last iterate, and the same kept rate.
    fn check_against_reference(
        g: &Grid,
        mode: Mode,
        start: &[Vector4<f64>],
        opt: &NewtonOptions,
        w: &mut NewtonWork,
        what: &str,
    ) -> NewtonCount {
        let (expected, cost, rate) = reference(g, mode, start, opt, w);
        let mut y = start.to_vec();
        let got = w.solve(g, mode, &mut y, opt);
        let count = match (&got, &expected) {
            (Ok(c), Ok(e)) => {
                assert!(max_diff(&y, e) <= 1e-14, "{what}: answers differ by {:e}", max_diff(&y, e));
                *c
            }
            (Err(f), Err(e)) => {
                assert_eq!(&y, e, "{what}: the last iterate");
                assert!(!w.factored, "{what}: a failure drops the factors");
                f.count
            }
            _ => panic!("{what}: the solver gives {:?}, the reference {}", got.as_ref().map_err(|f| &f.message), expected.is_ok()),
        };
        assert_eq!(count, cost, "{what}");
        assert_eq!(w.theta, rate, "{what}: the kept rate");
        count
    }

    /// The answer is a root to the tolerance, from far and from near, with fresh and with kept
    /// factors. The tolerance bounds the correction, and the remaining error is an estimate
    /// (theta/(1 - theta) |dbar|): it is allowed 10 tol, and the worst seen is printed.
    #[test]
    fn the_answer_is_a_root_to_the_tolerance() {
        let g = grid();
        let prev = previous(&g);
        let mut worst: f64 = 0.0;
        for (h, p_u) in UNDAMPED.into_iter().chain(DAMPED) {
            let st = Step::new(&prev, h, p_u);
            for reuse in [false, true] {
                let mut w = NewtonWork::new(N + 1);
                let mut y = prev.clone();
                w.solve(&g, st.mode(), &mut y, &opts(TOL, reuse)).unwrap();
                assert!(max_diff(&y, &prev) > 0.1, "h {h}, p_u {p_u}: the solve starts far from its answer");
                let e = root_error(&g, st.mode(), &y);
                assert!(e <= 10.0 * TOL, "h {h}, p_u {p_u}, reuse {reuse}: error {e:e}");
                worst = worst.max(e / TOL);
                // the next solves start from this answer with the kept factors (reuse: true) or not
                for f in [1.01, 1.1, 1.5] {
                    let st2 = Step::new(&prev, h, p_u * f);
                    let (mut w2, mut y2) = (w.clone(), y.clone());
                    w2.solve(&g, st2.mode(), &mut y2, &opts(TOL, reuse)).unwrap();
                    let e = root_error(&g, st2.mode(), &y2);
                    assert!(e <= 10.0 * TOL, "h {h}, p_u {p_u} x {f}, reuse {reuse}: error {e:e}");
                    worst = worst.max(e / TOL);
                }
            }
        }
        eprintln!("largest error of an answer: {worst:.2} tol");
    }

    /// The solver makes the documented decisions of [`reference`], without and with reuse, from
    /// far (`previous`) and from near (the answer of a step with 1 % more pressure), with fresh
    /// factors and with the factors and rate that step left behind (which a solve without reuse
    /// must not use), with and without damping (the damped cases include accepted damped steps
    /// that contract faster than REFRESH_RATE), to the failure where no step down to lambda = 1/64
    /// is acceptable, and where max_evals stops it.
    #[test]
    fn the_solver_makes_the_documented_decisions() {
        let g = grid();
        let prev = previous(&g);
        let (mut damped, mut kept_only) = (0, 0);
        for (h, p_u) in UNDAMPED.into_iter().chain(DAMPED).chain([(30.0, 2.0), (100.0, 0.0), HOPELESS]) {
            let st = Step::new(&prev, h, p_u);
            // a solve that leaves factors behind, and its answer: the near start of the next solve
            let mut used = NewtonWork::new(N + 1);
            let mut near = prev.clone();
            let near_ok = used.solve(&g, Step::new(&prev, h, 1.01 * p_u).mode(), &mut near, &opts(TOL, true)).is_ok();
            assert_eq!(near_ok, (h, p_u) != HOPELESS);
            for start in [&prev, &near] {
                for w in [NewtonWork::new(N + 1), used.clone()] {
                    for reuse in [false, true] {
                        for max_evals in [60, 6] {
                            let what = format!("h {h}, p_u {p_u}, reuse {reuse}, factored {}, max_evals {max_evals}", w.factored);
                            let opt = NewtonOptions { max_evals, tol: TOL, reuse };
                            let c = check_against_reference(&g, st.mode(), start, &opt, &mut w.clone(), &what);
                            // without reuse a factorisation serves one correction and one trial: more is a rejected trial
                            damped += usize::from(!reuse && c.evals as u64 > 2 * c.factorisations);
                            kept_only += usize::from(c.factorisations == 0);
                        }
                    }
                }
            }
        }
        eprintln!("{damped} solves without reuse with rejected trials, {kept_only} on kept factors only");
        assert!(damped >= 10 && kept_only >= 20, "{damped} damped solves, {kept_only} with kept factors only");
    }

    /// Without reuse, where no step is damped, the solver costs no more factorisations than plain
    /// Newton has corrections above the tolerance (it adds a simplified correction to each).
    #[test]
    fn without_reuse_the_cost_is_at_most_plain_newtons() {
        let g = grid();
        let prev = previous(&g);
        for (h, p_u) in UNDAMPED {
            let st = Step::new(&prev, h, p_u);
            let mut y = prev.clone();
            let c = NewtonWork::new(N + 1).solve(&g, st.mode(), &mut y, &opts(TOL, false)).unwrap();
            let (_, plain) = plain_newton(&g, st.mode(), &prev, TOL).unwrap();
            assert!(c.evals as u64 <= 2 * c.factorisations, "h {h}, p_u {p_u}: {c:?}");
            assert!(c.factorisations as usize <= plain, "h {h}, p_u {p_u}: {c:?}, plain Newton {plain}");
        }
    }

    /// The convergence test of a full step at the scale of the first one, whose contraction theta
    /// is not small (0.35-0.67 from `previous`, where the stopping rules differ): with tol between
    /// |dbar| and |d|, the step is the answer when |dbar| < tol, whatever the rate; with theta < 1/2
    /// and tol just above or below theta/(1 - theta) |dbar|, the remaining-error estimate decides.
    #[test]
    fn a_full_step_stops_on_its_correction_or_on_the_rate_estimate() {
        let g = grid();
        let prev = previous(&g);
        for (h, p_u) in [(3.0, 0.7), (10.0, -0.3), (10.0, -0.2), (3.0, 0.5)] {
            let st = Step::new(&prev, h, p_u);
            // the correction at prev (fresh factors), and the simplified one at the trial with them
            let mut k = Kept { sys: None, count: NewtonCount::default() };
            let (d, nd) = k.correction(&g, st.mode(), &prev, true).unwrap();
            let trial: State = prev.iter().zip(&d).map(|(a, b)| a + b).collect();
            let (dbar, nbar) = k.correction(&g, st.mode(), &trial, false).unwrap();
            let theta = nbar / nd;
            assert!(theta > 0.3 && theta < 0.75, "h {h}, p_u {p_u}: theta {theta}");
            let eta = theta / (1.0 - theta);
            // (tolerance, the first full step is the answer)
            let cases = if theta >= 0.5 {
                vec![((nd * nbar).sqrt(), true), (0.99 * nbar, false)]
            } else {
                vec![(1.01 * eta * nbar, true), (0.99 * eta * nbar, false), (0.5 * (theta + eta) * nbar, false)]
            };
            for (tol, stops) in cases {
                let mut y = prev.clone();
                let c = NewtonWork::new(N + 1).solve(&g, st.mode(), &mut y, &opts(tol, false)).unwrap();
                let (expected, cost, _) = reference(&g, st.mode(), &prev, &opts(tol, false), &NewtonWork::new(N + 1));
                assert_eq!(c, cost, "h {h}, p_u {p_u}, tol {tol:e}");
                assert!(max_diff(&y, &expected.unwrap()) <= 1e-14);
                assert_eq!(
                    c == NewtonCount { evals: 2, factorisations: 1 },
                    stops,
                    "h {h}, p_u {p_u}, theta {theta:.3}, tol {tol:e}: {c:?}"
                );
                if stops {
                    let answer: State = trial.iter().zip(&dbar).map(|(a, b)| a + b).collect();
                    assert!(max_diff(&y, &answer) <= 1e-14);
                }
            }
        }
    }

    /// The first correction with the kept factors is accepted when the kept rate theta says the
    /// remaining error, theta/(1 - theta) |d|, is below the tolerance, and only then; never with fresh
    /// factors (the kept rate is not theirs) nor without reuse.
    #[test]
    fn the_first_correction_is_accepted_on_the_kept_rate() {
        let g = grid();
        let prev = previous(&g);
        let st = Step::new(&prev, 1.0, 0.45);
        let mut w = NewtonWork::new(N + 1);
        let mut y0 = prev.clone();
        w.solve(&g, st.mode(), &mut y0, &opts(TOL, true)).unwrap();
        // the next step's problem, and its first correction with the kept factors
        let st2 = Step::new(&prev, 1.0, 0.46);
        let mut d_kept = y0.clone();
        let c = w.clone().solve(&g, st2.mode(), &mut d_kept, &opts(1.0, true)).unwrap();
        assert_eq!(c, NewtonCount { evals: 1, factorisations: 0 });
        let nd = max_diff(&d_kept, &y0);
        assert!(nd > 1e-4, "a first correction of {nd:e}");
        for theta in [0.4, 0.05] {
            let eta = theta / (1.0 - theta);
            w.theta = theta;
            // just below the tolerance: accepted, the kept-factor correction is the answer
            let mut y = y0.clone();
            let c = w.clone().solve(&g, st2.mode(), &mut y, &opts(1.01 * eta * nd, true)).unwrap();
            assert_eq!(c, NewtonCount { evals: 1, factorisations: 0 }, "theta {theta}");
            assert_eq!(y, d_kept);
            // just above: iterated
            let mut y = y0.clone();
            let c = w.clone().solve(&g, st2.mode(), &mut y, &opts(0.99 * eta * nd, true)).unwrap();
            assert!(c.evals > 1, "theta {theta}: {c:?}");
            // without reuse, or with fresh factors: iterated, whatever the kept rate
            for (factored, reuse) in [(true, false), (false, true)] {
                let mut fresh = w.clone();
                fresh.factored = factored;
                let nd_fresh = max_norm(&newton_correction(&g, st2.mode(), &y0).unwrap());
                let mut y = y0.clone();
                let c = fresh.solve(&g, st2.mode(), &mut y, &opts(1.01 * eta * nd_fresh.max(nd), reuse)).unwrap();
                assert_eq!(c.factorisations, 1, "theta {theta}, factored {factored}, reuse {reuse}");
                assert!(c.evals > 1, "theta {theta}, factored {factored}, reuse {reuse}: {c:?}");
            }
        }
        // a first correction below the tolerance is the answer, fresh or kept
        for (factored, reuse) in [(true, true), (false, true), (true, false)] {
            let mut v = w.clone();
            v.factored = factored;
            let mut y = y0.clone();
            let c = v
                .solve(&g, st2.mode(), &mut y, &opts(1.01 * nd.max(max_norm(&newton_correction(&g, st2.mode(), &y0).unwrap())), reuse))
                .unwrap();
            assert_eq!(c.evals, 1, "factored {factored}, reuse {reuse}");
            assert_eq!(c.factorisations, u64::from(!factored || !reuse), "factored {factored}, reuse {reuse}");
        }
    }

    /// Kept factors that contract faster than REFRESH_RATE are kept: the next step's solve (the
    /// stepper's common case) factors nothing, and each of its iterations is one evaluation (when
    /// the rate exceeds REFRESH_RATE the refresh is checked by `the_solver_makes_the_documented_decisions`).
    #[test]
    fn kept_factors_are_kept_while_they_contract() {
        let g = grid();
        let prev = previous(&g);
        for (h, p_u) in UNDAMPED {
            let st = Step::new(&prev, h, p_u);
            let mut w = NewtonWork::new(N + 1);
            let mut y = prev.clone();
            w.solve(&g, st.mode(), &mut y, &opts(TOL, true)).unwrap();
            let st2 = Step::new(&prev, h, p_u * 1.01);
            let mut y2 = y.clone();
            let c = w.solve(&g, st2.mode(), &mut y2, &opts(TOL, true)).unwrap();
            assert_eq!(c.factorisations, 0, "h {h}, p_u {p_u}: {c:?}");
            assert!(w.theta < REFRESH_RATE, "h {h}, p_u {p_u}: kept rate {}", w.theta);
            // linear convergence at a rate below REFRESH_RATE from the first correction nd0: the
            // evaluations are at most 1 + log(tol/nd0)/log(REFRESH_RATE) (+1, the last trial)
            let nd0 = max_norm(&newton_correction(&g, st2.mode(), &y).unwrap());
            let bound = 2.0 + (TOL / nd0).ln() / REFRESH_RATE.ln();
            assert!((c.evals as f64) <= bound, "h {h}, p_u {p_u}: {c:?}, bound {bound:.1}");
        }
    }

    /// Damping: from starts where plain Newton's full step folds the wall or does not converge, the
    /// steps are halved (down to 1/64) and doubled back to 1, and the solve converges; where no step
    /// down to 1/64 is acceptable it fails after the 7 trials lambda = 1, ..., 1/64, and drops its
    /// factors; and it stops at max_evals.
    #[test]
    fn damping_converges_where_full_steps_fail_and_fails_cleanly() {
        let g = grid();
        let prev = previous(&g);
        for (h, p_u) in [(100.0, 3.0), (100.0, 30.0)] {
            let st = Step::new(&prev, h, p_u);
            assert!(plain_newton(&g, st.mode(), &prev, TOL).is_err(), "h {h}, p_u {p_u}: plain Newton fails");
            let mut w = NewtonWork::new(N + 1);
            let mut y = prev.clone();
            let c = w.solve(&g, st.mode(), &mut y, &opts(TOL, false)).unwrap();
            // rejected trials: more evaluations than a correction and a trial a factorisation
            assert!(c.evals as u64 > 2 * c.factorisations, "h {h}, p_u {p_u}: {c:?}");
            assert!(root_error(&g, st.mode(), &y) <= 10.0 * TOL);
            // too few evaluations: the limit, and the factors dropped
            let mut w = NewtonWork::new(N + 1);
            let mut y = prev.clone();
            let f = w.solve(&g, st.mode(), &mut y, &NewtonOptions { max_evals: c.evals - 1, tol: TOL, reuse: false }).unwrap_err();
            assert_eq!(f.count.evals, c.evals - 1);
            assert!(f.message.contains(&format!("did not converge in {} residual evaluations", c.evals - 1)), "{}", f.message);
            assert!(!w.factored);
        }
        // a step so large that every trial down to lambda = 1/64 leaves the wall folded or its
        // correction non-monotone: one correction and the 7 trials
        let st = Step::new(&prev, HOPELESS.0, HOPELESS.1);
        for reuse in [false, true] {
            let mut w = NewtonWork::new(N + 1);
            w.theta = 0.3;
            let mut y = prev.clone();
            let f = w.solve(&g, st.mode(), &mut y, &opts(TOL, reuse)).unwrap_err();
            assert_eq!(w.theta, 0.3, "no full step's rate was measured (its residual failed)");
            assert_eq!(f.count, NewtonCount { evals: 8, factorisations: 1 }, "{}", f.message);
            assert!(f.message.contains("no acceptable step down to lambda = 1/64"), "{}", f.message);
            assert!(!w.factored);
            assert_eq!(y, prev, "the last accepted iterate is the start");
        }
    }
}
