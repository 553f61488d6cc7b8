//! Damped Newton's method (error-oriented, after Deuflhard's NLEQ-ERR) on the assembled discrete
//! equations, with the analytic Jacobian and its block factorisation kept between calls while it
//! works (simplified Newton).
//!
//! Each iteration: correction d = -J^{-1} F(y); trial y + lambda d; simplified correction
//! d' = -J^{-1} F(y + lambda d) with the same factors. The trial is accepted if the natural
//! monotonicity test |d'| <= (1 - lambda/4) |d| holds; otherwise the Jacobian is refreshed at y (if
//! it was not fresh) or lambda is halved (down to 1/64). After acceptance, d' is the next correction
//! (no new residual needed) unless the contraction rate |d'|/|d| exceeds [`REFRESH_RATE`] (or
//! [`NewtonOptions::reuse`] is false), in which case the Jacobian is refreshed. Converged when, with
//! a full step, |d'| < tol or the estimated remaining error rate/(1-rate) |d'| < tol; d' is then
//! applied. The count of residual evaluations is what `max_evals` limits.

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
