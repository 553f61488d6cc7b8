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

/// The lumped side as the segment sees it, linearised (SI): the upstream branch C1 (x1), L1 and R2
/// (x2), C2 (x3 = p_u) with the aortic valve closed, and the downstream branch L2, R3 (x4 = Q_d) to
/// the venous pressure x5, held fixed:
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

/// The end rows 2 (normal equilibrium) at nodes 0 and n, and with them the end cells' T2 in the inner
/// rows 1 and n-1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum EndRows {
    /// Laplace's law R p = T2(1/S'_end, R) (the curvature term dropped: R'' = 0 at the end); inner rows
    /// with the mid-point T2 of every cell: the scheme before issue 14
    Laplace,
    /// the normal equation with a mirror node, R_{-1} = R_1 (R_{n+1} = R_{n-1}): the membrane's natural
    /// condition R' = 0, F = -2 T1_m (R_nb - R_e)/dx^2 + T2_e/R_e - p_e, with the end cell's T2 at the
    /// node radius in the end row and in the inner rows 1 and n-1 (trapezoid rule for the end cells'
    /// circumferential energy): the fix, as assembled
    #[default]
    Natural,
    /// the mirror-node row with the mid-point T2 of the end cell, mid-point T2 in rows 1 and n-1
    /// (symmetric too, but the checkerboard R has no stiffness where T1 = 0)
    NaturalMid,
    /// the mirror-node row with the end cell's T2 at the node, mid-point T2 in rows 1 and n-1 (not
    /// symmetric; diagnostic)
    NaturalNode,
}

/// The closures of the scheme analysed. The pencil always rewrites these rows itself (so it does not
/// depend on which closure `discrete::assemble` implements); the inner rows, the inlet row 1
/// (total pressure), the outlet row 0 (pi R_n^2 u_n = Q_d) and the S rows are assembled.
/// `Variant::legacy()` is the scheme before issue 14, `Variant::sbp()` (= default) the summation-by-parts
/// closures of the fix. The other fields are diagnostic variants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variant {
    pub end_rows: EndRows,
    /// hold S at its steady value (no axial wall motion): tangential rows replaced by S_i' = 0
    pub hold_s: bool,
    /// the outlet mass row with the lumped half-cell mass D_t A_n (true) or D_t (3 A_n + A_{n-1})/4
    pub lumped_outlet_mass: bool,
    /// the inlet momentum row with D_t u_0, collocated at x = 0 (true), or the box D_t (u_0 + u_1)/2
    /// (both with the flux difference (u_1^2 - u_0^2)/(2 dx) + (p_1 - p_0)/dx)
    pub nodal_inlet_momentum: bool,
    /// (lumped ends only) Q_u = pi [G_{1/2} + (dx/2) D_t A_0] (true), the inlet half cell with lumped
    /// mass, or pi [G_{1/2} + (dx/2) D_t (3 A_0 + A_1)/4]
    pub lumped_inlet_flux: bool,
    /// the outlet with the flow imposed weakly, as the flux of the half cell: row 0 the nodal momentum
    /// D_t u_n + (u_n^2 - u_{n-1}^2)/(2 dx) + (p_n - p_{n-1})/dx = 0, row 1 the lumped half-cell mass
    /// (dx/2) D_t A_n + Q_d/pi - (G_{n-1} + G_n)/2 = 0 (replaces `lumped_outlet_mass`)
    pub weak_outlet: bool,
    /// (with `weak_outlet`) the penalty gamma of the simultaneous-approximation term in the outlet
    /// momentum row, D_t u_n + (B_n - B_{n-1})/dx + 2 gamma (G_n - Q_d/pi)/dx = 0, in units of the
    /// reference characteristic impedance c/R^2 of the grid (`Grid::zc`); 0: none (a stationary
    /// odd-even flux mode then has eigenvalue 0)
    pub sat_gamma: f64,
    /// (lumped ends only) the pressure the L2 branch sees: 0 the static p_n, 1 the total pressure
    /// B_n = p_n + u_n^2/2 (rho = 1), 2 the total pressure of the outlet half cell,
    /// (B_{n-1} + B_n)/2 - (dx/2) D_t u_n, 3 the static pressure of the outlet half cell, that minus
    /// u_n^2/2, i.e. p_n - (dx/2) [D_t u_n + (u_n^2 - u_{n-1}^2)/(2 dx) + (p_n - p_{n-1})/dx], 4 that
    /// without the acceleration, p_n - (dx/2) [(u_n^2 - u_{n-1}^2)/(2 dx) + (p_n - p_{n-1})/dx],
    /// 5 p_n + u_n^2/2 - q^2/2 with q = Q_d/(pi R_n^2) (the static pressure of the imposed outflow; with
    /// `weak_outlet`)
    pub outlet_pressure: u8,
    /// the inner momentum rows with the conservative flux (u^2/2)_x, (u_{i+1}^2 - u_{i-1}^2)/(4 dx)
    pub conservative_momentum: bool,
    /// the stiffness attached to the material point, c(X) with X = S L/L* (a hyperelastic wall), instead
    /// of the Eulerian c(x) of (7.1); K by central differences
    pub lagrangian_stiffness: bool,
}

impl Variant {
    /// The scheme before issue 14: Laplace end rows (mid-point T2 in every inner row), box inlet
    /// momentum, linear-profile half cells, static p_d = p_n.
    pub fn legacy() -> Self {
        Variant {
            end_rows: EndRows::Laplace,
            hold_s: false,
            lumped_outlet_mass: false,
            nodal_inlet_momentum: false,
            lumped_inlet_flux: false,
            weak_outlet: false,
            sat_gamma: 0.0,
            outlet_pressure: 0,
            conservative_momentum: false,
            lagrangian_stiffness: false,
        }
    }
    /// The summation-by-parts closures (the fix of issue 14), as `discrete::assemble` implements
    /// them: mirror-node end rows with the end cells' T2 at the nodes, nodal inlet momentum, lumped
    /// half cells at both ends, the outlet flow imposed weakly with the penalty `OUTLET_SAT` Z_c
    /// (docs/stability.md section 7), p_d = p_n. `weak_outlet: false` gives the strong outlet of the
    /// first fix (pi R_n^2 u_n = Q_d).
    pub fn sbp() -> Self {
        Variant {
            end_rows: EndRows::Natural,
            lumped_outlet_mass: true,
            nodal_inlet_momentum: true,
            lumped_inlet_flux: true,
            weak_outlet: true,
            sat_gamma: discrete::OUTLET_SAT,
            outlet_pressure: 0,
            ..Variant::legacy()
        }
    }
}

impl Default for Variant {
    fn default() -> Self {
        Variant::sbp()
    }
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
    /// max-norm of the residual at the steady state used (after refinement; round-off)
    pub residual: f64,
    /// max-norm of the residual at the state given (before the refinement)
    pub residual_given: f64,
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
    let (p_u, q_d) = (a.p_u_applied / sc.pressure, a.q_d_applied / sc.flow);
    // the steady state of `equilibrate` is exact for a uniform wall; otherwise (stent, mu > 0) its
    // integrated (Bernoulli) momentum rows differ from the dynamic rows by O(dx^2), and a variant
    // changes the rows: Newton on the (variant's) rows with zero time derivatives (Jacobian K) makes
    // it a steady state of the scheme analysed
    let s_given: Vec<f64> = y.iter().map(|v| v[S]).collect();
    let mut res0 = f64::NAN;
    let mut res;
    let (mut ms, mut ks);
    let mut it = 0usize;
    loop {
        let rhs;
        (ms, ks, rhs) = segment_rows(a, g, &y, p_u, q_d, &s_given, variant)?;
        res = rhs.amax();
        if it == 0 {
            res0 = res;
        }
        if res <= 1e-12 || it >= 8 {
            break;
        }
        let d = ks.clone().lu().solve(&rhs).ok_or("steady Jacobian singular")?;
        for i in 0..=n {
            for c in 0..4 {
                y[i][c] += d[ix(i, c)];
            }
        }
        it += 1;
    }
    let nseg = 4 * (n + 1);
    let extra = if matches!(closure, Closure::Lumped(_)) { 4 } else { 0 };
    let nt = nseg + extra;
    let mut m = DMatrix::zeros(nt, nt);
    let mut k = DMatrix::zeros(nt, nt);
    m.view_mut((0, 0), (nseg, nseg)).copy_from(&ms);
    k.view_mut((0, 0), (nseg, nseg)).copy_from(&ks);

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
            let wgt = if variant.lumped_inlet_flux {
                if i == 0 { 4.0 } else { 0.0 }
            } else if i == 0 {
                3.0
            } else {
                1.0
            };
            m[(x3, ix(i, R))] += PI * dx / 8.0 * wgt * 2.0 * ri;
        }
        // L2 x4' - p_n + R3 x4 = 0 (R3 first: outlet_pressure 5 adds to the diagonal)
        m[(x4, x4)] = l2;
        k[(x4, x4)] = r3;
        match variant.outlet_pressure {
            0 => k[(x4, ix(n, P))] = -1.0,
            5 => {
                // p_n + u_n^2/2 - q^2/2, q = Q_d/(pi R_n^2): the static pressure with the dynamic head of
                // the imposed outflow (for a weak outlet)
                let (un, rn) = (y[n][U], y[n][R]);
                k[(x4, ix(n, P))] = -1.0;
                k[(x4, ix(n, U))] = -un;
                k[(x4, x4)] += un / (PI * rn * rn);
                k[(x4, ix(n, R))] = -2.0 * un * un / rn;
            }
            1 => {
                k[(x4, ix(n, P))] = -1.0;
                k[(x4, ix(n, U))] = -y[n][U];
            }
            _ => {
                for i in [n - 1, n] {
                    k[(x4, ix(i, P))] = -0.5;
                    k[(x4, ix(i, U))] = -0.5 * y[i][U];
                }
                m[(x4, ix(n, U))] = 0.5 * dx;
                if variant.outlet_pressure == 4 {
                    m[(x4, ix(n, U))] = 0.0;
                    k[(x4, ix(n, U))] += y[n][U];
                }
                if variant.outlet_pressure == 3 {
                    // minus the dynamic head u_n^2/2 of the outflow: the static pressure
                    k[(x4, ix(n, U))] += y[n][U];
                }
            }
        }
        // the segment's inputs: inlet row p_0 + head(u_0) - p_u, outlet row R_n^2 u_n - q_d/pi
        k[(ix(0, 1), x3)] = -1.0;
        if variant.weak_outlet {
            k[(ix(n, 1), x4)] = 2.0 / (PI * dx);
            k[(ix(n, 0), x4)] = -2.0 * variant.sat_gamma * g.zc / (PI * dx);
        } else {
            k[(ix(n, 0), x4)] = -1.0 / PI;
        }
    }
    Ok(Pencil { n, m, k, time_scale: sc.time, y, dx, residual: res, residual_given: res0 })
}

/// M, K and rhs of the segment's rows ([`segment_rows`]).
type Rows = (DMatrix<f64>, DMatrix<f64>, DVector<f64>);

/// M, K and rhs = -F of the rows as `discrete::assemble` gives them at the state y (solver units), with
/// the history of a steady state (hist = -a0 y, a0 = 1): J(h) = M/h + K, so M = J(1/2) - J(1) and
/// K = 2 J(1) - J(1/2).
fn assembled(g: &discrete::Grid, y: &[Vector4<f64>], p_u: f64, q_d: f64) -> Result<Rows, String> {
    let n = g.n;
    let mut sys = BlockTridiag::new(n + 1);
    let mut mids = Vec::new();
    let hist_u: Vec<f64> = y.iter().map(|v| -v[U]).collect();
    let hist_a: Vec<f64> = y.iter().map(|v| -v[R] * v[R]).collect();
    let mut jac = |h: f64| -> Result<(DMatrix<f64>, DVector<f64>), String> {
        let mode = Mode::Dynamic { h, a0: 1.0, hist_u: &hist_u, hist_a: &hist_a, p_u, q_d, q_u: None, wk: None };
        discrete::assemble(g, mode, y, &mut sys, &mut mids, true)?;
        let rhs = DVector::from_iterator(4 * (n + 1), sys.rhs.iter().flat_map(|v| v.iter().cloned()));
        Ok((dense(&sys, n), rhs))
    };
    let (j1, rhs) = jac(1.0)?;
    let (j2, _) = jac(0.5)?;
    Ok((&j2 - &j1, &j1 * 2.0 - &j2, rhs))
}

/// The segment's rows of the variant at the state y (solver units, any state, not only a steady one):
/// M = dF/dy' and K = dF/dy of the dynamic residual F, and rhs = -F with zero time derivatives (the
/// history of a steady state, hist = -a0 y), for the inputs p_u, q_d (solver units); `s_given` is the
/// S that `hold_s` holds.
fn segment_rows(
    a: &Artery,
    g: &discrete::Grid,
    y: &[Vector4<f64>],
    p_u: f64,
    q_d: f64,
    s_given: &[f64],
    variant: Variant,
) -> Result<Rows, String> {
    let n = g.n;
    let sc = a.scales;
    let a0 = 1.0;
    let (mut ms, mut ks, mut rhs) = assembled(g, y, p_u, q_d)?;
    if variant.lagrangian_stiffness {
        // c at the material point: c_j = c(X_j), X_j = (S_j + S_{j+1})/2 L/L*; residual and K by
        // central differences of the steady residual (the time-derivative entries M are unchanged)
        let pr = &a.params;
        let (delta, xs, sg) = (pr.stent_delta(), pr.x_star / sc.length, pr.sigma / sc.length);
        let stretch = pr.length / pr.l_star;
        let mut gl = g.clone();
        let mut sys = BlockTridiag::new(n + 1);
        let mut mids2 = Vec::new();
        let mut fres = |y: &[Vector4<f64>]| -> Result<DVector<f64>, String> {
            for j in 0..n {
                gl.c_mid[j] = super::physics::stent_profile(0.5 * (y[j][S] + y[j + 1][S]) * stretch, delta, xs, sg);
            }
            let hist_u: Vec<f64> = y.iter().map(|v| -a0 * v[U]).collect();
            let hist_a: Vec<f64> = y.iter().map(|v| -a0 * v[R] * v[R]).collect();
            let mode = Mode::Dynamic { h: 1.0, a0, hist_u: &hist_u, hist_a: &hist_a, p_u, q_d, q_u: None, wk: None };
            discrete::assemble(&gl, mode, y, &mut sys, &mut mids2, false)?;
            Ok(DVector::from_iterator(4 * (n + 1), sys.rhs.iter().flat_map(|v| v.iter().cloned())))
        };
        rhs = fres(y)?;
        let mut yp = y.to_vec();
        for i in 0..=n {
            for c in 0..4 {
                let hfd = 1e-6 * y[i][c].abs().max(1e-2);
                yp[i][c] = y[i][c] + hfd;
                let fp = fres(&yp)?;
                yp[i][c] = y[i][c] - hfd;
                let fm = fres(&yp)?;
                yp[i][c] = y[i][c];
                // K = dF/dy = -d rhs/dy
                let col = -(fp - fm) / (2.0 * hfd);
                ks.set_column(ix(i, c), &col);
            }
        }
    }
    apply_variant(g, y, s_given, q_d, variant, &mut ms, &mut ks, &mut rhs)?;
    Ok((ms, ks, rhs))
}

/// T2 of the end cell j at the radius of its node a (`at_b` false) or b, with lambda1 of the cell, and
/// its gradient over (R_j, S_j, R_{j+1}, S_{j+1}) (elastic part; steady state).
fn node_t2(y: &[Vector4<f64>], j: usize, at_b: bool, dx: f64, g: &discrete::Grid) -> (f64, [f64; 4]) {
    let (ya, yb) = (&y[j], &y[j + 1]);
    let rx = (yb[R] - ya[R]) / dx;
    let sx = (yb[S] - ya[S]) / dx;
    let q = (1.0 + rx * rx).sqrt();
    let l1 = q / sx;
    let rn = if at_b { yb[R] } else { ya[R] };
    let t = super::physics::tensions(l1, rn, g.c_mid[j], &g.mat);
    let dl1 = [-rx / (q * sx * dx), l1 / (sx * dx), rx / (q * sx * dx), -l1 / (sx * dx)];
    let dl2 = if at_b { [0.0, 0.0, 1.0, 0.0] } else { [1.0, 0.0, 0.0, 0.0] };
    let mut gr = [0.0; 4];
    for k in 0..4 {
        gr[k] = t.t2_l1 * dl1[k] + t.t2_l2 * dl2[k];
    }
    (t.t2, gr)
}

/// Turn the assembled inner rows 1 and n-1 (end cell's T2 at the node, see `discrete::end_cell_at_node`)
/// back into the mid-point T2 of the scheme before issue 14: subtract the linearisation of
/// dF2 = (T2_node - T2_mid)/(2 R_i sqrt(w)), dF3 = -R'_i (T2_node - T2_mid)/2 (and the viscous parts).
fn revert_end_cells(g: &discrete::Grid, y: &[Vector4<f64>], m: &mut DMatrix<f64>, k: &mut DMatrix<f64>, rhs: &mut DVector<f64>) {
    let n = g.n;
    let dx = g.dx;
    for (i, j, at_b) in [(1usize, 0usize, true), (n - 1, n - 1, false)] {
        let md = discrete::midpoint(&y[j], &y[j + 1], dx, g.c_mid[j], &g.mat, true).expect("mid-point");
        let (tn, gn) = node_t2(y, j, at_b, dx, g);
        let d = tn - md.t2;
        let gd: Vec<f64> = (0..4).map(|q| gn[q] - md.g2[q]).collect();
        let cols = [ix(j, R), ix(j, S), ix(j + 1, R), ix(j + 1, S)];
        let ri = y[i][R];
        let rx = (y[i + 1][R] - y[i - 1][R]) / (2.0 * dx);
        let w = 1.0 + rx * rx;
        let sw = w.sqrt();
        let (r2, r3) = (ix(i, 2), ix(i, 3));
        // dF2 = d/(2 R_i sqrt(w)), dF3 = -rx d/2
        for q in 0..4 {
            k[(r2, cols[q])] -= 0.5 * gd[q] / (ri * sw);
            k[(r3, cols[q])] -= -0.5 * rx * gd[q];
        }
        k[(r2, ix(i, R))] -= -0.5 * d / (ri * ri * sw);
        let drx = 1.0 / (2.0 * dx);
        for (nb, sgn) in [(i + 1, 1.0), (i - 1, -1.0)] {
            k[(r2, ix(nb, R))] -= -0.5 * d / ri * rx / (w * sw) * sgn * drx;
            k[(r3, ix(nb, R))] -= -0.5 * d * sgn * drx;
        }
        rhs[r2] += 0.5 * d / (ri * sw);
        rhs[r3] += -0.5 * rx * d;
        // viscous: eta (r_t,node - (r_t,a + r_t,b)/2)
        let (na, nb) = (j, j + 1);
        let node = if at_b { nb } else { na };
        for (c, wgt) in [(node, 1.0), (na, -0.5), (nb, -0.5)] {
            m[(r2, ix(c, R))] -= 0.5 * wgt * g.eta_w / (ri * sw);
            m[(r3, ix(c, R))] -= -0.5 * rx * wgt * g.eta_w;
        }
    }
}

/// Replace the rows of a variant in the segment's M, K and residual rhs = -F (steady state y).
#[allow(clippy::too_many_arguments)]
fn apply_variant(
    g: &discrete::Grid,
    y: &[Vector4<f64>],
    s_given: &[f64],
    q_d: f64,
    variant: Variant,
    m: &mut DMatrix<f64>,
    k: &mut DMatrix<f64>,
    rhs: &mut DVector<f64>,
) -> Result<(), String> {
    let n = g.n;
    let dx = g.dx;
    let nt = m.ncols();
    let clear = |row: usize, m: &mut DMatrix<f64>, k: &mut DMatrix<f64>| {
        for c in 0..nt {
            k[(row, c)] = 0.0;
            m[(row, c)] = 0.0;
        }
    };
    if g.mu != 0.0 {
        return Err("the end closures of the analysis are written for mu = 0".into());
    }
    if variant.end_rows == EndRows::Laplace {
        // row 2 at the ends: R p - T2(lambda1 = 1/S'_end, lambda2 = R) = 0, c at the end (no viscous term)
        for (e, sa, sb, ce) in [(0usize, 0usize, 1usize, g.c_end[0]), (n, n - 1, n, g.c_end[1])] {
            let row = ix(e, 2);
            clear(row, m, k);
            let (p, r) = (y[e][P], y[e][R]);
            let sx = (y[sb][S] - y[sa][S]) / dx;
            let t = super::physics::tensions(1.0 / sx, r, ce, &g.mat);
            let d = 1.0 / (sx * sx * dx);
            k[(row, ix(e, P))] = r;
            k[(row, ix(e, R))] = p - t.t2_l2;
            k[(row, ix(sa, S))] += -t.t2_l1 * d;
            k[(row, ix(sb, S))] += t.t2_l1 * d;
            rhs[row] = -(r * p - t.t2);
        }
    }
    if variant.end_rows != EndRows::Natural {
        // the inner rows 1 and n-1 with the mid-point T2 of the end cell (as before issue 14)
        revert_end_cells(g, y, m, k, rhs);
    }
    if variant.end_rows != EndRows::Laplace {
        // row 2 at the ends: the inner normal row with a mirror node (R_{-1} = R_1, T_{-1/2} = T_{1/2}):
        //   F = -2 T1_m (R_nb - R_e)/dx^2 + T2/R_e - p_e, T1_m of the end cell, T2 of the end cell at
        //   the mid-point (NaturalMid) or at the node (Natural, NaturalNode)
        for (e, nb, j) in [(0usize, 1usize, 0usize), (n, n - 1, n - 1)] {
            let md = discrete::midpoint(&y[j], &y[j + 1], dx, g.c_mid[j], &g.mat, true)?;
            let (t2, g2, visc) = if variant.end_rows == EndRows::NaturalMid {
                (md.t2, md.g2, [(j, 0.5), (j + 1, 0.5)])
            } else {
                let (t2, g2) = node_t2(y, j, e == j + 1, dx, g);
                (t2, g2, [(e, 1.0), (nb, 0.0)])
            };
            let re = y[e][R];
            let row = ix(e, 2);
            clear(row, m, k);
            let cc = 2.0 / (dx * dx);
            let curv = y[nb][R] - y[e][R];
            k[(row, ix(nb, R))] -= cc * md.t1;
            k[(row, ix(e, R))] += cc * md.t1;
            // gradients over (R_j, S_j, R_{j+1}, S_{j+1})
            let cols = [ix(j, R), ix(j, S), ix(j + 1, R), ix(j + 1, S)];
            for q in 0..4 {
                k[(row, cols[q])] += -cc * curv * md.g1[q] + g2[q] / re;
            }
            k[(row, ix(e, R))] -= t2 / (re * re);
            k[(row, ix(e, P))] = -1.0;
            // Kelvin-Voigt: T2 += eta_w R_t (at the node, or the mid-point average), linearised R_t = r_t
            for (i, wgt) in visc {
                m[(row, ix(i, R))] += wgt * g.eta_w / re;
            }
            rhs[row] = -(-cc * md.t1 * curv + t2 / re - y[e][P]);
        }
    }
    if variant.hold_s {
        for i in 1..n {
            let row = ix(i, 3);
            clear(row, m, k);
            k[(row, ix(i, S))] = 1.0;
            rhs[row] = -(y[i][S] - s_given[i]);
        }
    }
    {
        // outlet mass row (n,1), divided by dx/2: D_t Abar + (G_n - G_{n-1})/(dx/2), Abar = A_n (lumped)
        // or (3 A_n + A_{n-1})/4 (linear profile); the flux part and the steady residual are assembled
        let row = ix(n, 1);
        let (rn, rm) = (y[n][R], y[n - 1][R]);
        if variant.lumped_outlet_mass {
            m[(row, ix(n - 1, R))] = 0.0;
            m[(row, ix(n, R))] = 2.0 * rn;
        } else {
            m[(row, ix(n - 1, R))] = 0.5 * rm;
            m[(row, ix(n, R))] = 1.5 * rn;
        }
    }
    {
        // inlet momentum row (0,0): D_t u_0 (nodal) or D_t (u_0 + u_1)/2 (box), plus
        // (u_1^2 - u_0^2)/(2 dx) + (p_1 - p_0)/dx
        let row = ix(0, 0);
        clear(row, m, k);
        let (u0, u1) = (y[0][U], y[1][U]);
        if variant.nodal_inlet_momentum {
            m[(row, ix(0, U))] = 1.0;
        } else {
            m[(row, ix(0, U))] = 0.5;
            m[(row, ix(1, U))] = 0.5;
        }
        k[(row, ix(0, U))] = -u0 / dx;
        k[(row, ix(1, U))] = u1 / dx;
        k[(row, ix(0, P))] = -1.0 / dx;
        k[(row, ix(1, P))] = 1.0 / dx;
        rhs[row] = -((u1 * u1 - u0 * u0) / (2.0 * dx) + (y[1][P] - y[0][P]) / dx);
    }
    if variant.conservative_momentum {
        // inner rows: (u_{i+1}^2 - u_{i-1}^2)/(4 dx) instead of u_i (u_{i+1} - u_{i-1})/(2 dx)
        for i in 1..n {
            let row = ix(i, 0);
            let (um, up) = (y[i - 1][U], y[i + 1][U]);
            k[(row, ix(i, U))] = 0.0;
            k[(row, ix(i - 1, U))] = -um / (2.0 * dx);
            k[(row, ix(i + 1, U))] = up / (2.0 * dx);
            rhs[row] = -((up * up - um * um) / (4.0 * dx) + (y[i + 1][P] - y[i - 1][P]) / (2.0 * dx));
        }
    }
    if variant.weak_outlet {
        let (r0, r1) = (ix(n, 0), ix(n, 1));
        clear(r0, m, k);
        clear(r1, m, k);
        let (un, um) = (y[n][U], y[n - 1][U]);
        m[(r0, ix(n, U))] = 1.0;
        k[(r0, ix(n, U))] = un / dx;
        k[(r0, ix(n - 1, U))] = -um / dx;
        k[(r0, ix(n, P))] = 1.0 / dx;
        k[(r0, ix(n - 1, P))] = -1.0 / dx;
        rhs[r0] = -((un * un - um * um) / (2.0 * dx) + (y[n][P] - y[n - 1][P]) / dx);
        // divided by dx/2: D_t A_n + (2 Q_d/pi - G_{n-1} - G_n)/dx
        m[(r1, ix(n, R))] = 2.0 * y[n][R];
        let mut gsum = 0.0;
        for i in [n - 1, n] {
            let (ri, ui) = (y[i][R], y[i][U]);
            k[(r1, ix(i, U))] = -ri * ri / dx;
            k[(r1, ix(i, R))] = -2.0 * ri * ui / dx;
            gsum += ri * ri * ui;
        }
        rhs[r1] = -((2.0 * q_d / PI - gsum) / dx);
        // the penalty 2 gamma (G_n - Q_d/pi)/dx in the momentum row
        let gam = variant.sat_gamma * g.zc;
        let rn = y[n][R];
        k[(r0, ix(n, U))] += 2.0 * gam * rn * rn / dx;
        k[(r0, ix(n, R))] += 4.0 * gam * rn * un / dx;
        rhs[r0] -= 2.0 * gam * (rn * rn * un - q_d / PI) / dx;
    } else {
        // the strong outlet: pi R_n^2 u_n = Q_d and the half-cell mass row (its mass as set above)
        let (r0, r1) = (ix(n, 0), ix(n, 1));
        let (mn, mm) = (m[(r1, ix(n, R))], m[(r1, ix(n - 1, R))]);
        clear(r0, m, k);
        clear(r1, m, k);
        m[(r1, ix(n, R))] = mn;
        m[(r1, ix(n - 1, R))] = mm;
        let (rn, un, rm, um) = (y[n][R], y[n][U], y[n - 1][R], y[n - 1][U]);
        k[(r0, ix(n, U))] = rn * rn;
        k[(r0, ix(n, R))] = 2.0 * rn * un;
        rhs[r0] = -(rn * rn * un - q_d / PI);
        k[(r1, ix(n, U))] = rn * rn / dx;
        k[(r1, ix(n, R))] = 2.0 * rn * un / dx;
        k[(r1, ix(n - 1, U))] = -rm * rm / dx;
        k[(r1, ix(n - 1, R))] = -2.0 * rm * um / dx;
        rhs[r1] = -((rn * rn * un - rm * rm * um) / dx);
    }
    Ok(())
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

/// The linearised wall law of the segment alone: the rows 2 and 3 of every node (normal and tangential
/// equilibrium, end rows) solved for (p, S) given R: p = G r + H r' (H from the Kelvin-Voigt term,
/// zero for an elastic wall). Requires a pencil without the lumped ends.
#[derive(Clone, Debug)]
pub struct WallOperator {
    pub g: DMatrix<f64>,
    pub h: DMatrix<f64>,
}

pub fn wall_operator(p: &Pencil) -> WallOperator {
    let n = p.n;
    let rows: Vec<usize> = (0..=n).flat_map(|i| [ix(i, 2), ix(i, 3)]).collect();
    let zc: Vec<usize> = (0..=n).map(|i| ix(i, P)).chain((0..=n).map(|i| ix(i, S))).collect();
    let rc: Vec<usize> = (0..=n).map(|i| ix(i, R)).collect();
    let kz = p.k.select_rows(&rows).select_columns(&zc);
    let kr = p.k.select_rows(&rows).select_columns(&rc);
    let mr = p.m.select_rows(&rows).select_columns(&rc);
    let lu = kz.lu();
    let g = -lu.solve(&kr).expect("wall rows singular");
    let h = -lu.solve(&mr).expect("wall rows singular");
    WallOperator { g: g.rows(0, n + 1).into_owned(), h: h.rows(0, n + 1).into_owned() }
}

/// Trapezoid weights (1/2, 1, ..., 1, 1/2): the diagonal norm of the summation-by-parts pairing.
pub fn trapezoid_weights(n: usize) -> DVector<f64> {
    DVector::from_fn(n + 1, |i, _| if i == 0 || i == n { 0.5 } else { 1.0 })
}

/// Symmetry of diag(w) A: (|anti|_F/|sym|_F, largest |anti| entry (row, col, value), smallest and
/// largest eigenvalue of the symmetric part).
pub fn symmetry(a: &DMatrix<f64>, w: &DVector<f64>) -> (f64, (usize, usize, f64), f64, f64) {
    let wa = DMatrix::from_diagonal(w) * a;
    let sym = (&wa + wa.transpose()) * 0.5;
    let anti = (&wa - wa.transpose()) * 0.5;
    let mut big = (0, 0, 0.0f64);
    for r in 0..anti.nrows() {
        for c in 0..anti.ncols() {
            if anti[(r, c)].abs() > big.2.abs() {
                big = (r, c, anti[(r, c)]);
            }
        }
    }
    let ev = sym.clone().symmetric_eigenvalues();
    let (lo, hi) = ev.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
    (anti.norm() / sym.norm().max(1e-300), big, lo, hi)
}

/// Energy budget of one mode (lambda, z) of a held-end pencil (z from [`eigenvector`]), in the
/// summation-by-parts norm H = dx diag(1/2, 1, ..., 1, 1/2) with the energy density of the
/// linearised model about the uniform mean flow U (rho = 1, A = R^2 as in the mass rows):
///
/// e = A0 u^2/2 + U u a + p a/2,  a = 2 R0 r, m = A0 u + U a, B = p + U u,
///
/// whose rate is e_t = u_t m + a_t B + (p_t a - p a_t)/2. The production at node i is
/// P_i = H_i e_t,i + F_{i+1/2} - F_{i-1/2} with the face fluxes F_{i+1/2} = (m_i B_{i+1} + B_i m_{i+1})/2
/// (they telescope exactly the centred inner rows) and the physical end fluxes F_{-1/2} = m_0 B_0,
/// F_{n+1/2} = m_n B_n (zero for held ends). Split into the wall part H_i (p_t a - p a_t)_i/2 (zero for a
/// wall operator symmetric in H) and the rest (the fluid rows that are not summation by parts).
/// Everything phase-averaged and divided by 2 E, so that sum_i P_i/(2E) = Re lambda (1/s).
#[derive(Clone, Debug)]
pub struct Budget {
    pub growth_per_s: f64,
    /// sum of the production over all nodes / 2E (1/s): equals growth_per_s when the ends are neutral
    pub total_per_s: f64,
    pub wall: Vec<f64>,
    pub fluid: Vec<f64>,
    /// end fluxes (1/s): into the segment at x = 0, out at x = L
    pub flux_in: f64,
    pub flux_out: f64,
    /// the wall production from the antisymmetric part of H G (p = G r, elastic wall, held ends),
    /// split by the entries (i, j) it comes from: touching nodes 0-1, touching n-1..n, neither (1/s).
    /// Its sum equals the sum of `wall`.
    pub wall_split: [f64; 3],
}

pub fn energy_budget(p: &Pencil, lambda: Complex<f64>, z: &DVector<Complex<f64>>) -> Budget {
    let n = p.n;
    let dx = p.dx;
    let ts = p.time_scale;
    let avg = |x: Complex<f64>, y: Complex<f64>| 0.5 * (x.conj() * y).re;
    let get = |i: usize, c: usize| z[ix(i, c)];
    let mut e = 0.0;
    let (mut mm, mut bb) = (Vec::new(), Vec::new());
    let mut wall = vec![0.0; n + 1];
    let mut et = vec![0.0; n + 1];
    for i in 0..=n {
        let (r0, u0) = (p.y[i][R], p.y[i][U]);
        let a0 = r0 * r0;
        let (u, pr, a) = (get(i, U), get(i, P), get(i, R) * 2.0 * r0);
        let m = u * a0 + a * u0;
        let b = pr + u * u0;
        let w = if i == 0 || i == n { 0.5 * dx } else { dx };
        let ei = 0.5 * a0 * avg(u, u) + u0 * avg(u, a) + 0.5 * avg(pr, a);
        e += w * ei;
        et[i] = w * 2.0 * lambda.re * ei;
        wall[i] = w * 0.5 * (avg(lambda * pr, a) - avg(pr, lambda * a));
        mm.push(m);
        bb.push(b);
    }
    let face = |i: usize| 0.5 * (avg(mm[i], bb[i + 1]) + avg(bb[i], mm[i + 1]));
    let flux_in = avg(mm[0], bb[0]);
    let flux_out = avg(mm[n], bb[n]);
    let mut fluid = vec![0.0; n + 1];
    let mut total = 0.0;
    for i in 0..=n {
        let fl = if i == 0 { flux_in } else { face(i - 1) };
        let fr = if i == n { flux_out } else { face(i) };
        let pi = et[i] + fr - fl;
        total += pi;
        fluid[i] = pi - wall[i];
    }
    let s = 1.0 / (2.0 * e * ts);
    // sum_i wall_i = lambda_im R0 sum_ij anti(HG)_ij Im(conj(r_j) r_i), H = dx diag(1/2, 1, .., 1/2)
    let mut wall_split = [0.0; 3];
    if p.k.nrows() == 4 * (n + 1) {
        let g = wall_operator(p).g;
        let hg = DMatrix::from_diagonal(&(trapezoid_weights(n) * dx)) * g;
        let r0 = p.y[0][R];
        for i in 0..=n {
            for j in 0..=n {
                let anti = 0.5 * (hg[(i, j)] - hg[(j, i)]);
                let v = lambda.im * r0 * anti * (get(j, R).conj() * get(i, R)).im;
                let inl = i <= 1 || j <= 1;
                let out = i + 1 >= n || j + 1 >= n;
                match (inl, out) {
                    (true, true) => {
                        wall_split[0] += 0.5 * v;
                        wall_split[1] += 0.5 * v;
                    }
                    (true, false) => wall_split[0] += v,
                    (false, true) => wall_split[1] += v,
                    _ => wall_split[2] += v,
                }
            }
        }
    }
    Budget {
        wall_split: wall_split.map(|v| v * s),
        growth_per_s: lambda.re / ts,
        total_per_s: total * s,
        wall: wall.iter().map(|v| v * s).collect(),
        fluid: fluid.iter().map(|v| v * s).collect(),
        flux_in: flux_in * s,
        flux_out: flux_out * s,
    }
}

/// The largest difference between the segment's M, K as assembled by `discrete::assemble` and after
/// the closure rows of `variant` are rewritten by the analysis (at the artery's current state, no
/// refinement): round-off when `variant` describes the closures `assemble` implements.
pub fn closure_mismatch(a: &Artery, variant: Variant) -> Result<f64, String> {
    let w = a.build_work();
    let g = &w.grid;
    let n = g.n;
    let sc = a.scales;
    let mut y = vec![Vector4::zeros(); n + 1];
    a.to_solver(&a.u, &a.p, &a.r, &a.s, &mut y);
    let (p_u, q_d) = (a.p_u_applied / sc.pressure, a.q_d_applied / sc.flow);
    let (m0, k0, rhs) = assembled(g, &y, p_u, q_d)?;
    let (mut m1, mut k1, mut rhs1) = (m0.clone(), k0.clone(), rhs.clone());
    let s_given: Vec<f64> = y.iter().map(|v| v[S]).collect();
    apply_variant(g, &y, &s_given, q_d, variant, &mut m1, &mut k1, &mut rhs1)?;
    Ok((&m1 - &m0).amax().max((&k1 - &k0).amax()).max((&rhs1 - &rhs).amax()))
}

#[cfg(test)]
#[path = "stability_tests.rs"]
mod tests;
