//! Linear stability of the semi-discrete segment (issue 14, docs/stability.md).
//!
//! The dynamic residual of [`super::discrete::assemble`] is F(y) = M y' + K(y) with the BDF derivative
//! y' = (a0 y + hist)/h: its Jacobian is J(h) = (a0/h) M + dK/dy, exactly affine in 1/h. Assembling
//! at the steady state (with the history of a steady state, hist = -a0 y) for h = 1 and h = 1/2
//! (a0 = 1) gives M = J(1/2) - J(1) and K = 2 J(1) - J(1/2) to round-off, i.e. the linearised
//! semi-discrete system M y' + K y = 0 (M singular: p and S are algebraic). Nothing of `assemble` is
//! changed. The ends are either held (p_u and Q_d prescribed) or closed by the linearised lumped model
//! as the segment sees it ([`Lumped`]).
//!
//! Eigenvalues (K + lambda M) v = 0 by shift and invert: B = (K + sigma M)^{-1} M has the eigenvalues
//! nu = 1/(sigma - lambda) (nu = 0 for the infinite ones); its columns outside the support of M
//! vanish, so only the block of B on the differential columns D (those where M has an entry) is
//! needed: a dense real (|D| x |D|) eigenproblem, |D| = 2n + 1 (+ 4 with the lumped ends), solved with
//! nalgebra's Schur decomposition.
//!
//! Everything here is in solver units (see [`super::physics::Scales`]) unless a name says `_hz` or
//! `_per_s`.

use super::Artery;
use super::discrete::{self, Mode, P, R, S, U};
use super::numerics::BlockTridiag;
use crate::circulation::CirculationParams;
use nalgebra::{Complex, DMatrix, DVector, Vector4};
use std::f64::consts::PI;

/// The lumped side as the segment sees it, linearised (SI): the upstream branch C1 (x1) - L1, R2 (x2)
/// - C2 (x3 = p_u) with the aortic valve closed, and the downstream branch L2, R3 (x4 = Q_d) to the
/// venous pressure x5, held fixed:
///
/// C1 x1' = -x2, L1 x2' = x1 - R2 x2 - x3, C2 x3' = x2 - Q_u, L2 x4' = p_d - R3 x4 - x5.
///
/// Q_u is the conservative inlet flux of the scheme, pi [G_{1/2} + (dx/2) d/dt (3 A_0 + A_1)/4]
/// (docs/artery-numerics.md section 3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lumped {
    pub c1: f64,
    pub l1: f64,
    pub r2: f64,
    pub c2: f64,
    pub l2: f64,
    pub r3: f64,
}

impl Lumped {
    pub fn from_circulation(p: &CirculationParams) -> Self {
        Lumped { c1: p.c1, l1: p.l1, r2: p.r2, c2: p.c2, l2: p.l2, r3: p.r3 }
    }
}

impl Default for Lumped {
    fn default() -> Self {
        Lumped::from_circulation(&CirculationParams::default())
    }
}

/// How the segment's ends are closed in the linearisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Closure {
    /// p_u and Q_d prescribed (their perturbations are zero)
    Held,
    /// the linearised lumped model of [`Lumped`]
    Lumped(Lumped),
}

/// The end rows 2 (normal equilibrium) at nodes 0 and n.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum EndRows {
    /// Laplace's law R p = T2 as assembled (the curvature term dropped: R'' = 0 at the end)
    #[default]
    Laplace,
    /// the normal equation with a mirror node, R_{-1} = R_1 (R_{n+1} = R_{n-1}): the membrane's
    /// natural condition R' = 0, with the curvature term -2 T1 (R_1 - R_0)/dx^2
    Natural,
}

/// Cheap variants of the linearised scheme (row replacements in M and K), for diagnosis only.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Variant {
    pub end_rows: EndRows,
    /// hold S at its steady value (no axial wall motion): tangential rows replaced by S_i' = 0
    pub hold_s: bool,
    /// the outlet mass row with the lumped half-cell mass D_t A_n instead of D_t (3 A_n + A_{n-1})/4
    pub lumped_outlet_mass: bool,
    /// the inlet momentum row with D_t u_0 (collocated at x = 0, one-sided difference) instead of the box
    pub nodal_inlet_momentum: bool,
}

/// The linearised semi-discrete system M z' + K z = 0. z = (y_0, ..., y_n[, x1, x2, x3, x4]),
/// y_i = (u_i, p_i, R_i, S_i); index of node i, component c: 4 i + c.
#[derive(Clone, Debug)]
pub struct Pencil {
    pub n: usize,
    pub m: DMatrix<f64>,
    pub k: DMatrix<f64>,
    /// seconds per solver time unit
    pub time_scale: f64,
    /// the steady state (solver units)
    pub y: Vec<Vector4<f64>>,
    pub dx: f64,
    /// max-norm of the residual at the steady state (should be round-off)
    pub residual: f64,
}

#[inline]
pub fn ix(i: usize, c: usize) -> usize {
    4 * i + c
}

fn dense(sys: &BlockTridiag, n: usize) -> DMatrix<f64> {
    let nn = 4 * (n + 1);
    let mut a = DMatrix::zeros(nn, nn);
    for i in 0..=n {
        for r in 0..4 {
            for c in 0..4 {
                a[(ix(i, r), ix(i, c))] = sys.diag[i][(r, c)];
                if i > 0 {
                    a[(ix(i, r), ix(i - 1, c))] = sys.lower[i][(r, c)];
                }
                if i < n {
                    a[(ix(i, r), ix(i + 1, c))] = sys.upper[i][(r, c)];
                }
            }
        }
    }
    a
}

/// Linearise the segment (in its current state, which must be steady, e.g. after
/// [`Artery::equilibrate`]) with the given ends and variant.
pub fn pencil(a: &Artery, closure: Closure, variant: Variant) -> Result<Pencil, String> {
    let w = a.build_work();
    let g = &w.grid;
    let n = g.n;
    let dx = g.dx;
    let sc = a.scales;
    let mut y = vec![Vector4::zeros(); n + 1];
    a.to_solver(&a.u, &a.p, &a.r, &a.s, &mut y);
    let a0 = 1.0;
    let hist_u: Vec<f64> = y.iter().map(|v| -a0 * v[U]).collect();
    let hist_a: Vec<f64> = y.iter().map(|v| -a0 * v[R] * v[R]).collect();
    let (p_u, q_d) = (a.p_u_applied / sc.pressure, a.q_d_applied / sc.flow);
    let mut sys = BlockTridiag::new(n + 1);
    let mut mids = Vec::new();
    let mut jac = |h: f64, sys: &mut BlockTridiag| -> Result<(DMatrix<f64>, f64), String> {
        let mode = Mode::Dynamic { h, a0, hist_u: &hist_u, hist_a: &hist_a, p_u, q_d };
        discrete::assemble(g, mode, &y, sys, &mut mids, true)?;
        let res = sys.rhs.iter().fold(0.0f64, |m, v| m.max(v.amax()));
        Ok((dense(sys, n), res))
    };
    let (j1, res) = jac(1.0, &mut sys)?;
    let (j2, _) = jac(0.5, &mut sys)?;
    let ms = &j2 - &j1;
    let ks = &j1 * 2.0 - &j2;
    let nseg = 4 * (n + 1);
    let extra = if matches!(closure, Closure::Lumped(_)) { 4 } else { 0 };
    let nt = nseg + extra;
    let mut m = DMatrix::zeros(nt, nt);
    let mut k = DMatrix::zeros(nt, nt);
    m.view_mut((0, 0), (nseg, nseg)).copy_from(&ms);
    k.view_mut((0, 0), (nseg, nseg)).copy_from(&ks);

    // ---- variants (row replacements, linearised about the steady state) ----
    let mid = |j: usize| discrete::midpoint(&y[j], &y[j + 1], dx, g.c_mid[j], &g.mat, true);
    if variant.end_rows == EndRows::Natural {
        // row 2 at the ends: -(R p - T2)/R - 2 T1 (R_nb - R_end)/dx^2 (normal equation with a mirror node)
        for (e, nb, j) in [(0usize, 1usize, 0usize), (n, n - 1, n - 1)] {
            let t1 = mid(j)?.t1;
            let r0 = y[e][R];
            let row = ix(e, 2);
            for c in 0..nseg {
                k[(row, c)] = -k[(row, c)] / r0;
                m[(row, c)] = -m[(row, c)] / r0;
            }
            let cc = 2.0 * t1 / (dx * dx);
            k[(row, ix(nb, R))] -= cc;
            k[(row, ix(e, R))] += cc;
        }
    }
    if variant.hold_s {
        for i in 1..n {
            let row = ix(i, 3);
            for c in 0..nt {
                k[(row, c)] = 0.0;
                m[(row, c)] = 0.0;
            }
            k[(row, ix(i, S))] = 1.0;
        }
    }
    if variant.lumped_outlet_mass {
        // M row (n,1): d/dt of (3 A_n + A_{n-1})/4 -> A_n (the flux part is unchanged)
        let row = ix(n, 1);
        m[(row, ix(n - 1, R))] = 0.0;
        m[(row, ix(n, R))] = 2.0 * y[n][R];
    }
    if variant.nodal_inlet_momentum {
        // D_t u_0 + u_0 (u_1 - u_0)/dx + (p_1 - p_0)/dx = 0 (first order, collocated at x = 0)
        let row = ix(0, 0);
        for c in 0..nt {
            k[(row, c)] = 0.0;
            m[(row, c)] = 0.0;
        }
        let (u0, u1) = (y[0][U], y[1][U]);
        m[(row, ix(0, U))] = 1.0;
        k[(row, ix(0, U))] = (u1 - u0) / dx - u0 / dx;
        k[(row, ix(1, U))] = u0 / dx;
        k[(row, ix(0, P))] = -1.0 / dx;
        k[(row, ix(1, P))] = 1.0 / dx;
    }

    // ---- lumped ends ----
    if let Closure::Lumped(l) = closure {
        // solver units: C P/(T F), L F/(T P), R F/P
        let (pp, tt, ff) = (sc.pressure, sc.time, sc.flow);
        let c1 = l.c1 * pp / (tt * ff);
        let c2 = l.c2 * pp / (tt * ff);
        let l1 = l.l1 * ff / (tt * pp);
        let l2 = l.l2 * ff / (tt * pp);
        let r2 = l.r2 * ff / pp;
        let r3 = l.r3 * ff / pp;
        let (x1, x2, x3, x4) = (nseg, nseg + 1, nseg + 2, nseg + 3);
        // C1 x1' + x2 = 0
        m[(x1, x1)] = c1;
        k[(x1, x2)] = 1.0;
        // L1 x2' - x1 + R2 x2 + x3 = 0
        m[(x2, x2)] = l1;
        k[(x2, x1)] = -1.0;
        k[(x2, x2)] = r2;
        k[(x2, x3)] = 1.0;
        // C2 x3' - x2 + Q_u = 0, Q_u = pi [(R0^2 u0 + 2 R0 u0 r0 + R1^2 u1 + 2 R1 u1 r1)/2 + (dx/8) d/dt (3 A0 + A1)]
        m[(x3, x3)] = c2;
        k[(x3, x2)] = -1.0;
        for i in 0..2 {
            let (ri, ui) = (y[i][R], y[i][U]);
            k[(x3, ix(i, U))] += PI * 0.5 * ri * ri;
            k[(x3, ix(i, R))] += PI * ri * ui;
            let wgt = if i == 0 { 3.0 } else { 1.0 };
            m[(x3, ix(i, R))] += PI * dx / 8.0 * wgt * 2.0 * ri;
        }
        // L2 x4' - p_n + R3 x4 = 0
        m[(x4, x4)] = l2;
        k[(x4, ix(n, P))] = -1.0;
        k[(x4, x4)] = r3;
        // the segment's inputs: inlet row p_0 + head(u_0) - p_u, outlet row R_n^2 u_n - q_d/pi
        k[(ix(0, 1), x3)] = -1.0;
        k[(ix(n, 0), x4)] = -1.0 / PI;
    }
    Ok(Pencil { n, m, k, time_scale: sc.time, y, dx, residual: res })
}

/// One eigenvalue with its frequency and growth rate in SI.
#[derive(Clone, Copy, Debug)]
pub struct Eig {
    /// solver units
    pub lambda: Complex<f64>,
    pub freq_hz: f64,
    pub growth_per_s: f64,
}

/// The differential columns: those where M has a nonzero entry.
pub fn differential_columns(m: &DMatrix<f64>) -> Vec<usize> {
    (0..m.ncols()).filter(|&c| m.column(c).iter().any(|&v| v != 0.0)).collect()
}

/// All finite eigenvalues of the pencil (K + lambda M) v = 0, by shift and invert with the real shift
/// `sigma` (solver units), sorted by frequency; only Im >= 0 is kept.
pub fn eigenvalues(p: &Pencil, sigma: f64) -> Vec<Eig> {
    let d = differential_columns(&p.m);
    let a = &p.k + &p.m * sigma;
    let lu = a.lu();
    let md = p.m.select_columns(&d);
    let x = lu.solve(&md).expect("K + sigma M singular: change sigma");
    let b = x.select_rows(&d);
    let nu = b.complex_eigenvalues();
    let numax = nu.iter().fold(0.0f64, |m, v| m.max(v.norm()));
    let mut out: Vec<Eig> = nu
        .iter()
        .filter(|v| v.norm() > 1e-13 * numax)
        .map(|v| {
            let lambda = Complex::new(sigma, 0.0) - Complex::new(1.0, 0.0) / v;
            Eig { lambda, freq_hz: lambda.im / (2.0 * PI * p.time_scale), growth_per_s: lambda.re / p.time_scale }
        })
        .filter(|e| e.lambda.im >= -1e-12 * e.lambda.norm().max(1.0))
        .collect();
    out.sort_by(|a, b| a.freq_hz.partial_cmp(&b.freq_hz).unwrap().then(a.growth_per_s.partial_cmp(&b.growth_per_s).unwrap()));
    out
}

/// The eigenvector of the pencil for (a converged approximation of) the eigenvalue `lambda`, by two
/// steps of inverse iteration, normalised to max |z| = 1. Also returns the refined eigenvalue
/// (Rayleigh-type quotient on the differential rows).
pub fn eigenvector(p: &Pencil, lambda: Complex<f64>) -> (DVector<Complex<f64>>, Complex<f64>) {
    let nt = p.k.nrows();
    let shift = lambda * Complex::new(1.0 + 1e-9, 1e-9);
    let kc = p.k.map(|v| Complex::new(v, 0.0));
    let mc = p.m.map(|v| Complex::new(v, 0.0));
    let a = &kc + &mc * shift;
    let lu = a.lu();
    let mut v = DVector::from_element(nt, Complex::new(1.0, 0.0));
    for _ in 0..3 {
        let rhs = &mc * &v;
        v = lu.solve(&rhs).expect("singular shifted pencil");
        let piv = v.iter().cloned().max_by(|a, b| a.norm().partial_cmp(&b.norm()).unwrap()).unwrap();
        v /= piv;
    }
    // lambda from (K + lambda M) v = 0 in the least-squares sense: lambda = -(Mv)^H (Kv) / |Mv|^2
    let kv = &kc * &v;
    let mv = &mc * &v;
    let lam = -mv.dotc(&kv) / mv.dotc(&mv);
    (v, lam)
}

/// Summary of the eigenvalues with positive real part above `tol_per_s` (1/s).
pub fn unstable(e: &[Eig], tol_per_s: f64) -> Vec<Eig> {
    e.iter().filter(|e| e.growth_per_s > tol_per_s).cloned().collect()
}
