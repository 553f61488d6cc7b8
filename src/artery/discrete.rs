//! The discrete equations of the segment: residual F(y) and its analytic Jacobian, assembled as a
//! block-tridiagonal system (4 unknowns a node, 3-node stencil). Solver units (see
//! [`super::physics::Scales`]). The equations are written out in docs/artery-numerics.md.
//!
//! Unknowns at node i: y_i = (u_i, p_i, R_i, S_i) (components 0..3).
//! Rows at an inner node i: 0 momentum (2.1)-(2.2), 1 mass (conservative control-volume form of
//! (2.4)), 2 normal equilibrium (2.7b), 3 tangential equilibrium (2.7a).
//! Ends (summation-by-parts closures of the centred inner rows, docs/stability.md): node 0: 0 momentum
//! at the node with one-sided differences, 1 p_0 + max(u_0, 0)^2 rho/2 = p_u (total pressure of an
//! inflow), 2 normal equilibrium with a mirror node (R' = 0; Laplace (5.4) for a uniform state),
//! 3 S_0 = 0; node n (the flow imposed weakly, docs/stability.md section 7): 0 momentum at the node
//! with one-sided differences and the penalty 2 gamma (R_n^2 u_n - Q_d/pi)/dx, 1 half-cell mass
//! balance (lumped) with the outflux Q_d, 2 as at node 0, 3 S_n = L*.
//! In the steady mode (static equilibrium, used by `equilibrate`) the mass and momentum rows are
//! replaced by the exact steady relations pi R_i^2 u_i = Q_d (row 0) and the integrated momentum
//! balance (Bernoulli with trapezoidal Poiseuille friction) between nodes i-1 and i (row 1).

use super::numerics::BlockTridiag;
use super::physics::{Material, stretches, tensions, tensions_only};
use nalgebra::{Matrix4, Vector4};
use std::f64::consts::PI;

pub const U: usize = 0;
pub const P: usize = 1;
pub const R: usize = 2;
pub const S: usize = 3;

/// Fixed data of the discretisation (solver units).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Grid {
    pub n: usize,
    pub dx: f64,
    /// c(x)/c0 at the mid-points xi_j = (j + 1/2) dx, j = 0..n-1
    pub c_mid: Vec<f64>,
    /// c(x)/c0 at x = 0 and x = L
    pub c_end: [f64; 2],
    /// nondimensional viscosity mu / (rho U0 R*)
    pub mu: f64,
    /// L* in units of R*
    pub l_star: f64,
    pub mat: Material,
    /// Kelvin-Voigt wall viscosity eta_w (solver time units; the viscous tension eta_w c0 dlambda2/dt
    /// is added to T2 at the mid-points). 0: elastic wall.
    pub eta_w: f64,
    /// reference characteristic impedance c/R^2 (solver units, c the long-wave speed and R the radius
    /// of the uniform Laplace state at [`ZC_REFERENCE_PRESSURE`]), the scale of the outlet penalty
    pub zc: f64,
    /// The wall law: the Zhou-Fung membrane (rows 2, 3 the normal and tangential equilibrium) or the
    /// standard tube law (rows 2, 3 the algebraic p(R) and S = X).
    pub wall: Wall,
    /// Friction coefficient 2 (zeta + 2) of the momentum row's -2 (zeta + 2) mu u/(rho R^2)
    /// (8: Poiseuille, zeta = 2, the membrane's).
    pub fric: f64,
    /// Momentum-flux coefficient alpha (1: flat profile, the membrane's).
    pub alpha: f64,
}

/// The wall law of the discrete equations.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Wall {
    /// The paper's Zhou-Fung membrane (radial and axial wall motion).
    #[default]
    Membrane,
    /// The tube law P = Pd + beta/Ad (sqrt(A) - sqrt(Ad)) of the standard 1D model, which for A = pi R^2
    /// is linear in R: p = pd + k (R - rd) (solver units; k = (4/3) E h/rd^2 in SI). No axial motion
    /// (S = X).
    Tube { k: f64, rd: f64, pd: f64 },
}

/// The pressure (Pa) of the uniform state whose characteristic impedance scales the outlet penalty.
pub const ZC_REFERENCE_PRESSURE: f64 = 95.0 * crate::units::MMHG;

/// The outlet penalty gamma in units of [`Grid::zc`]: the outlet momentum row carries
/// 2 gamma (G_n - Q_d/pi)/dx (docs/stability.md section 7). With p_d = p_n (no feedthrough of Q_d)
/// the linearised coupled system is dissipative for a partner whose series resistance is at least
/// gamma/4 = 4 Z_c (R3 of Circulation0D is about 14 Z_c); the spurious odd-even branch is damped
/// at ~300 1/s (n = 200). Smaller gamma makes the explicit loop with a resistive partner fail sooner
/// (gamma <= 2 Z_c fails the absorbing pulse tests; gamma = 4 Z_c the Windkessel partner at n = 100,
/// dt = 2.5e-5 s, which the strong outlet and 16 Z_c pass); gamma -> infinity is the strong outlet.
pub const OUTLET_SAT: f64 = 16.0;

/// Which equations are assembled.
#[derive(Clone, Copy, Debug)]
pub enum Mode<'a> {
    /// One implicit BDF step of size h: time derivatives (a0 y + hist)/h, where hist = a1 y^n + a2 y^{n-1}
    /// is given for u (`hist_u`) and A = R^2 (`hist_a`).
    /// `q_u`: Some(Q) prescribes the inlet flow (weakly, as the outlet's, and the inlet half-cell mass
    /// balance with the influx Q; `p_u` is then unused), None the inlet pressure p_u. `wk`: Some((p0, r))
    /// makes the outflow the affine Q_d = (p_n - p0)/r of the implicit step of a Windkessel
    /// (`q_d` unused), None the given q_d.
    Dynamic { h: f64, a0: f64, hist_u: &'a [f64], hist_a: &'a [f64], p_u: f64, q_d: f64, q_u: Option<f64>, wk: Option<(f64, f64)> },
    /// Static equilibrium for inlet pressure p_u and through-flow q_d.
    Steady { p_u: f64, q_d: f64 },
}

/// Tensions at a mid-point and their gradients with respect to (R_a, S_a, R_b, S_b), the R and S of the
/// left (a = j) and right (b = j + 1) nodes.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Mid {
    pub t1: f64,
    pub t2: f64,
    pub g1: [f64; 4],
    pub g2: [f64; 4],
}

/// Mid-point stretches (2.6) from averaged neighbours and tensions (2.9), (2.10) with gradients.
pub fn midpoint(ya: &Vector4<f64>, yb: &Vector4<f64>, dx: f64, c: f64, mat: &Material, grad: bool) -> Result<Mid, String> {
    let rm = 0.5 * (ya[R] + yb[R]);
    let idx = 1.0 / dx;
    let rx = (yb[R] - ya[R]) * idx;
    let sx = (yb[S] - ya[S]) * idx;
    if !(rm > 0.0) {
        return Err(format!("wall collapse: mid-point radius {rm:e} R* <= 0"));
    }
    if !(sx > 0.0) {
        return Err(format!("axial fold: S' = {sx:e} <= 0 (lambda1 not positive)"));
    }
    let (l1, l2) = stretches(rm, rx, sx);
    let t = tensions(l1, l2, c, mat);
    if !(t.t1.is_finite() && t.t2.is_finite() && t.t1_l1.is_finite() && t.t2_l2.is_finite()) {
        return Err(format!("tension overflow at lambda1 = {l1:e}, lambda2 = {l2:e}"));
    }
    if !grad {
        return Ok(Mid { t1: t.t1, t2: t.t2, g1: [0.0; 4], g2: [0.0; 4] });
    }
    let q = (1.0 + rx * rx).sqrt();
    let dl1_drb = rx / (q * sx * dx);
    let dl1_dsb = -l1 / (sx * dx);
    // d lambda / d (Ra, Sa, Rb, Sb)
    let dl1 = [-dl1_drb, -dl1_dsb, dl1_drb, dl1_dsb];
    let dl2 = [0.5, 0.0, 0.5, 0.0];
    let mut g1 = [0.0; 4];
    let mut g2 = [0.0; 4];
    for k in 0..4 {
        g1[k] = t.t1_l1 * dl1[k] + t.t1_l2 * dl2[k];
        g2[k] = t.t2_l1 * dl1[k] + t.t2_l2 * dl2[k];
    }
    Ok(Mid { t1: t.t1, t2: t.t2, g1, g2 })
}

/// The end cell's tensions with the circumferential stretch of one of its nodes, lambda2 = R_node/R*
/// (the trapezoid rule for the end cell's circumferential energy, where the inner cells use the
/// mid-point rule): T1 and its gradient of the mid-point `m`, T2(lambda1 of the cell, R_node) with its
/// gradient over (R_a, S_a, R_b, S_b), plus the Kelvin-Voigt part eta_w R_t,node (`rate` = (R_t,
/// dR_t/dR) at the node). The mid-point rule alone leaves the checkerboard R_i = (-1)^i without
/// circumferential stiffness, pinned only by the curvature term (none at T1 = 0, the unstressed state).
#[allow(clippy::too_many_arguments)]
fn end_cell_at_node(
    m: &Mid,
    ya: &Vector4<f64>,
    yb: &Vector4<f64>,
    dx: f64,
    c: f64,
    mat: &Material,
    at_b: bool,
    eta: f64,
    rate: (f64, f64),
    grad: bool,
) -> Mid {
    let rx = (yb[R] - ya[R]) / dx;
    let sx = (yb[S] - ya[S]) / dx;
    // lambda1 of the cell (2.6), lambda2 = R_node/R* of the node (not the cell's mid-point radius)
    let (l1, l2) = stretches(if at_b { yb[R] } else { ya[R] }, rx, sx);
    let t = tensions(l1, l2, c, mat);
    let mut out = Mid { t1: m.t1, t2: t.t2 + eta * rate.0, g1: m.g1, g2: [0.0; 4] };
    if grad {
        let q = (1.0 + rx * rx).sqrt();
        let dl1_drb = rx / (q * sx * dx);
        let dl1_dsb = -l1 / (sx * dx);
        let dl1 = [-dl1_drb, -dl1_dsb, dl1_drb, dl1_dsb];
        let dl2 = if at_b { [0.0, 0.0, 1.0, 0.0] } else { [1.0, 0.0, 0.0, 0.0] };
        for k in 0..4 {
            out.g2[k] = t.t2_l1 * dl1[k] + t.t2_l2 * dl2[k];
        }
        out.g2[if at_b { 2 } else { 0 }] += eta * rate.1;
    }
    out
}

/// The wall's radial rate at a node, R_t = D_t A/(2R) from the BDF derivative D_t A = (a0 R^2 + hist)/h
/// of A = R^2, and its derivative dR_t/dR (the Kelvin-Voigt term of [`mid_tensions`] and [`end_cells`]).
#[inline]
fn radius_rate(r: f64, h: f64, a0: f64, hist_a: f64) -> (f64, f64) {
    ((a0 * r * r + hist_a) / (2.0 * h * r), a0 / (2.0 * h) - hist_a / (2.0 * h * r * r))
}

/// The end cells with T2 at their nodes ([`end_cell_at_node`]): [cell 0 at node 0, cell 0 at node 1,
/// cell n-1 at node n-1, cell n-1 at node n], used by the end rows and the inner rows 1 and n-1.
fn end_cells(g: &Grid, mode: Mode, y: &[Vector4<f64>], mids: &[Mid], jac: bool) -> [Mid; 4] {
    let (n, dx, eta) = (g.n, g.dx, g.eta_w);
    let node_rate = |i: usize| -> (f64, f64) {
        match mode {
            Mode::Dynamic { h, a0, hist_a, .. } if eta > 0.0 => radius_rate(y[i][R], h, a0, hist_a[i]),
            _ => (0.0, 0.0),
        }
    };
    [
        end_cell_at_node(&mids[0], &y[0], &y[1], dx, g.c_mid[0], &g.mat, false, eta, node_rate(0), jac),
        end_cell_at_node(&mids[0], &y[0], &y[1], dx, g.c_mid[0], &g.mat, true, eta, node_rate(1), jac),
        end_cell_at_node(&mids[n - 1], &y[n - 1], &y[n], dx, g.c_mid[n - 1], &g.mat, false, eta, node_rate(n - 1), jac),
        end_cell_at_node(&mids[n - 1], &y[n - 1], &y[n], dx, g.c_mid[n - 1], &g.mat, true, eta, node_rate(n), jac),
    ]
}

/// The normal equilibrium (2.7b) at a free end with a mirror node (R_{-1} = R_1 at x = 0,
/// R_{n+1} = R_{n-1} at x = L, the end cell's tensions on both sides): the membrane's natural end
/// condition R' = 0, F = -2 T1_m (R_nb - R_e)/dx^2 + T2_e/R_e - p_e with T1_m of the end cell and
/// T2_e of the end cell at the node radius (viscous part included, [`end_cell_at_node`]). For a
/// uniform state it is Laplace's law (5.4) R p = T2. It replaces the Laplace row R p = T2(1/S', R)
/// (which drops the curvature term, i.e. imposes R'' = 0 and leaves R' free, so that the axial tension
/// works on the end, power T1 R R' R_t, and the linearised wall is not symmetric: docs/stability.md).
/// Returns F, dF/d(p_e, R_e, R_nb) and dF/d(R_a, S_a, R_b, S_b) of the end cell.
fn mirror_end(p: f64, re: f64, rnb: f64, m: &Mid, dx: f64) -> Result<(f64, [f64; 3], [f64; 4]), String> {
    if !(re > 0.0) {
        return Err(format!("wall collapse at an end: R = {re:e} R* <= 0"));
    }
    let cc = 2.0 / (dx * dx);
    let curv = rnb - re;
    let f = -cc * m.t1 * curv + m.t2 / re - p;
    let g: [f64; 4] = std::array::from_fn(|k| -cc * curv * m.g1[k] + m.g2[k] / re);
    Ok((f, [-1.0, cc * m.t1 - m.t2 / (re * re), -cc * m.t1], g))
}

/// Dynamic head of the inlet condition (solver units, rho = 1): h(u) = max(u, 0)^2/2 and h'(u).
/// The inlet row is p_0 + h(u_0) = p_u: for an inflow the partner's pressure p_u is the total pressure
/// p + rho u^2/2 at the entrance (Bernoulli from a compartment at rest), for an outflow the static
/// pressure (the jet's kinetic energy is lost in the compartment, Borda-Carnot). With a mean inflow
/// u0 > 0 the static condition p_0 = p_u feeds the acoustic energy flux rho u0 u'^2 into the segment
/// (amplitude growth u0/L against a reflecting outlet); the total-pressure condition makes that flux
/// zero, and for an outflow it is -rho |u0| u'^2 (dissipative). See docs/artery-numerics.md section 11.
#[inline]
pub fn inlet_head(u: f64) -> (f64, f64) {
    if u > 0.0 { (0.5 * u * u, u) } else { (0.0, 0.0) }
}

/// Assemble rhs = -F(y) and, if `jac`, the Jacobian dF/dy into `sys`. `mids` is scratch (n entries).
/// The rows come in the blocks of docs/artery-numerics.md section 2: the mid-point tensions
/// ([`mid_tensions`], and the end cells' [`end_cells`]), the inner nodes ([`inner_rows`]), the inlet
/// ([`inlet_rows`]) and the outlet ([`outlet_rows`]).
/// The rows are assembled in the order of the nodes (inlet, inner nodes, outlet), as
/// [`assemble_residual_forward`] needs them.
pub fn assemble(g: &Grid, mode: Mode, y: &[Vector4<f64>], sys: &mut BlockTridiag, mids: &mut Vec<Mid>, jac: bool) -> Result<(), String> {
    debug_assert_eq!(y.len(), g.n + 1);
    if let Wall::Tube { k, rd, pd } = g.wall {
        if jac {
            sys.clear();
        }
        inlet_rows(g, mode, y, None, sys, jac)?;
        for i in 1..g.n {
            tube_inner_rows(g, mode, y, i, (k, rd, pd), sys, jac)?;
        }
        return outlet_rows(g, mode, y, None, sys, jac);
    }
    mid_tensions(g, mode, y, mids, jac)?;
    let ends = end_cells(g, mode, y, mids, jac);
    if jac {
        sys.clear();
    }
    inlet_rows(g, mode, y, Some(&ends), sys, jac)?;
    for i in 1..g.n {
        inner_rows(g, mode, y, mids, &ends, i, sys, jac)?;
    }
    outlet_rows(g, mode, y, Some(&ends), sys, jac)
}

/// [`assemble`] of the residual alone (rhs = -F(y); the blocks of `sys` are not touched), fused with
/// the forward sweep of the block solve with the factors that `sys` holds
/// ([`BlockTridiag::forward_row`]): each row is swept as soon as it is assembled. The sweep is a
/// chain of dependent mat-vecs, latency-bound; interleaved with the assembly of the next rows
/// (independent, throughput-bound work) it costs little more than the assembly alone. Afterwards
/// [`BlockTridiag::back_substitute`] on `sys.rhs` gives -J^{-1} F(y), bit for bit what
/// `assemble(.., false)` and [`BlockTridiag::solve_factored`] give. The kept-Jacobian iteration of
/// the Newton solver uses it.
pub fn assemble_residual_forward(
    g: &Grid,
    mode: Mode,
    y: &[Vector4<f64>],
    sys: &mut BlockTridiag,
    mids: &mut Vec<Mid>,
) -> Result<(), String> {
    debug_assert_eq!(y.len(), g.n + 1);
    if let Wall::Tube { k, rd, pd } = g.wall {
        inlet_rows(g, mode, y, None, sys, false)?;
        sys.forward_row(0);
        for i in 1..g.n {
            tube_inner_rows(g, mode, y, i, (k, rd, pd), sys, false)?;
            sys.forward_row(i);
        }
        outlet_rows(g, mode, y, None, sys, false)?;
        sys.forward_row(g.n);
        return Ok(());
    }
    mid_tensions(g, mode, y, mids, false)?;
    let ends = end_cells(g, mode, y, mids, false);
    inlet_rows(g, mode, y, Some(&ends), sys, false)?;
    sys.forward_row(0);
    for i in 1..g.n {
        inner_rows(g, mode, y, mids, &ends, i, sys, false)?;
        sys.forward_row(i);
    }
    outlet_rows(g, mode, y, Some(&ends), sys, false)?;
    sys.forward_row(g.n);
    Ok(())
}

/// Tensions T1, T2 (with their gradients if `jac`) at the n mid-points, into `mids`, with the
/// Kelvin-Voigt circumferential wall viscosity: T2 += eta_w dlambda2/dt at the mid-points, with
/// dlambda2/dt = (R_t,a + R_t,b)/2 and R_t = D_t A/(2R) from the BDF derivative of A = R^2 (dynamic
/// mode only; the static equilibrium has no rates). docs/artery-numerics.md section 11.
pub fn mid_tensions(g: &Grid, mode: Mode, y: &[Vector4<f64>], mids: &mut Vec<Mid>, jac: bool) -> Result<(), String> {
    let n = g.n;
    mids.clear();
    if jac {
        for j in 0..n {
            mids.push(midpoint(&y[j], &y[j + 1], g.dx, g.c_mid[j], &g.mat, true)?);
        }
    } else {
        mid_tensions_only(g, y, mids)?;
    }
    let eta = g.eta_w;
    if eta > 0.0
        && let Mode::Dynamic { h, a0, hist_a, .. } = mode
    {
        let rt = |i: usize| radius_rate(y[i][R], h, a0, hist_a[i]);
        for (j, m) in mids.iter_mut().enumerate() {
            let (va, da) = rt(j);
            let (vb, db) = rt(j + 1);
            m.t2 += eta * 0.5 * (va + vb);
            if jac {
                m.g2[0] += eta * 0.5 * da;
                m.g2[2] += eta * 0.5 * db;
            }
        }
    }
    Ok(())
}

/// The residual-only part of [`mid_tensions`] (no gradients): [`midpoint`] with `grad = false`,
/// written out so that the tension derivatives of [`tensions`] are not computed (a simplified Newton
/// iteration assembles the residual alone almost always: the Jacobian is kept). Same operations as
/// [`midpoint`], so the same T1, T2 bit for bit. It checks the finiteness of T1 and T2, the values it
/// uses (the derivatives are checked where they are computed, with the Jacobian). Any failed check
/// is handed to [`midpoint`], which makes the error message.
fn mid_tensions_only(g: &Grid, y: &[Vector4<f64>], mids: &mut Vec<Mid>) -> Result<(), String> {
    let idx = 1.0 / g.dx;
    for (j, (w, &c)) in y.windows(2).zip(&g.c_mid).enumerate() {
        let (ya, yb) = (&w[0], &w[1]);
        let rm = 0.5 * (ya[R] + yb[R]);
        let rx = (yb[R] - ya[R]) * idx;
        let sx = (yb[S] - ya[S]) * idx;
        let ok_geometry = rm > 0.0 && sx > 0.0;
        let (t1, t2) = if ok_geometry {
            let (l1, l2) = stretches(rm, rx, sx);
            tensions_only(l1, l2, c, &g.mat)
        } else {
            (f64::NAN, f64::NAN)
        };
        if !(t1.is_finite() && t2.is_finite()) {
            // midpoint() fails the same checks and says which
            return Err(midpoint(ya, yb, g.dx, c, &g.mat, false).err().unwrap_or_else(|| format!("tension overflow at mid-point {j}")));
        }
        mids.push(Mid { t1, t2, g1: [0.0; 4], g2: [0.0; 4] });
    }
    Ok(())
}

/// The steady momentum row between nodes a = i-1 and b = i (static equilibrium): the integrated
/// momentum balance, Bernoulli with trapezoidal Poiseuille friction,
///   p_b + u_b^2/2 - p_a - u_a^2/2 + 4 mu dx (u_b/R_b^2 + u_a/R_a^2) = 0,
/// and its gradients with respect to (u, p, R) of node a and of node b.
fn steady_momentum(fric: f64, mu: f64, dx: f64, ya: &Vector4<f64>, yb: &Vector4<f64>) -> (f64, [f64; 3], [f64; 3]) {
    // fric = 2 (zeta + 2): c = fric/2 (4 for Poiseuille), exact in floating point
    let (c, c2) = (0.5 * fric, fric);
    let (ub, rb) = (yb[U], yb[R]);
    let f = yb[P] + 0.5 * ub * ub - ya[P] - 0.5 * ya[U] * ya[U] + c * mu * dx * (ub / (rb * rb) + ya[U] / (ya[R] * ya[R]));
    let da = [-ya[U] + c * mu * dx / (ya[R] * ya[R]), -1.0, -c2 * mu * dx * ya[U] / (ya[R] * ya[R] * ya[R])];
    let db = [ub + c * mu * dx / (rb * rb), 1.0, -c2 * mu * dx * ub / (rb * rb * rb)];
    (f, da, db)
}

/// Writes the gradient (u, p, R) of a steady momentum row into row 1 of a block.
fn put_steady_momentum(blk: &mut Matrix4<f64>, d: [f64; 3]) {
    blk[(1, U)] = d[0];
    blk[(1, P)] = d[1];
    blk[(1, R)] = d[2];
}

/// The four rows of inner node i (momentum, mass, normal and tangential equilibrium) into `sys`. Rows
/// 1 and n-1 take the end cell's T2 at their own node ([`end_cells`]).
// inline(always): in the loops of `assemble_residual_forward` the row's work and the forward
// sweep then overlap (the compiler left it a call a row)
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn inner_rows(
    g: &Grid,
    mode: Mode,
    y: &[Vector4<f64>],
    mids: &[Mid],
    ends: &[Mid; 4],
    i: usize,
    sys: &mut BlockTridiag,
    jac: bool,
) -> Result<(), String> {
    let mu = g.mu;
    let dx = g.dx;
    let idx = 1.0 / dx;
    let i2dx = 0.5 / dx;
    let idx2 = idx * idx;
    let (ym, yi, yp) = (&y[i - 1], &y[i], &y[i + 1]);
    let ml = if i == 1 { &ends[1] } else { &mids[i - 1] };
    let mr = if i == g.n - 1 { &ends[2] } else { &mids[i] };
    let ri = yi[R];
    if !(ri > 0.0) {
        return Err(format!("wall collapse: R = {ri:e} R* <= 0 at node {i}"));
    }
    let ui = yi[U];
    let mut f = Vector4::zeros();

    let t1b = 0.5 * (ml.t1 + mr.t1);
    let t2b = 0.5 * (ml.t2 + mr.t2);
    let dt1 = (mr.t1 - ml.t1) * idx;
    let rx = (yp[R] - ym[R]) * i2dx;
    let rxx = (yp[R] - 2.0 * ri + ym[R]) * idx2;
    let w = 1.0 + rx * rx;
    let sw = w.sqrt();
    let w15 = w * sw;
    let inv_sw = 1.0 / sw;
    let inv_ri = 1.0 / ri;

    // tangential equilibrium (2.7a) with tau = 4 mu u / R (2.3):
    //   R'(T1 - T2) + R T1' - tau R sqrt(1 + R'^2) = 0
    f[3] = rx * (t1b - t2b) + ri * dt1 - 4.0 * mu * ui * sw;
    // normal equilibrium (2.7b): -R'' T1/(1 + R'^2)^{3/2} + T2/(R (1 + R'^2)^{1/2}) - p = 0
    f[2] = -rxx * t1b * inv_sw * inv_sw * inv_sw + t2b * inv_ri * inv_sw - yi[P];

    let mut steady_grad = None;
    match mode {
        Mode::Dynamic { h, a0, hist_u, hist_a, .. } => {
            let ih = 1.0 / h;
            // momentum (2.1), (2.2): u_t + u u_x + p_x/rho + 8 mu u/(rho R^2) = 0
            f[0] = (a0 * ui + hist_u[i]) * ih + (ui * (yp[U] - ym[U]) + (yp[P] - ym[P])) * i2dx + 8.0 * mu * ui * inv_ri * inv_ri;
            // mass on the control volume [x_{i-1/2}, x_{i+1/2}], divided by its length dx:
            //   (R^2)_t + (G_{i+1/2} - G_{i-1/2})/dx = 0, G_{i+1/2} = (R_i^2 u_i + R_{i+1}^2 u_{i+1})/2
            f[1] = (a0 * ri * ri + hist_a[i]) * ih + (yp[R] * yp[R] * yp[U] - ym[R] * ym[R] * ym[U]) * i2dx;
        }
        Mode::Steady { q_d, .. } => {
            f[0] = ri * ri * ui - q_d / PI;
            let (fm, da, db) = steady_momentum(g.fric, mu, dx, ym, yi);
            f[1] = fm;
            steady_grad = Some((da, db));
        }
    }
    sys.rhs[i] = -f;
    if !jac {
        return Ok(());
    }

    let mut lo = Matrix4::zeros();
    let mut di = Matrix4::zeros();
    let mut up = Matrix4::zeros();
    // local gradients over (R_{i-1}, S_{i-1}, R_i, S_i, R_{i+1}, S_{i+1})
    let mut g_t1b = [0.0; 6];
    let mut g_t2b = [0.0; 6];
    let mut g_dt1 = [0.0; 6];
    for k in 0..4 {
        g_t1b[k] += 0.5 * ml.g1[k];
        g_t2b[k] += 0.5 * ml.g2[k];
        g_dt1[k] -= ml.g1[k] / dx;
        g_t1b[k + 2] += 0.5 * mr.g1[k];
        g_t2b[k + 2] += 0.5 * mr.g2[k];
        g_dt1[k + 2] += mr.g1[k] / dx;
    }
    let g_rx = [-1.0 / (2.0 * dx), 0.0, 0.0, 0.0, 1.0 / (2.0 * dx), 0.0];
    let g_rxx = [1.0 / (dx * dx), 0.0, -2.0 / (dx * dx), 0.0, 1.0 / (dx * dx), 0.0];
    let g_ri = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    // tangential and normal rows: R/S gradients scattered to the three blocks
    let mut g_ft = [0.0; 6];
    let mut g_fn = [0.0; 6];
    for k in 0..6 {
        let g_w = 2.0 * rx * g_rx[k];
        g_ft[k] = g_rx[k] * (t1b - t2b) + rx * (g_t1b[k] - g_t2b[k]) + g_ri[k] * dt1 + ri * g_dt1[k] - 4.0 * mu * ui * g_w / (2.0 * sw);
        g_fn[k] = -(g_rxx[k] * t1b + rxx * g_t1b[k]) / w15 + 1.5 * rxx * t1b * g_w / (w15 * w) + g_t2b[k] / (ri * sw)
            - t2b * g_ri[k] / (ri * ri * sw)
            - 0.5 * t2b * g_w / (ri * w15);
    }
    for (blk, off) in [(&mut lo, 0usize), (&mut di, 2), (&mut up, 4)] {
        blk[(3, R)] = g_ft[off];
        blk[(3, S)] = g_ft[off + 1];
        blk[(2, R)] = g_fn[off];
        blk[(2, S)] = g_fn[off + 1];
    }
    di[(3, U)] = -4.0 * mu * sw;
    di[(2, P)] = -1.0;
    match mode {
        Mode::Dynamic { h, a0, .. } => {
            lo[(0, U)] = -ui / (2.0 * dx);
            up[(0, U)] = ui / (2.0 * dx);
            di[(0, U)] = a0 / h + (yp[U] - ym[U]) / (2.0 * dx) + 8.0 * mu / (ri * ri);
            di[(0, R)] = -16.0 * mu * ui / (ri * ri * ri);
            lo[(0, P)] = -1.0 / (2.0 * dx);
            up[(0, P)] = 1.0 / (2.0 * dx);
            di[(1, R)] = 2.0 * a0 * ri / h;
            up[(1, U)] = yp[R] * yp[R] / (2.0 * dx);
            up[(1, R)] = yp[R] * yp[U] / dx;
            lo[(1, U)] = -ym[R] * ym[R] / (2.0 * dx);
            lo[(1, R)] = -ym[R] * ym[U] / dx;
        }
        Mode::Steady { .. } => {
            di[(0, U)] = ri * ri;
            di[(0, R)] = 2.0 * ri * ui;
        }
    }
    if let Some((da, db)) = steady_grad {
        put_steady_momentum(&mut lo, da);
        put_steady_momentum(&mut di, db);
    }
    sys.lower[i] = lo;
    sys.diag[i] = di;
    sys.upper[i] = up;
    Ok(())
}

/// The wall rows 2 and 3 at an end node `e` (`nb` its neighbour, `x_e` its undeformed position in
/// solver units): the membrane's normal equilibrium with a mirror node ([`mirror_end`], `end` the
/// end cell) and S_e = x_e; or the tube law p_e = pd + k (R_e - rd) and S_e = x_e. Writes F into
/// `f` and, if `jac`, the derivatives into the diagonal block `di` and the neighbour's block `nbk`;
/// `a_is_e`: the end node is the end cell's node a (the inlet).
#[allow(clippy::too_many_arguments)]
fn end_wall_rows(
    g: &Grid,
    ye: &Vector4<f64>,
    ynb: &Vector4<f64>,
    end: Option<&Mid>,
    x_e: f64,
    a_is_e: bool,
    f: &mut Vector4<f64>,
    blocks: Option<(&mut Matrix4<f64>, &mut Matrix4<f64>)>,
) -> Result<(), String> {
    f[3] = ye[S] - x_e;
    match (end, g.wall) {
        (Some(m), _) => {
            let (lap, dlap, dmid) = mirror_end(ye[P], ye[R], ynb[R], m, g.dx)?;
            f[2] = lap;
            if let Some((di, nbk)) = blocks {
                // the end cell's gradient over (R_a, S_a, R_b, S_b): the end node is a at the inlet
                let (e, o) = if a_is_e { (0, 2) } else { (2, 0) };
                di[(2, P)] = dlap[0];
                di[(2, R)] = dlap[1] + dmid[e];
                di[(2, S)] = dmid[e + 1];
                nbk[(2, R)] = dlap[2] + dmid[o];
                nbk[(2, S)] = dmid[o + 1];
                di[(3, S)] = 1.0;
            }
        }
        (None, Wall::Tube { k, rd, pd }) => {
            if !(ye[R] > 0.0) {
                return Err(format!("wall collapse at an end: R = {:e} R* <= 0", ye[R]));
            }
            f[2] = ye[P] - pd - k * (ye[R] - rd);
            if let Some((di, _)) = blocks {
                di[(2, P)] = 1.0;
                di[(2, R)] = -k;
                di[(3, S)] = 1.0;
            }
        }
        (None, Wall::Membrane) => return Err("internal error: the membrane's end rows need the end cells' tensions".into()),
    }
    Ok(())
}

/// The four rows of the inlet, node 0: momentum at the node (dynamic) or the through-flow (steady);
/// row 1 the total-pressure condition, or, with a prescribed inflow (`q_u`), the flow imposed weakly
/// as at the outlet (penalty 2 gamma (R_0^2 u_0 - Q_u/pi)/dx in the momentum row) and the lumped
/// half-cell mass balance (dx/2) D_t A_0 = Q_u/pi - G_{1/2}; rows 2, 3 the wall ([`end_wall_rows`]).
/// `ends`: the end cells' tensions (membrane), None for the tube law.
fn inlet_rows(g: &Grid, mode: Mode, y: &[Vector4<f64>], ends: Option<&[Mid; 4]>, sys: &mut BlockTridiag, jac: bool) -> Result<(), String> {
    let dx = g.dx;
    let (y0, y1) = (&y[0], &y[1]);
    let mut f = Vector4::zeros();
    end_wall_rows(g, y0, y1, ends.map(|e| &e[0]), 0.0, true, &mut f, None)?;
    let p_u = match mode {
        Mode::Dynamic { p_u, .. } | Mode::Steady { p_u, .. } => p_u,
    };
    // total pressure of an inflow (Bernoulli from the partner's compartment, rho = 1 here):
    //   p_0 + max(u_0, 0)^2/2 = p_u; static pressure p_0 = p_u for an outflow (Borda-Carnot)
    let (head, dhead) = inlet_head(y0[U]);
    f[1] = y0[P] + head - p_u;
    let gam = OUTLET_SAT * g.zc;
    let (r0, u0, r1, u1) = (y0[R], y0[U], y1[R], y1[U]);
    let (g0, g1) = (r0 * r0 * u0, r1 * r1 * u1);
    let b = g.alpha - 1.0;
    let mut q_in = None;
    match mode {
        Mode::Dynamic { h, a0, hist_u, hist_a, q_u, .. } => {
            // momentum (2.1), (2.2) at node 0 with the one-sided flux difference (the summation-by-
            // parts closure of the centred inner rows, docs/stability.md):
            //   u_0,t + alpha (u_1^2 - u_0^2)/(2 dx) + (p_1 - p_0)/(rho dx) + fric mu u_0/(rho R_0^2) = 0
            // (+ (alpha - 1) u_0 (G_1 - G_0)/(dx R_0^2) for alpha != 1)
            f[0] = (a0 * u0 + hist_u[0]) / h
                + g.alpha * (u1 * u1 - u0 * u0) / (2.0 * dx)
                + (y1[P] - y0[P]) / dx
                + g.fric * g.mu * u0 / (r0 * r0);
            if b != 0.0 {
                f[0] += b * u0 * (g1 - g0) / (dx * r0 * r0);
            }
            if let Some(q) = q_u {
                f[0] += 2.0 * gam * (g0 - q / PI) / dx;
                // half cell [0, dx/2], divided by dx/2: D_t A_0 + (G_0 + G_1 - 2 Q_u/pi)/dx = 0
                f[1] = (a0 * r0 * r0 + hist_a[0]) / h + (g0 + g1 - 2.0 * q / PI) / dx;
                q_in = Some(q);
            }
        }
        Mode::Steady { q_d, .. } => {
            f[0] = r0 * r0 * u0 - q_d / PI;
        }
    }
    sys.rhs[0] = -f;
    if !jac {
        return Ok(());
    }
    {
        let (di, up) = (&mut sys.diag[0], &mut sys.upper[0]);
        end_wall_rows(g, y0, y1, ends.map(|e| &e[0]), 0.0, true, &mut f, Some((di, up)))?;
    }
    let di = &mut sys.diag[0];
    match mode {
        Mode::Dynamic { h, a0, .. } => {
            let mu = g.mu;
            di[(0, U)] = a0 / h - g.alpha * u0 / dx + g.fric * mu / (r0 * r0);
            sys.upper[0][(0, U)] = g.alpha * u1 / dx;
            di[(0, R)] = -(2.0 * g.fric) * mu * u0 / (r0 * r0 * r0);
            di[(0, P)] = -1.0 / dx;
            sys.upper[0][(0, P)] = 1.0 / dx;
            if b != 0.0 {
                let c = b / (dx * r0 * r0);
                di[(0, U)] += c * (g1 - g0) - b * u0 / dx;
                di[(0, R)] += -2.0 * b * u0 * u0 / (dx * r0) - 2.0 * c * u0 * (g1 - g0) / r0;
                sys.upper[0][(0, U)] += c * u0 * r1 * r1;
                sys.upper[0][(0, R)] += c * u0 * 2.0 * r1 * u1;
            }
            if q_in.is_some() {
                di[(0, U)] += 2.0 * gam * r0 * r0 / dx;
                di[(0, R)] += 4.0 * gam * r0 * u0 / dx;
                di[(1, R)] = 2.0 * a0 * r0 / h + 2.0 * r0 * u0 / dx;
                di[(1, U)] = r0 * r0 / dx;
                sys.upper[0][(1, R)] = 2.0 * r1 * u1 / dx;
                sys.upper[0][(1, U)] = r1 * r1 / dx;
            } else {
                di[(1, P)] = 1.0;
                di[(1, U)] = dhead;
            }
        }
        Mode::Steady { .. } => {
            di[(1, P)] = 1.0;
            di[(1, U)] = dhead;
            di[(0, R)] = 2.0 * r0 * u0;
            di[(0, U)] = r0 * r0;
        }
    }
    Ok(())
}

/// The outflow of the outlet and its derivative with respect to p_n: the given Q_d, or the
/// Windkessel's (p_n - p0)/r.
#[inline]
pub fn outflow(mode: &Mode, p_n: f64) -> (f64, f64) {
    match *mode {
        Mode::Dynamic { wk: Some((p0, r)), .. } => ((p_n - p0) / r, 1.0 / r),
        Mode::Dynamic { q_d, .. } | Mode::Steady { q_d, .. } => (q_d, 0.0),
    }
}

/// The four rows of the outlet, node n. Dynamic: the flow imposed weakly (a simultaneous-
/// approximation term, docs/stability.md section 7), row 0 the momentum at the node with one-sided
/// differences and the penalty gamma = OUTLET_SAT zc,
///   u_n,t + alpha (u_n^2 - u_{n-1}^2)/(2 dx) + (p_n - p_{n-1})/(rho dx) + fric mu u_n/(rho R_n^2)
///     + 2 gamma (R_n^2 u_n - Q_d/pi)/dx = 0,
/// row 1 the lumped half-cell mass balance with the outflux Q_d, (dx/2) D_t A_n = G_{n-1/2} - Q_d/pi;
/// Q_d the given flow or the Windkessel's affine (p_n - p0)/r ([`outflow`]).
/// Steady: pi R_n^2 u_n = Q_d and the steady momentum row. Both: rows 2, 3 the wall
/// ([`end_wall_rows`]), S_n = L*.
fn outlet_rows(g: &Grid, mode: Mode, y: &[Vector4<f64>], ends: Option<&[Mid; 4]>, sys: &mut BlockTridiag, jac: bool) -> Result<(), String> {
    let n = g.n;
    let dx = g.dx;
    let (ym, yn) = (&y[n - 1], &y[n]);
    let mut f = Vector4::zeros();
    end_wall_rows(g, yn, ym, ends.map(|e| &e[3]), g.l_star, false, &mut f, None)?;
    let (q_d, dq) = outflow(&mode, yn[P]);
    let gam = OUTLET_SAT * g.zc;
    let (rn, un, rm, um) = (yn[R], yn[U], ym[R], ym[U]);
    let (gn, gm) = (rn * rn * un, rm * rm * um);
    let b = g.alpha - 1.0;
    let mut steady_grad = None;
    match mode {
        Mode::Dynamic { h, a0, hist_u, hist_a, .. } => {
            f[0] = (a0 * un + hist_u[n]) / h
                + g.alpha * (un * un - um * um) / (2.0 * dx)
                + (yn[P] - ym[P]) / dx
                + g.fric * g.mu * un / (rn * rn)
                + 2.0 * gam * (rn * rn * un - q_d / PI) / dx;
            if b != 0.0 {
                f[0] += b * un * (gn - gm) / (dx * rn * rn);
            }
            // half cell [L - dx/2, L], divided by dx/2: D_t A_n + (2 Q_d/pi - G_{n-1} - G_n)/dx = 0
            f[1] = (a0 * rn * rn + hist_a[n]) / h + (2.0 * q_d / PI - rm * rm * um - rn * rn * un) / dx;
        }
        Mode::Steady { .. } => {
            f[0] = rn * rn * un - q_d / PI;
            let (fm, da, db) = steady_momentum(g.fric, g.mu, dx, ym, yn);
            f[1] = fm;
            steady_grad = Some((da, db));
        }
    }
    sys.rhs[n] = -f;
    if !jac {
        return Ok(());
    }
    {
        let (lower, diag) = (&mut sys.lower, &mut sys.diag);
        end_wall_rows(g, yn, ym, ends.map(|e| &e[3]), g.l_star, false, &mut f, Some((&mut diag[n], &mut lower[n])))?;
    }
    let di = &mut sys.diag[n];
    match mode {
        Mode::Dynamic { h, a0, .. } => {
            let mu = g.mu;
            di[(0, U)] = a0 / h + g.alpha * un / dx + g.fric * mu / (rn * rn) + 2.0 * gam * rn * rn / dx;
            di[(0, R)] = -(2.0 * g.fric) * mu * un / (rn * rn * rn) + 4.0 * gam * rn * un / dx;
            di[(0, P)] = 1.0 / dx;
            sys.lower[n][(0, U)] = -g.alpha * um / dx;
            sys.lower[n][(0, P)] = -1.0 / dx;
            di[(1, R)] = 2.0 * a0 * rn / h - 2.0 * rn * un / dx;
            di[(1, U)] = -rn * rn / dx;
            sys.lower[n][(1, R)] = -2.0 * rm * um / dx;
            sys.lower[n][(1, U)] = -rm * rm / dx;
            if b != 0.0 {
                let c = b / (dx * rn * rn);
                di[(0, U)] += c * (gn - gm) + b * un / dx;
                di[(0, R)] += 2.0 * b * un * un / (dx * rn) - 2.0 * c * un * (gn - gm) / rn;
                sys.lower[n][(0, U)] -= c * un * rm * rm;
                sys.lower[n][(0, R)] -= c * un * 2.0 * rm * um;
            }
            if dq != 0.0 {
                di[(0, P)] -= 2.0 * gam * dq / (PI * dx);
                di[(1, P)] += 2.0 * dq / (PI * dx);
            }
        }
        Mode::Steady { .. } => {
            di[(0, U)] = rn * rn;
            di[(0, R)] = 2.0 * rn * un;
        }
    }
    if let Some((da, db)) = steady_grad {
        put_steady_momentum(di, db);
        put_steady_momentum(&mut sys.lower[n], da);
    }
    Ok(())
}

/// The four rows of inner node i for the tube law: momentum (with alpha and the friction
/// coefficient), mass (as the membrane's), the tube law p_i = pd + k (R_i - rd) and S_i = X_i.
/// Steady: the through-flow and the steady momentum row, as the membrane's.
#[inline(always)]
fn tube_inner_rows(
    g: &Grid,
    mode: Mode,
    y: &[Vector4<f64>],
    i: usize,
    wall: (f64, f64, f64),
    sys: &mut BlockTridiag,
    jac: bool,
) -> Result<(), String> {
    let (k, rd, pd) = wall;
    let dx = g.dx;
    let i2dx = 0.5 / dx;
    let (ym, yi, yp) = (&y[i - 1], &y[i], &y[i + 1]);
    let ri = yi[R];
    if !(ri > 0.0) {
        return Err(format!("wall collapse: R = {ri:e} R* <= 0 at node {i}"));
    }
    let ui = yi[U];
    let inv_a = 1.0 / (ri * ri);
    let fm = g.fric * g.mu;
    let b = g.alpha - 1.0;
    let (gp, gm) = (yp[R] * yp[R] * yp[U], ym[R] * ym[R] * ym[U]);
    let mut f = Vector4::zeros();
    f[2] = yi[P] - pd - k * (ri - rd);
    f[3] = yi[S] - i as f64 * dx;
    let mut steady_grad = None;
    match mode {
        Mode::Dynamic { h, a0, hist_u, hist_a, .. } => {
            // Q_t + (alpha Q^2/A)_x + A p_x/rho = -fric mu u with A_t = -Q_x, in the velocity form:
            //   u_t + alpha u u_x + (alpha - 1) u Q_x/A + p_x/rho + fric mu u/(rho R^2) = 0
            f[0] = (a0 * ui + hist_u[i]) / h
                + (g.alpha * ui * (yp[U] - ym[U]) + b * ui * (gp - gm) * inv_a + (yp[P] - ym[P])) * i2dx
                + fm * ui * inv_a;
            f[1] = (a0 * ri * ri + hist_a[i]) / h + (gp - gm) * i2dx;
        }
        Mode::Steady { q_d, .. } => {
            f[0] = ri * ri * ui - q_d / PI;
            let (fs, da, db) = steady_momentum(g.fric, g.mu, dx, ym, yi);
            f[1] = fs;
            steady_grad = Some((da, db));
        }
    }
    sys.rhs[i] = -f;
    if !jac {
        return Ok(());
    }
    let mut lo = Matrix4::zeros();
    let mut di = Matrix4::zeros();
    let mut up = Matrix4::zeros();
    di[(2, P)] = 1.0;
    di[(2, R)] = -k;
    di[(3, S)] = 1.0;
    match mode {
        Mode::Dynamic { h, a0, .. } => {
            lo[(0, U)] = -(g.alpha * ui + b * ui * inv_a * ym[R] * ym[R]) * i2dx;
            up[(0, U)] = (g.alpha * ui + b * ui * inv_a * yp[R] * yp[R]) * i2dx;
            lo[(0, R)] = -b * ui * inv_a * 2.0 * ym[R] * ym[U] * i2dx;
            up[(0, R)] = b * ui * inv_a * 2.0 * yp[R] * yp[U] * i2dx;
            di[(0, U)] = a0 / h + (g.alpha * (yp[U] - ym[U]) + b * (gp - gm) * inv_a) * i2dx + fm * inv_a;
            di[(0, R)] = -2.0 * (b * ui * (gp - gm) * i2dx + fm * ui) * inv_a / ri;
            lo[(0, P)] = -i2dx;
            up[(0, P)] = i2dx;
            di[(1, R)] = 2.0 * a0 * ri / h;
            up[(1, U)] = yp[R] * yp[R] * i2dx;
            up[(1, R)] = 2.0 * yp[R] * yp[U] * i2dx;
            lo[(1, U)] = -ym[R] * ym[R] * i2dx;
            lo[(1, R)] = -2.0 * ym[R] * ym[U] * i2dx;
        }
        Mode::Steady { .. } => {
            di[(0, U)] = ri * ri;
            di[(0, R)] = 2.0 * ri * ui;
        }
    }
    if let Some((da, db)) = steady_grad {
        put_steady_momentum(&mut lo, da);
        put_steady_momentum(&mut di, db);
    }
    sys.lower[i] = lo;
    sys.diag[i] = di;
    sys.upper[i] = up;
    Ok(())
}

/// The inlet flux of the discrete mass balance of a dynamic step, in solver units (without the
/// factor pi): G_in = dV/dt / pi + Q_d/pi, with the BDF derivative of the discrete volume
/// V = pi dx sum_i w_i A_i, A = R^2 (see [`volume_weights`]) and the outflux Q_d of the outlet half
/// cell (`q_d`, solver units). Summing the control-volume balances of the inner nodes (and the lumped
/// outlet half cell), it equals G_{1/2} + (dx/2) d/dt A_0, with G_{1/2} = (R_0^2 u_0 + R_1^2 u_1)/2,
/// to the Newton tolerance: the flux that enters the inlet half cell [0, dx/2]. Defining Q_u = pi G_in
/// makes dV/dt = Q_u - Q_d hold to round-off.
pub fn inlet_flux(g: &Grid, h: f64, a0: f64, hist_a: &[f64], y: &[Vector4<f64>], q_d: f64) -> f64 {
    let n = g.n;
    let a = |i: usize| (a0 * y[i][R] * y[i][R] + hist_a[i]) / h;
    let mut dvdt = 0.0;
    for (i, w) in volume_weights(n) {
        dvdt += w * a(i);
    }
    g.dx * dvdt + q_d / PI
}

/// Quadrature weights (in units of dx) of the discrete volume V = pi dx sum_i w_i R_i^2: 1 on the
/// inner control volumes, 1/2 on the end half cells with lumped mass (the trapezoid rule, the norm of
/// the summation-by-parts closures, docs/stability.md). Sum = n.
pub fn volume_weights(n: usize) -> impl Iterator<Item = (usize, f64)> {
    (0..=n).map(move |i| (i, if i == 0 || i == n { 0.5 } else { 1.0 }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_grid(n: usize, mu: f64) -> Grid {
        let dx = 10.0 / n as f64;
        Grid {
            n,
            dx,
            c_mid: (0..n).map(|j| crate::artery::physics::stent_profile((j as f64 + 0.5) * dx, 4.0, 5.0, 1.25)).collect(),
            c_end: [1.0, 1.0],
            mu,
            l_star: 10.0 / 1.2,
            mat: Material { c1: 0.38, c2: 0.26, c3: 0.046 },
            // wall viscosity on, so the Jacobian test covers its terms (dynamic mode)
            eta_w: 0.3,
            zc: 0.7,
            wall: Wall::Membrane,
            fric: 8.0,
            alpha: 1.0,
        }
    }

    /// A smooth, non-uniform, moving state (all terms of every equation active).
    fn test_state(n: usize, dx: f64) -> Vec<Vector4<f64>> {
        (0..=n)
            .map(|i| {
                let x = i as f64 * dx;
                Vector4::new(
                    0.1 + 0.05 * (0.7 * x).sin(),
                    0.4 + 0.02 * (1.3 * x).cos(),
                    1.3 + 0.1 * (0.9 * x).sin(),
                    x / 1.2 + 0.05 * (0.5 * x).sin(),
                )
            })
            .collect()
    }

    fn check_jacobian(mode: Mode, g: &Grid) {
        check_jacobian_at(mode, g, &test_state(g.n, g.dx));
    }

    fn check_jacobian_at(mode: Mode, g: &Grid, y: &[Vector4<f64>]) {
        let n = g.n;
        let y = y.to_vec();
        let mut sys = BlockTridiag::new(n + 1);
        let mut mids = Vec::new();
        assemble(g, mode, &y, &mut sys, &mut mids, true).unwrap();
        let jac = sys.clone();
        let mut worst: f64 = 0.0;
        for j in 0..=n {
            for c in 0..4 {
                let h = 1e-6 * y[j][c].abs().max(1e-2);
                let mut yp = y.clone();
                yp[j][c] += h;
                let mut ym = y.clone();
                ym[j][c] -= h;
                let mut sp = BlockTridiag::new(n + 1);
                let mut sm = BlockTridiag::new(n + 1);
                assemble(g, mode, &yp, &mut sp, &mut mids, false).unwrap();
                assemble(g, mode, &ym, &mut sm, &mut mids, false).unwrap();
                // rows i that can depend on node j: j-1, j, j+1
                for i in j.saturating_sub(1)..=(j + 1).min(n) {
                    let blk = if i + 1 == j {
                        &jac.upper[i]
                    } else if i == j {
                        &jac.diag[i]
                    } else {
                        &jac.lower[i]
                    };
                    for r in 0..4 {
                        // rhs = -F
                        let fd = -(sp.rhs[i][r] - sm.rhs[i][r]) / (2.0 * h);
                        let an = blk[(r, c)];
                        let err = (fd - an).abs() / (1.0 + an.abs());
                        worst = worst.max(err);
                        assert!(err < 2e-6, "row {i} eq {r}, col node {j} var {c}: analytic {an:e}, finite difference {fd:e}");
                    }
                }
            }
        }
        eprintln!("worst relative Jacobian mismatch {worst:e}");
    }

    /// A steep wall (R' up to 0.5, so that sqrt(1 + R'^2) is far from 1) and a large viscosity: the
    /// terms that the gentle test state leaves near a factor 1 or near zero are checked too.
    #[test]
    fn jacobian_matches_finite_differences_steep_wall() {
        let n = 12;
        let g = test_grid(n, 0.1);
        let y: Vec<Vector4<f64>> = (0..=n)
            .map(|i| {
                let x = i as f64 * g.dx;
                Vector4::new(
                    0.3 + 0.1 * (0.7 * x).sin(),
                    0.4 + 0.05 * (1.3 * x).cos(),
                    1.3 + 0.5 * (0.9 * x).sin(),
                    x / 1.2 + 0.1 * (0.5 * x).sin(),
                )
            })
            .collect();
        let hist_u: Vec<f64> = (0..=n).map(|i| -0.3 - 0.02 * i as f64).collect();
        let hist_a: Vec<f64> = (0..=n).map(|i| -1.7 + 0.05 * i as f64).collect();
        let mode = Mode::Dynamic { h: 0.06, a0: 1.5, hist_u: &hist_u, hist_a: &hist_a, p_u: 0.41, q_d: 0.3, q_u: None, wk: None };
        check_jacobian_at(mode, &g, &y);
        check_jacobian_at(Mode::Steady { p_u: 0.41, q_d: 0.3 }, &g, &y);
    }

    #[test]
    fn jacobian_matches_finite_differences_dynamic() {
        let n = 12;
        let g = test_grid(n, 0.01);
        let hist_u: Vec<f64> = (0..=n).map(|i| -0.1 - 0.01 * i as f64).collect();
        let hist_a: Vec<f64> = (0..=n).map(|i| -1.7 + 0.02 * i as f64).collect();
        let mode = Mode::Dynamic { h: 0.06, a0: 1.5, hist_u: &hist_u, hist_a: &hist_a, p_u: 0.41, q_d: 0.3, q_u: None, wk: None };
        check_jacobian(mode, &g);
    }

    /// The tube law with alpha != 1, zeta != 2, a prescribed inflow and a Windkessel outlet.
    #[test]
    fn jacobian_matches_finite_differences_tube_law_flow_inlet_windkessel() {
        let n = 12;
        let mut g = test_grid(n, 0.01);
        g.wall = Wall::Tube { k: 4.0 / 3.0, rd: 1.25, pd: 0.2 };
        g.fric = 2.0 * (9.0 + 2.0);
        g.alpha = 1.1;
        g.eta_w = 0.0;
        let hist_u: Vec<f64> = (0..=n).map(|i| -0.1 - 0.01 * i as f64).collect();
        let hist_a: Vec<f64> = (0..=n).map(|i| -1.7 + 0.02 * i as f64).collect();
        let mode = Mode::Dynamic {
            h: 0.06,
            a0: 1.5,
            hist_u: &hist_u,
            hist_a: &hist_a,
            p_u: 0.41,
            q_d: 0.3,
            q_u: Some(0.35),
            wk: Some((0.1, 0.9)),
        };
        check_jacobian(mode, &g);
        check_jacobian(Mode::Steady { p_u: 0.41, q_d: 0.3 }, &g);
        // the pressure inlet with the tube law
        let mode = Mode::Dynamic { h: 0.06, a0: 1.5, hist_u: &hist_u, hist_a: &hist_a, p_u: 0.41, q_d: 0.3, q_u: None, wk: None };
        check_jacobian(mode, &g);
    }

    /// The membrane with a prescribed inflow and a Windkessel outlet.
    #[test]
    fn jacobian_matches_finite_differences_membrane_flow_inlet_windkessel() {
        let n = 12;
        let g = test_grid(n, 0.01);
        let hist_u: Vec<f64> = (0..=n).map(|i| -0.1 - 0.01 * i as f64).collect();
        let hist_a: Vec<f64> = (0..=n).map(|i| -1.7 + 0.02 * i as f64).collect();
        let mode = Mode::Dynamic {
            h: 0.06,
            a0: 1.5,
            hist_u: &hist_u,
            hist_a: &hist_a,
            p_u: 0.41,
            q_d: 0.3,
            q_u: Some(0.35),
            wk: Some((0.1, 0.9)),
        };
        check_jacobian(mode, &g);
    }

    #[test]
    fn jacobian_matches_finite_differences_steady() {
        let g = test_grid(12, 0.01);
        check_jacobian(Mode::Steady { p_u: 0.41, q_d: 0.3 }, &g);
    }

    /// The mid-point guards name what failed, also at the exact boundary: R = 0 is a collapse and
    /// S' = 0 a fold (not a tension overflow, which is what the tensions of lambda2 = 0 or
    /// lambda1 = inf would report).
    #[test]
    fn midpoint_names_collapse_and_fold_at_the_boundary() {
        let mat = Material { c1: 0.38, c2: 0.26, c3: 0.046 };
        let y = |r: f64, s: f64| Vector4::new(0.0, 0.0, r, s);
        let err = midpoint(&y(0.0, 0.0), &y(0.0, 0.1), 0.1, 1.0, &mat, true).unwrap_err();
        assert!(err.contains("wall collapse"), "{err}");
        let err = midpoint(&y(1.0, 0.3), &y(1.0, 0.3), 0.1, 1.0, &mat, true).unwrap_err();
        assert!(err.contains("axial fold"), "{err}");
        assert!(midpoint(&y(1.0, 0.0), &y(1.0, 0.1), 0.1, 1.0, &mat, true).is_ok());
        let m = midpoint(&y(1.0, 0.0), &y(1.0, 0.1), 0.1, 1.0, &mat, true).unwrap();
        let err = mirror_end(0.1, 0.0, 1.0, &m, 0.1).unwrap_err();
        assert!(err.contains("wall collapse at an end"), "{err}");
        // the residual-only path (no Jacobian) makes the same checks: a negative mid-point radius is a
        // collapse even where the tensions of a negative lambda2 would be finite
        let g = Grid { c_mid: vec![1.0], dx: 0.1, eta_w: 0.0, ..test_grid(1, 0.0) };
        let steady = Mode::Steady { p_u: 0.0, q_d: 0.0 };
        for (ya, yb, what) in [(y(-0.5, 0.0), y(-0.5, 0.1), "wall collapse"), (y(1.0, 0.1), y(1.0, 0.0), "axial fold")] {
            let mut mids = Vec::new();
            let err = mid_tensions(&g, steady, &[ya, yb], &mut mids, false).unwrap_err();
            assert!(err.contains(what), "{err}");
        }
    }

    /// A tension overflow is an error whichever of T1, T2, dT1/dl1, dT2/dl2 overflows first. Over a
    /// grid of stretches (uniform R = lambda2, S' = 1/lambda1) each pattern of the guard occurs: T1
    /// finite and T2 not, T1 and T2 finite and a derivative not, dT2/dl2 finite and another not.
    #[test]
    fn midpoint_reports_any_tension_overflow() {
        let mat = Material { c1: 0.38, c2: 0.26, c3: 0.046 };
        let dx = 1.0;
        // one cell of stiffness c0, for the residual-only path (mid_tensions without the Jacobian)
        let g = Grid { c_mid: vec![1.0], dx, eta_w: 0.0, ..test_grid(1, 0.0) };
        let steady = Mode::Steady { p_u: 0.0, q_d: 0.0 };
        let mut mids = Vec::new();
        let mut patterns = [0usize; 3];
        for i in 0..400 {
            for j in 0..240 {
                let (l1, l2) = (1.0 + 0.02 * i as f64, 0.5 + 0.05 * j as f64);
                let (ya, yb) = (Vector4::new(0.0, 0.0, l2, 0.0), Vector4::new(0.0, 0.0, l2, dx / l1));
                let (sl1, sl2) = crate::artery::physics::stretches(l2, 0.0, (yb[S] - ya[S]) / dx);
                let t = crate::artery::physics::tensions(sl1, sl2, 1.0, &mat);
                let fin = [t.t1.is_finite(), t.t2.is_finite(), t.t1_l1.is_finite(), t.t2_l2.is_finite()];
                let r = midpoint(&ya, &yb, dx, 1.0, &mat, true);
                // without the Jacobian only T1 and T2 are computed and checked
                match mid_tensions(&g, steady, &[ya, yb], &mut mids, false) {
                    Ok(()) => assert!(fin[0] && fin[1], "lambda = ({l1}, {l2}): T = ({}, {}) passed", t.t1, t.t2),
                    Err(e) => assert!(!(fin[0] && fin[1]) && e.contains("tension overflow"), "lambda = ({l1}, {l2}): {e}"),
                }
                if fin.iter().all(|&f| f) {
                    assert!(r.is_ok(), "lambda = ({l1}, {l2}): {r:?}");
                    continue;
                }
                let err = r.expect_err("a non-finite tension must be an error");
                assert!(err.contains("tension overflow"), "{err}");
                patterns[0] += usize::from(fin[0] && !fin[1]);
                patterns[1] += usize::from(fin[0] && fin[1] && !(fin[2] && fin[3]));
                patterns[2] += usize::from(fin[3] && !(fin[0] && fin[1] && fin[2]));
            }
        }
        assert!(patterns.iter().all(|&k| k > 0), "overflow patterns met: {patterns:?}");
    }

    /// A node whose radius is exactly 0 is a wall collapse named as such, at the ends and inside, for
    /// the membrane and the tube law, with and without the Jacobian (not a non-finite residual found
    /// later by the Newton iteration).
    #[test]
    fn assemble_names_a_collapsed_node() {
        let n = 8;
        let [membrane, tube] = membrane_and_tube(n);
        let hist_u = vec![-0.1; n + 1];
        let hist_a = vec![-1.7; n + 1];
        let dynamic = Mode::Dynamic { h: 0.06, a0: 1.5, hist_u: &hist_u, hist_a: &hist_a, p_u: 0.41, q_d: 0.3, q_u: None, wk: None };
        for (g, wall) in [(&membrane, "membrane"), (&tube, "tube law")] {
            for mode in [dynamic, Mode::Steady { p_u: 0.41, q_d: 0.3 }] {
                for i in [0, 1, 4, n - 1, n] {
                    for jac in [false, true] {
                        let mut y = test_state(n, g.dx);
                        y[i][R] = 0.0;
                        let (mut sys, mut mids) = (BlockTridiag::new(n + 1), Vec::new());
                        let r = assemble(g, mode, &y, &mut sys, &mut mids, jac);
                        let err = r.expect_err(&format!("{wall}, R = 0 at node {i}: no error"));
                        assert!(err.contains("wall collapse"), "{wall}, R = 0 at node {i}: {err}");
                    }
                }
            }
        }
    }

    /// The expected change of each ((node, row), value); rows not listed must not move.
    type Changes = Vec<((usize, usize), f64)>;

    /// The elastic membrane grid of n cells and the same grid with the tube law.
    fn membrane_and_tube(n: usize) -> [Grid; 2] {
        let membrane = Grid { eta_w: 0.0, ..test_grid(n, 0.01) };
        let tube = Grid { wall: Wall::Tube { k: 4.0 / 3.0, rd: 1.25, pd: 0.2 }, ..membrane.clone() };
        [membrane, tube]
    }

    /// The ends take their inputs with the coefficients of the documented rows (linear in each input,
    /// so a unit change gives the coefficient exactly): the flow inlet's penalty 2 gamma (G_0 - Q_u/pi)/dx
    /// with gamma = OUTLET_SAT zc and its half-cell mass balance (G_0 + G_1 - 2 Q_u/pi)/dx, the outlet's
    /// 2 gamma (G_n - Q_d/pi)/dx and (2 Q_d/pi - G_{n-1} - G_n)/dx, the inlet pressure row
    /// p_0 + h(u_0) - p_u, and the steady mass rows R^2 u - Q_d/pi at every node. No other row moves.
    /// (A wrong gamma changes residual and Jacobian alike, which the finite-difference checks cannot
    /// see, and the weakly imposed flow barely moves the solution.)
    #[test]
    fn boundary_rows_take_the_inputs_with_the_documented_coefficients() {
        let n = 8;
        let hist_u = vec![-0.1; n + 1];
        let hist_a = vec![-1.7; n + 1];
        for g in &membrane_and_tube(n) {
            let y = test_state(n, g.dx);
            let residual = |mode: Mode| {
                let (mut sys, mut mids) = (BlockTridiag::new(n + 1), Vec::new());
                assemble(g, mode, &y, &mut sys, &mut mids, false).unwrap();
                sys.rhs.iter().map(|r| -r).collect::<Vec<Vector4<f64>>>()
            };
            let dynamic = |p_u: f64, q_d: f64, q_u: Option<f64>| Mode::Dynamic {
                h: 0.06,
                a0: 1.5,
                hist_u: &hist_u,
                hist_a: &hist_a,
                p_u,
                q_d,
                q_u,
                wk: None,
            };
            let (gam, dx) = (OUTLET_SAT * g.zc, g.dx);
            // (mode at the input, mode at the input + 1, the expected change of each (node, row))
            let cases: [(Mode, Mode, Changes); 5] = [
                (
                    dynamic(0.4, 0.3, Some(0.35)),
                    dynamic(0.4, 0.3, Some(1.35)),
                    vec![((0, 0), -2.0 * gam / (PI * dx)), ((0, 1), -2.0 / (PI * dx))],
                ),
                (dynamic(0.4, 0.3, None), dynamic(0.4, 1.3, None), vec![((n, 0), -2.0 * gam / (PI * dx)), ((n, 1), 2.0 / (PI * dx))]),
                (
                    dynamic(0.4, 0.3, Some(0.35)),
                    dynamic(0.4, 1.3, Some(0.35)),
                    vec![((n, 0), -2.0 * gam / (PI * dx)), ((n, 1), 2.0 / (PI * dx))],
                ),
                (dynamic(0.4, 0.3, None), dynamic(1.4, 0.3, None), vec![((0, 1), -1.0)]),
                (Mode::Steady { p_u: 0.4, q_d: 0.3 }, Mode::Steady { p_u: 0.4, q_d: 1.3 }, (0..=n).map(|i| ((i, 0), -1.0 / PI)).collect()),
            ];
            for (k, (a, b, want)) in cases.into_iter().enumerate() {
                let (fa, fb) = (residual(a), residual(b));
                for i in 0..=n {
                    for r in 0..4 {
                        let d = fb[i][r] - fa[i][r];
                        let w = want.iter().find(|(at, _)| *at == (i, r)).map_or(0.0, |(_, v)| *v);
                        assert!(
                            (d - w).abs() <= 1e-12 * (1.0 + w.abs() + fa[i][r].abs()),
                            "{:?} case {k}: node {i} row {r} moved {d:e}, expected {w:e}",
                            g.wall
                        );
                    }
                }
            }
        }
    }
}
