//! The linearisation's matrices entry by entry, against expected values that do not come from the
//! entries: K against a central-difference Jacobian of the residual (`segment_rows`, any state and
//! variant), the lumped rows against the lumped model's equations as `Lumped` documents them
//! (differenced, and its eigenvalues in SI), the coupling columns against the residual differenced in
//! p_u and Q_d, the Kelvin-Voigt entries of M against the stencil of the inner rows, the Newton
//! refinement against the residual it starts from, and the Lagrangian stiffness against the Eulerian
//! one where the two coincide. The eigen-solver, the wall operator, the symmetry measure and the
//! energy budget against pencils and matrices written by hand, with their answers worked out.
use super::*;
use crate::artery::ArteryParams;
use crate::units::MMHG;

/// The default wall at 95 mmHg with a mean flow (ml/s), n cells.
fn artery(n: usize, q_ml: f64, eta_w: f64) -> Artery {
    let mut a = Artery::new(ArteryParams { n_cells: n, eta_w, ..Default::default() }).unwrap();
    a.equilibrate(95.0 * MMHG, q_ml * 1e-6).unwrap();
    a
}

/// The artery's state in solver units, its inputs (solver units) and its S.
fn solver_state(a: &Artery) -> (Vec<Vector4<f64>>, f64, f64, Vec<f64>) {
    let n = a.params.n_cells;
    let mut y = vec![Vector4::zeros(); n + 1];
    a.to_solver(&a.u, &a.p, &a.r, &a.s, &mut y);
    let s: Vec<f64> = y.iter().map(|v| v[S]).collect();
    (y, a.p_u_applied / a.scales.pressure, a.q_d_applied / a.scales.flow, s)
}

/// A smooth state that is not steady: every component moved by a few per cent, differently at each
/// node, so that no term of a row vanishes by symmetry (R', S'' and u' nonzero, T2 at the node
/// differing from T2 at the mid-point).
fn unsteady(y: &[Vector4<f64>]) -> Vec<Vector4<f64>> {
    let n = y.len() - 1;
    let dx = y[1][S] - y[0][S];
    let umax = y.iter().map(|v| v[U].abs()).fold(0.0, f64::max).max(1e-2);
    y.iter()
        .enumerate()
        .map(|(i, v)| {
            let x = i as f64 / n as f64;
            Vector4::new(
                v[U] + 0.3 * umax * (2.3 * x + 0.4).sin(),
                v[P] * (1.0 + 0.03 * (3.1 * x + 1.0).cos()),
                v[R] * (1.0 + 0.02 * (2.7 * x + 0.2).sin() + 0.004 * (9.0 * x).cos()),
                v[S] + 0.05 * dx * (1.9 * x + 0.5).sin(),
            )
        })
        .collect()
}

/// The largest |K - K_fd| over the rows, each row's difference divided by that row's largest |K|
/// (K_fd = -d rhs/dy by central differences), with the row and column where it is.
fn k_against_differences(
    a: &Artery,
    g: &discrete::Grid,
    y: &[Vector4<f64>],
    p_u: f64,
    q_d: f64,
    s_given: &[f64],
    v: Variant,
) -> (f64, usize, usize) {
    let n = g.n;
    let (_, k, _) = segment_rows(a, g, y, p_u, q_d, s_given, v).unwrap();
    let mut kfd = DMatrix::zeros(k.nrows(), k.ncols());
    let mut yp = y.to_vec();
    for i in 0..=n {
        for c in 0..4 {
            let h = 1e-6 * y[i][c].abs().max(1e-2);
            yp[i][c] = y[i][c] + h;
            let (_, _, fp) = segment_rows(a, g, &yp, p_u, q_d, s_given, v).unwrap();
            yp[i][c] = y[i][c] - h;
            let (_, _, fm) = segment_rows(a, g, &yp, p_u, q_d, s_given, v).unwrap();
            yp[i][c] = y[i][c];
            kfd.set_column(ix(i, c), &(-(fp - fm) / (2.0 * h)));
        }
    }
    worst_row_relative(&k, &kfd)
}

fn worst_row_relative(k: &DMatrix<f64>, kfd: &DMatrix<f64>) -> (f64, usize, usize) {
    let mut worst = (0.0, 0, 0);
    for r in 0..k.nrows() {
        let scale = k.row(r).amax().max(kfd.row(r).amax());
        for c in 0..k.ncols() {
            let e = (k[(r, c)] - kfd[(r, c)]).abs() / scale.max(1e-300);
            if e > worst.0 {
                worst = (e, r, c);
            }
        }
    }
    worst
}

/// The variants analysed: the two schemes, every end-row closure with the strong and the weak
/// outlet, and each diagnostic flag.
fn variants() -> Vec<Variant> {
    let mut v = vec![Variant::legacy(), Variant::sbp()];
    for end_rows in [EndRows::Laplace, EndRows::Natural, EndRows::NaturalMid, EndRows::NaturalNode] {
        for weak in [false, true] {
            v.push(Variant {
                end_rows,
                weak_outlet: weak,
                sat_gamma: if weak { 3.0 } else { 0.0 },
                lumped_outlet_mass: !weak,
                nodal_inlet_momentum: weak,
                ..Variant::sbp()
            });
        }
    }
    v.push(Variant { hold_s: true, ..Variant::sbp() });
    v.push(Variant { hold_s: true, ..Variant::legacy() });
    v.push(Variant { conservative_momentum: true, ..Variant::sbp() });
    v.push(Variant { conservative_momentum: true, ..Variant::legacy() });
    v
}

#[test]
fn k_is_the_jacobian_of_the_residual_in_every_variant() {
    // the steady state of a mean flow (where the pencil is taken) and a state that is not steady
    // (where every term of every row is nonzero)
    let a = artery(12, 100.0, 2e-3);
    let w = a.build_work();
    let (y, p_u, q_d, s) = solver_state(&a);
    let yu = unsteady(&y);
    // and a steep one (R' about 0.3: the slope factors sqrt(1 + R'^2) far from 1)
    let ys: Vec<Vector4<f64>> = yu
        .iter()
        .enumerate()
        .map(|(i, v)| Vector4::new(v[U], v[P], v[R] * (1.0 + 0.15 * (2.0 * PI * 3.0 * i as f64 / 12.0 + 0.3).sin()), v[S]))
        .collect();
    for v in variants() {
        // the steady state of `equilibrate` (a uniform wall) is one of every variant's rows
        let res = segment_rows(&a, &w.grid, &y, p_u, q_d, &s, v).unwrap().2.amax();
        assert!(res < 1e-11, "{v:?}: residual {res:e} at the steady state");
        for (what, y) in [("steady", &y), ("unsteady", &yu), ("steep", &ys)] {
            let (e, r, c) = k_against_differences(&a, &w.grid, y, p_u, q_d, &s, v);
            assert!(e < 1e-6, "{what}, {v:?}: K[{r}, {c}] differs from the residual's Jacobian by {e:e} of its row");
        }
    }
}

#[test]
fn the_variant_rows_hold_their_documented_mass_and_inertia() {
    // M = dF/dy' of the rows a variant writes, from the time derivatives the docs name: the outlet
    // half cell D_t A_n (lumped) or D_t (3 A_n + A_{n-1})/4, the inlet momentum D_t u_0 (nodal) or
    // D_t (u_0 + u_1)/2 (box), the weak outlet's D_t u_n and D_t A_n; with A = R^2 (solver units,
    // the outlet mass row divided by dx/2)
    let a = artery(12, 100.0, 0.0);
    let w = a.build_work();
    let (y, p_u, q_d, s) = solver_state(&a);
    let yu = unsteady(&y);
    let n = 12;
    for v in variants() {
        let (m, _, _) = segment_rows(&a, &w.grid, &yu, p_u, q_d, &s, v).unwrap();
        let dadt = |i: usize| 2.0 * yu[i][R]; // dA/dt per R_t
        let mut expect: Vec<(usize, usize, f64)> = Vec::new();
        if v.nodal_inlet_momentum {
            expect.extend([(ix(0, U), ix(0, U), 1.0), (ix(0, U), ix(1, U), 0.0)]);
        } else {
            expect.extend([(ix(0, U), ix(0, U), 0.5), (ix(0, U), ix(1, U), 0.5)]);
        }
        if v.weak_outlet || v.lumped_outlet_mass {
            expect.extend([(ix(n, 1), ix(n, R), dadt(n)), (ix(n, 1), ix(n - 1, R), 0.0)]);
        } else {
            expect.extend([(ix(n, 1), ix(n, R), 0.75 * dadt(n)), (ix(n, 1), ix(n - 1, R), 0.25 * dadt(n - 1))]);
        }
        if v.weak_outlet {
            expect.push((ix(n, 0), ix(n, U), 1.0));
        }
        for (r, c, e) in expect {
            assert!((m[(r, c)] - e).abs() < 1e-12, "{v:?}: M[{r}, {c}] = {} against {e}", m[(r, c)]);
        }
        // the rows the variant clears hold nothing else in M
        for (r, keep) in [(ix(0, U), vec![ix(0, U), ix(1, U)]), (ix(n, 1), vec![ix(n, R), ix(n - 1, R)])] {
            for c in 0..m.ncols() {
                if !keep.contains(&c) {
                    assert_eq!(m[(r, c)], 0.0, "{v:?}: M[{r}, {c}]");
                }
            }
        }
        if !v.weak_outlet {
            // the strong outlet row pi R_n^2 u_n = Q_d is algebraic
            assert_eq!(m.row(ix(n, 0)).amax(), 0.0, "{v:?}");
        }
    }
}

/// The Kelvin-Voigt entries of the normal (2) and tangential (3) rows of node i, normalised by the
/// factors the row's T2 carries there, 1/(2 R_i sqrt(w_i)) and -R'_i/2: per cell T2 += eta_w R_t, so
/// each is a stencil of weights over R_{i-1}, R_i, R_{i+1} (units of eta_w).
fn viscous_stencil(m: &DMatrix<f64>, y: &[Vector4<f64>], i: usize, dx: f64, eta: f64) -> ([f64; 3], [f64; 3]) {
    let rx = (y[i + 1][R] - y[i - 1][R]) / (2.0 * dx);
    let w = 1.0 + rx * rx;
    let f2 = 1.0 / (2.0 * y[i][R] * w.sqrt());
    let f3 = -rx / 2.0;
    let c = [ix(i - 1, R), ix(i, R), ix(i + 1, R)];
    (std::array::from_fn(|k| m[(ix(i, 2), c[k])] / (f2 * eta)), std::array::from_fn(|k| m[(ix(i, 3), c[k])] / (f3 * eta)))
}

#[test]
fn wall_viscosity_enters_the_rows_next_to_the_ends_as_the_closure_says() {
    // the inner rows: each of the two cells' mid-point T2 carries eta_w (R_t,a + R_t,b)/2, the
    // stencil (1/2, 1, 1/2); next to an end, the end cell's T2 at the node (Natural: the trapezoid
    // rule) gives (0, 3/2, 1/2) at node 1 and (1/2, 3/2, 0) at node n-1, the mid-point T2 (Laplace,
    // NaturalMid, NaturalNode: the scheme before issue 14) the inner stencil; at an unsteady,
    // nonuniform state (R' != 0, so that the tangential row has a viscous part)
    let eta = 2e-3;
    let a = artery(12, 100.0, eta);
    let w = a.build_work();
    let (y, p_u, q_d, s) = solver_state(&a);
    let yu = unsteady(&y);
    let (n, dx, eta_s) = (12, w.grid.dx, w.grid.eta_w);
    assert!(eta_s > 0.0);
    let inner = [0.5, 1.0, 0.5];
    for end_rows in [EndRows::Laplace, EndRows::Natural, EndRows::NaturalMid, EndRows::NaturalNode] {
        let v = Variant { end_rows, ..Variant::sbp() };
        let (m, _, _) = segment_rows(&a, &w.grid, &yu, p_u, q_d, &s, v).unwrap();
        for i in 1..n {
            let expect = match (end_rows, i) {
                (EndRows::Natural, 1) => [0.0, 1.5, 0.5],
                (EndRows::Natural, i) if i == n - 1 => [0.5, 1.5, 0.0],
                _ => inner,
            };
            let (s2, s3) = viscous_stencil(&m, &yu, i, dx, eta_s);
            for k in 0..3 {
                assert!((s2[k] - expect[k]).abs() < 1e-9, "{end_rows:?}, row ({i}, 2): {s2:?} against {expect:?}");
                assert!((s3[k] - expect[k]).abs() < 1e-9, "{end_rows:?}, row ({i}, 3): {s3:?} against {expect:?}");
            }
        }
        // the end rows (normal equilibrium): T2/R_e with the node's (Natural, NaturalNode) or the
        // mid-point's (NaturalMid) viscous part; Laplace's law has none
        for (e, nb) in [(0usize, 1usize), (n, n - 1)] {
            let re = yu[e][R];
            let (we, wnb) = match end_rows {
                EndRows::Laplace => (0.0, 0.0),
                EndRows::NaturalMid => (0.5, 0.5),
                _ => (1.0, 0.0),
            };
            let (me, mnb) = (m[(ix(e, 2), ix(e, R))] * re / eta_s, m[(ix(e, 2), ix(nb, R))] * re / eta_s);
            assert!((me - we).abs() < 1e-9 && (mnb - wnb).abs() < 1e-9, "{end_rows:?}, end row {e}: ({me}, {mnb}) against ({we}, {wnb})");
        }
    }
}

/// The lumped model's rows as `Lumped` documents them (solver units; x = x1..x4, Q_d = x4, p_u = x3):
/// C1 x1' + x2, L1 x2' - x1 + R2 x2 + x3, C2 x3' - x2 + Q_u, L2 x4' - p_d + R3 x4, with
/// Q_u = pi [(R_0^2 u_0 + R_1^2 u_1)/2 + (dx/8) D_t (w0 A_0 + w1 A_1)] (w = (4, 0) for the lumped
/// inlet half cell, (3, 1) for the linear profile) and the pressure p_d the L2 branch sees.
#[allow(clippy::too_many_arguments)]
fn lumped_residual(l: &[f64; 6], y: &[Vector4<f64>], yd: &[Vector4<f64>], x: &[f64; 4], xd: &[f64; 4], dx: f64, v: Variant) -> [f64; 4] {
    let [c1, l1, r2, c2, l2, r3] = *l;
    let n = y.len() - 1;
    let (wa, wb) = if v.lumped_inlet_flux { (4.0, 0.0) } else { (3.0, 1.0) };
    let dadt = |i: usize| 2.0 * y[i][R] * yd[i][R];
    let qu = PI * (0.5 * (y[0][R].powi(2) * y[0][U] + y[1][R].powi(2) * y[1][U]) + dx / 8.0 * (wa * dadt(0) + wb * dadt(1)));
    let b = |i: usize| y[i][P] + 0.5 * y[i][U] * y[i][U];
    let pd = match v.outlet_pressure {
        0 => y[n][P],
        1 => b(n),
        2 => 0.5 * (b(n - 1) + b(n)) - 0.5 * dx * yd[n][U],
        3 => 0.5 * (b(n - 1) + b(n)) - 0.5 * dx * yd[n][U] - 0.5 * y[n][U] * y[n][U],
        4 => {
            let mom = (y[n][U].powi(2) - y[n - 1][U].powi(2)) / (2.0 * dx) + (y[n][P] - y[n - 1][P]) / dx;
            y[n][P] - 0.5 * dx * mom
        }
        5 => {
            let q = x[3] / (PI * y[n][R] * y[n][R]);
            b(n) - 0.5 * q * q
        }
        _ => unreachable!(),
    };
    [c1 * xd[0] + x[1], l1 * xd[1] - x[0] + r2 * x[1] + x[2], c2 * xd[2] - x[1] + qu, l2 * xd[3] - pd + r3 * x[3]]
}

#[test]
fn the_lumped_rows_are_the_lumped_model_linearised() {
    let a = artery(12, 100.0, 1e-3);
    let lp = Lumped::default();
    let sc = a.scales;
    // solver units: a compliance C P/(T F), an inertance L F/(T P), a resistance R F/P
    let (pp, tt, ff) = (sc.pressure, sc.time, sc.flow);
    let ls =
        [lp.c1 * pp / (tt * ff), lp.l1 * ff / (tt * pp), lp.r2 * ff / pp, lp.c2 * pp / (tt * ff), lp.l2 * ff / (tt * pp), lp.r3 * ff / pp];
    let mut cases = Vec::new();
    for op in 0..=5u8 {
        for lumped_inlet_flux in [false, true] {
            cases.push(Variant { outlet_pressure: op, lumped_inlet_flux, ..Variant::sbp() });
        }
    }
    cases.push(Variant { weak_outlet: false, ..Variant::sbp() });
    cases.push(Variant::legacy());
    for v in cases {
        let p = pencil(&a, Closure::Lumped(lp), v).unwrap();
        let n = p.n;
        let nseg = 4 * (n + 1);
        // the steady lumped state: p_u = p_0 + head, Q_d = pi R_n^2 u_n, x1 = x3 + R2 x2 with x2 = Q_u
        let q = PI * p.y[n][R].powi(2) * p.y[n][U];
        let x0 = [p.y[0][P] + ls[2] * q, q, p.y[0][P], q];
        let f = |z: &DVector<f64>, zd: &DVector<f64>| -> [f64; 4] {
            let y: Vec<Vector4<f64>> = (0..=n).map(|i| Vector4::new(z[ix(i, 0)], z[ix(i, 1)], z[ix(i, 2)], z[ix(i, 3)])).collect();
            let yd: Vec<Vector4<f64>> = (0..=n).map(|i| Vector4::new(zd[ix(i, 0)], zd[ix(i, 1)], zd[ix(i, 2)], zd[ix(i, 3)])).collect();
            let x = [z[nseg], z[nseg + 1], z[nseg + 2], z[nseg + 3]];
            let xd = [zd[nseg], zd[nseg + 1], zd[nseg + 2], zd[nseg + 3]];
            lumped_residual(&ls, &y, &yd, &x, &xd, p.dx, v)
        };
        let mut z = DVector::zeros(nseg + 4);
        for i in 0..=n {
            for c in 0..4 {
                z[ix(i, c)] = p.y[i][c];
            }
        }
        for k in 0..4 {
            z[nseg + k] = x0[k];
        }
        let zd = DVector::zeros(nseg + 4);
        let (mut kfd, mut mfd) = (DMatrix::zeros(4, nseg + 4), DMatrix::zeros(4, nseg + 4));
        for c in 0..nseg + 4 {
            let h = 1e-6 * z[c].abs().max(1e-2);
            for (d, out) in [(&z, &mut kfd), (&zd, &mut mfd)] {
                let (mut zp, mut zm) = (d.clone(), d.clone());
                zp[c] += h;
                zm[c] -= h;
                let (fp, fm) = if std::ptr::eq(d, &z) { (f(&zp, &zd), f(&zm, &zd)) } else { (f(&z, &zp), f(&z, &zm)) };
                for r in 0..4 {
                    out[(r, c)] = (fp[r] - fm[r]) / (2.0 * h);
                }
            }
        }
        let rows = p.k.rows(nseg, 4).into_owned();
        let (e, r, c) = worst_row_relative(&rows, &kfd);
        assert!(e < 1e-7, "{v:?}: K[x{}, {c}] differs from the lumped model's by {e:e} of its row", r + 1);
        let rows = p.m.rows(nseg, 4).into_owned();
        let (e, r, c) = worst_row_relative(&rows, &mfd);
        assert!(e < 1e-7, "{v:?}: M[x{}, {c}] differs from the lumped model's by {e:e} of its row", r + 1);

        // the segment's coupling columns: the residual's derivative in its inputs p_u (x3) and Q_d (x4)
        let w = a.build_work();
        let s_given: Vec<f64> = p.y.iter().map(|v| v[S]).collect();
        let (pu, qd) = (a.p_u_applied / sc.pressure, a.q_d_applied / sc.flow);
        let hp = 1e-6 * pu.abs().max(1e-2);
        let hq = 1e-6 * qd.abs().max(1e-2);
        let rhs = |pu: f64, qd: f64| segment_rows(&a, &w.grid, &p.y, pu, qd, &s_given, v).unwrap().2;
        let dpu = -(rhs(pu + hp, qd) - rhs(pu - hp, qd)) / (2.0 * hp);
        let dqd = -(rhs(pu, qd + hq) - rhs(pu, qd - hq)) / (2.0 * hq);
        for (col, fd) in [(nseg + 2, &dpu), (nseg + 3, &dqd)] {
            for r in 0..nseg {
                let kk = p.k[(r, col)];
                assert!((kk - fd[r]).abs() <= 1e-7 * fd.amax(), "{v:?}: K[{r}, {col}] = {kk:e}, the residual's derivative {:e}", fd[r]);
                assert_eq!(p.m[(r, col)], 0.0);
            }
        }

        // the 0D model alone, in SI (the segment's flux and pressure taken out): its eigenvalues are
        // those of the pencil's block, in 1/s
        let idx = [nseg, nseg + 1, nseg + 2];
        let blk = |mm: &DMatrix<f64>| DMatrix::from_fn(3, 3, |r, c| mm[(idx[r], idx[c])]);
        let a3 = blk(&p.m).try_inverse().unwrap() * blk(&p.k) * (-1.0 / p.time_scale);
        let si = nalgebra::Matrix3::new(0.0, -1.0 / lp.c1, 0.0, 1.0 / lp.l1, -lp.r2 / lp.l1, -1.0 / lp.l1, 0.0, 1.0 / lp.c2, 0.0);
        let mut ev_p: Vec<Complex<f64>> = a3.complex_eigenvalues().iter().cloned().collect();
        let mut ev_si: Vec<Complex<f64>> = si.complex_eigenvalues().iter().cloned().collect();
        for ev in [&mut ev_p, &mut ev_si] {
            ev.sort_by(|a, b| (a.re, a.im).partial_cmp(&(b.re, b.im)).unwrap());
        }
        for (x, s) in ev_p.iter().zip(&ev_si) {
            assert!((x - s).norm() < 1e-9 * s.norm().max(1.0), "{v:?}: 0D eigenvalue {x} 1/s against {s}");
        }
        if v.outlet_pressure != 5 {
            let lam = -p.k[(nseg + 3, nseg + 3)] / p.m[(nseg + 3, nseg + 3)] / p.time_scale;
            assert!((lam + lp.r3 / lp.l2).abs() < 1e-9 * lp.r3 / lp.l2, "{v:?}: L2 branch {lam} 1/s");
        }
    }
}

#[test]
fn the_default_variant_couples_through_the_inflow_the_stepper_reports() {
    // `Artery::q_u`: Q_u = pi ((R_0^2 u_0 + R_1^2 u_1)/2 + (dx/2) d(R_0^2)/dt), the lumped inlet half
    // cell; the L2 branch sees p_n (docs/stability.md, the fix)
    let a = artery(12, 100.0, 0.0);
    let p = pencil(&a, Closure::Lumped(Lumped::default()), Variant::default()).unwrap();
    let (n, nseg) = (p.n, 4 * (p.n + 1));
    let (x3, x4) = (nseg + 2, nseg + 3);
    let r0 = p.y[0][R];
    assert!((p.m[(x3, ix(0, R))] - PI * p.dx * r0).abs() < 1e-14 * PI * p.dx * r0, "{}", p.m[(x3, ix(0, R))]);
    assert_eq!(p.m[(x3, ix(1, R))], 0.0);
    assert_eq!(p.k[(x4, ix(n, P))], -1.0);
    assert_eq!(p.k[(x4, ix(n, U))], 0.0);
    assert_eq!(p.k[(x4, ix(n - 1, P))], 0.0);
}

#[test]
fn the_pencil_refines_a_state_that_is_not_steady() {
    // Newton on the variant's rows: from the residual of the state given (reported) to round-off
    let mut a = artery(12, 100.0, 0.0);
    let (y, p_u, q_d, s) = solver_state(&a);
    let w = a.build_work();
    // p enters the rows linearly, R does not: one Newton step is not enough
    for i in 0..=12 {
        a.p[i] *= 1.0 + 1e-2 * (i as f64).sin();
        a.r[i] *= 1.0 + 1e-2 * (0.7 * i as f64).cos();
    }
    let (yg, _, _, _) = solver_state(&a);
    for v in [Variant::sbp(), Variant::legacy()] {
        let given = segment_rows(&a, &w.grid, &yg, p_u, q_d, &s, v).unwrap().2.amax();
        assert!(given > 1e-6, "{v:?}: the perturbed state is steady ({given:e})");
        let p = pencil(&a, Closure::Held, v).unwrap();
        assert!((p.residual_given - given).abs() <= 1e-12 * given, "{v:?}: residual given {:e} against {given:e}", p.residual_given);
        assert!(p.residual < 1e-12, "{v:?}: refined to {:e}", p.residual);
        let back = segment_rows(&a, &w.grid, &p.y, p_u, q_d, &s, v).unwrap().2.amax();
        assert!(back < 1e-12, "{v:?}: the pencil's state has residual {back:e}");
        // the refined state is the steady state of the pressures' perturbation removed
        let dy = p.y.iter().zip(&y).map(|(a, b)| (a - b).amax()).fold(0.0, f64::max);
        assert!(dy < 1e-8, "{v:?}: refined state {dy:e} from the equilibrium");
    }
}

#[test]
fn the_lagrangian_stiffness_is_the_eulerian_one_where_they_coincide() {
    // a uniform wall: c is the same at every material point, so attaching it to the material point
    // changes nothing (K to the difference quotient's accuracy, the residual exactly)
    let a = artery(12, 100.0, 0.0);
    let w = a.build_work();
    let (y, p_u, q_d, s) = solver_state(&a);
    let yu = unsteady(&y);
    for base in [Variant::sbp(), Variant::legacy()] {
        let lag = Variant { lagrangian_stiffness: true, ..base };
        for y in [&y, &yu] {
            let (me, ke, re) = segment_rows(&a, &w.grid, y, p_u, q_d, &s, base).unwrap();
            let (ml, kl, rl) = segment_rows(&a, &w.grid, y, p_u, q_d, &s, lag).unwrap();
            assert_eq!((&ml - &me).amax(), 0.0);
            assert!((&rl - &re).amax() <= 1e-14 * re.amax().max(1.0), "{base:?}: residual {:e}", (&rl - &re).amax());
            let (e, r, c) = worst_row_relative(&kl, &ke);
            assert!(e < 1e-7, "{base:?}: K[{r}, {c}] {e:e}");
        }
    }
    // a stent: at the state whose material points sit where the grid's c is taken (S = X L*/L at the
    // mid-points), the residuals coincide; K differs in the S columns only (c follows the material)
    let prm = ArteryParams { n_cells: 12, c_s: 5.0 * ArteryParams::default().c0, l_star: 0.08 / 1.2, ..Default::default() };
    let mut a = Artery::new(prm).unwrap();
    a.equilibrate(95.0 * MMHG, 100e-6).unwrap();
    let w = a.build_work();
    let (y, p_u, q_d, s) = solver_state(&a);
    let stretch = a.params.length / a.params.l_star;
    let mut yx = y.clone();
    for (i, v) in yx.iter_mut().enumerate() {
        v[S] = i as f64 * w.grid.dx / stretch;
    }
    let base = Variant::sbp();
    let (_, ke, re) = segment_rows(&a, &w.grid, &yx, p_u, q_d, &s, base).unwrap();
    let (_, kl, rl) = segment_rows(&a, &w.grid, &yx, p_u, q_d, &s, Variant { lagrangian_stiffness: true, ..base }).unwrap();
    assert!((&rl - &re).amax() <= 1e-12 * re.amax(), "stent: residual {:e} of {:e}", (&rl - &re).amax(), re.amax());
    let mut s_cols = 0.0f64;
    for i in 0..=12 {
        for c in 0..4 {
            let d = (kl.column(ix(i, c)) - ke.column(ix(i, c))).amax();
            if c == S {
                s_cols = s_cols.max(d);
            } else {
                assert!(d <= 1e-6 * ke.column(ix(i, c)).amax().max(1.0), "stent: K column ({i}, {c}) {d:e}");
            }
        }
    }
    assert!(s_cols > 1e-3 * ke.amax(), "stent: the S columns do not see c(X): {s_cols:e}");
}

/// A pencil of the given M and K with no segment behind it: the eigen-solver's input alone.
fn hand_pencil(m: DMatrix<f64>, k: DMatrix<f64>, time_scale: f64) -> Pencil {
    Pencil { n: 0, m, k, time_scale, y: Vec::new(), dx: 1.0, residual: 0.0, residual_given: 0.0 }
}

/// (K + lambda M) z = 0 with M = diag(1, 1, 1, 1, 0): a rotation block in z0, z1 (lambda = 0.3 +- 5 pi i),
/// z2 and z3 real modes (lambda = -2 and 1), z4 algebraic (z4 = -z2) and fed into the row of z3. The
/// coupling is triangular, so the eigenvalues are the blocks' own.
fn five_by_five() -> Pencil {
    let b = 5.0 * PI;
    let mut k = DMatrix::zeros(5, 5);
    k[(0, 0)] = -0.3;
    k[(0, 1)] = -b;
    k[(1, 0)] = b;
    k[(1, 1)] = -0.3;
    k[(2, 2)] = 2.0;
    k[(3, 3)] = -1.0;
    k[(3, 4)] = 0.7;
    k[(4, 2)] = 1.0;
    k[(4, 4)] = 1.0;
    let m = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 1.0, 1.0, 1.0, 0.0]));
    hand_pencil(m, k, 0.5)
}

#[test]
fn the_eigen_solver_finds_the_eigenvalues_of_a_pencil_written_by_hand() {
    let p = five_by_five();
    assert_eq!(differential_columns(&p.m), vec![0, 1, 2, 3]);
    // time_scale 0.5 s: growth = Re lambda / 0.5, frequency = Im lambda / (2 pi 0.5); sorted by
    // frequency, then growth; only Im >= 0
    let want = [(-2.0, 0.0, -4.0, 0.0), (1.0, 0.0, 2.0, 0.0), (0.3, 5.0 * PI, 0.6, 5.0)];
    for sigma in [0.25, -0.7] {
        let e = eigenvalues(&p, sigma);
        assert_eq!(e.len(), 3, "sigma {sigma}: {e:?}");
        for (x, (re, im, g, f)) in e.iter().zip(want) {
            assert!((x.lambda - Complex::new(re, im)).norm() < 1e-12, "sigma {sigma}: {x:?}, want {re} + {im} i");
            assert!((x.growth_per_s - g).abs() < 1e-12 && (x.freq_hz - f).abs() < 1e-12, "sigma {sigma}: {x:?}");
        }
    }
    // the eigenvectors: (K + lambda M) z = 0 to round-off, max |z| = 1, the quotient is the eigenvalue
    let kc = p.k.map(|v| Complex::new(v, 0.0));
    let mc = p.m.map(|v| Complex::new(v, 0.0));
    for (re, im, _, _) in want {
        let lambda = Complex::new(re, im);
        let (z, lam) = eigenvector(&p, lambda * (1.0 + 1e-7));
        assert!((lam - lambda).norm() < 1e-12, "{lambda}: quotient {lam}");
        assert!((z.camax() - 1.0).abs() < 1e-15, "{lambda}: max |z| {}", z.camax());
        let res = (&kc + &mc * lambda) * &z;
        assert!(res.camax() < 1e-12, "{lambda}: residual {:e}", res.camax());
        // the algebraic row holds: z4 = -z2
        assert!((z[4] + z[2]).norm() < 1e-14, "{lambda}: {z:?}");
    }
    // z3's mode has z2 = z4 = 0; z2's mode drives z3 through z4 (row 3 at lambda = -2: -3 z3 + 0.7 z4 = 0)
    let (z, _) = eigenvector(&p, Complex::new(-2.0 * (1.0 + 1e-7), 0.0));
    assert!((z[3] / z[2] - Complex::new(-0.7 / 3.0, 0.0)).norm() < 1e-12, "{z:?}");
    let (z, _) = eigenvector(&p, Complex::new(1.0 + 1e-7, 0.0));
    assert!(z[2].norm() < 1e-14 && (z[3].norm() - 1.0).abs() < 1e-15, "{z:?}");
}

#[test]
fn unstable_keeps_the_growth_rates_above_the_tolerance() {
    let e: Vec<Eig> = [-1.0, 1e-7, 1e-6, 2e-6, 3.0]
        .iter()
        .enumerate()
        .map(|(i, &g)| Eig { lambda: Complex::new(g, i as f64), freq_hz: i as f64, growth_per_s: g })
        .collect();
    let u = unstable(&e, 1e-6);
    let g: Vec<f64> = u.iter().map(|x| x.growth_per_s).collect();
    assert_eq!(g, vec![2e-6, 3.0]);
    assert_eq!(u[1].freq_hz, 4.0);
}

#[test]
fn the_symmetry_of_a_matrix_written_by_hand() {
    // diag(w) A = [[1, 2, 0], [0, 6, 3], [2, 0, 2.5]]: antisymmetric part with entries 1, -1, 1.5 above
    // the diagonal, symmetric part [[1, 1, 1], [1, 6, 1.5], [1, 1.5, 2.5]]
    let a = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.0, 0.0, 3.0, 1.5, 4.0, 0.0, 5.0]);
    let w = DVector::from_vec(vec![1.0, 2.0, 0.5]);
    let (ratio, big, lo, hi) = symmetry(&a, &w);
    assert!((ratio - (8.5f64 / 51.75).sqrt()).abs() < 1e-15, "{ratio}");
    // the largest |antisymmetric| entry, the first in row-major order: (1, 2), not its mirror (2, 1)
    assert_eq!(big, (1, 2, 1.5));
    // lo and hi are roots of det(S - x I), below the smallest and above the largest diagonal entry
    let det = |x: f64| {
        let s = [[1.0 - x, 1.0, 1.0], [1.0, 6.0 - x, 1.5], [1.0, 1.5, 2.5 - x]];
        s[0][0] * (s[1][1] * s[2][2] - s[1][2] * s[2][1]) - s[0][1] * (s[1][0] * s[2][2] - s[1][2] * s[2][0])
            + s[0][2] * (s[1][0] * s[2][1] - s[1][1] * s[2][0])
    };
    assert!(det(lo).abs() < 1e-12 && det(hi).abs() < 1e-12, "{lo} {hi}: {:e} {:e}", det(lo), det(hi));
    assert!(lo < 1.0 && hi > 6.0 && lo > 0.0, "{lo} {hi}");
    // a symmetric matrix in its norm: ratio 0, no antisymmetric entry
    let s = DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 2.0]);
    assert_eq!(symmetry(&s, &DVector::from_vec(vec![1.0, 1.0])), (0.0, (0, 0, 0.0), 1.0, 3.0));
    assert_eq!(trapezoid_weights(4).as_slice(), &[0.5, 1.0, 1.0, 1.0, 0.5]);
    assert_eq!(trapezoid_weights(1).as_slice(), &[0.5, 0.5]);
}

#[test]
fn closure_mismatch_is_round_off_for_the_assembled_closures_only() {
    let a = artery(12, 100.0, 0.0);
    let sbp = closure_mismatch(&a, Variant::sbp()).unwrap();
    assert!((0.0..1e-12).contains(&sbp), "sbp: {sbp:e}");
    for v in [Variant::legacy(), Variant { weak_outlet: false, ..Variant::sbp() }] {
        let d = closure_mismatch(&a, v).unwrap();
        assert!(d > 1e-3, "{v:?}: {d:e}");
    }
}

/// The energy budget of every mode of the pencil between 5 and 400 Hz: (frequency in Hz, the refined
/// eigenvalue, its budget).
fn mode_budgets(p: &Pencil) -> Vec<(f64, Complex<f64>, Budget)> {
    eigenvalues(p, 0.5)
        .iter()
        .filter(|m| m.freq_hz > 5.0 && m.freq_hz < 400.0)
        .map(|m| {
            let (z, lam) = eigenvector(p, m.lambda);
            (m.freq_hz, lam, energy_budget(p, lam, &z))
        })
        .collect()
}

#[test]
fn the_energy_budget_closes_node_by_node() {
    // held ends, the scheme before issue 14: the production summed over the nodes is the growth rate
    // plus the end fluxes; the wall part summed two ways (the rates of p and a, the antisymmetric part
    // of H G) agrees; the centred inner rows produce nothing in the fluid, node by node
    let a = artery(20, 100.0, 0.0);
    let p = pencil(&a, Closure::Held, Variant::legacy()).unwrap();
    let modes = mode_budgets(&p);
    for (f, lam, b) in &modes {
        let scale = b.growth_per_s.abs().max(1e-3);
        assert!((b.growth_per_s - lam.re / p.time_scale).abs() < 1e-15 * scale);
        assert!((b.total_per_s - (b.growth_per_s + b.flux_out - b.flux_in)).abs() < 1e-9 * scale, "{b:?}");
        let wall: f64 = b.wall.iter().sum();
        let split: f64 = b.wall_split.iter().sum();
        assert!((wall - split).abs() < 1e-6 * scale, "{f:.1} Hz: wall {wall:e}, split {split:e}");
        for i in 1..20 {
            assert!(b.fluid[i].abs() < 1e-9 * scale, "{f:.1} Hz: fluid[{i}] {:e}", b.fluid[i]);
        }
        assert_eq!(b.wall.len(), 21);
    }
    assert!(modes.len() >= 5, "{} modes", modes.len());
}

#[test]
fn the_eigen_solver_drops_the_infinite_eigenvalues() {
    // z5 enters M through row 0 (a differential column) but its own row is K's alone (z5 = 0): an
    // infinite eigenvalue, nu = 1/(sigma - lambda) = 0 up to round-off. With sigma next to the
    // eigenvalue 1, the largest |nu| is 1e6 and round-off in nu is about 1e-16 of that: the filter
    // |nu| > 1e-13 max |nu| drops it, and the three finite eigenvalues stay
    let p5 = five_by_five();
    let mut m = DMatrix::zeros(6, 6);
    let mut k = DMatrix::zeros(6, 6);
    m.view_mut((0, 0), (5, 5)).copy_from(&p5.m);
    k.view_mut((0, 0), (5, 5)).copy_from(&p5.k);
    m[(0, 5)] = 1.0;
    k[(5, 5)] = 1.0;
    k[(5, 3)] = 0.3;
    let p = hand_pencil(m, k, 0.5);
    assert_eq!(differential_columns(&p.m), vec![0, 1, 2, 3, 5]);
    for sigma in [0.25, 1.0 - 1e-6, 1.0 + 1e-6] {
        let e = eigenvalues(&p, sigma);
        let l: Vec<Complex<f64>> = e.iter().map(|x| x.lambda).collect();
        assert_eq!(e.len(), 3, "sigma {sigma}: {l:?}");
        for (x, want) in l.iter().zip([Complex::new(-2.0, 0.0), Complex::new(1.0, 0.0), Complex::new(0.3, 5.0 * PI)]) {
            assert!((x - want).norm() < 1e-8, "sigma {sigma}: {x} against {want}");
        }
    }
}

#[test]
fn the_wall_operator_solves_the_wall_rows_for_the_pressure() {
    // p = G r + H r': the normal and tangential rows of every node, (K + D_t M)(p, S, r) = 0 with u = 0,
    // solved here for (p, S) by an SVD of the (p, S) columns; G > 0 and H > 0 on a uniform
    // distension (a wider or a widening wall needs more pressure), H = 0 for an elastic wall
    for eta_w in [0.0, 1e-3] {
        let a = artery(10, 100.0, eta_w);
        let p = pencil(&a, Closure::Held, Variant::sbp()).unwrap();
        let n = p.n;
        let wo = wall_operator(&p);
        assert_eq!((wo.g.shape(), wo.h.shape()), ((n + 1, n + 1), (n + 1, n + 1)));
        let mut kz = DMatrix::zeros(2 * (n + 1), 2 * (n + 1));
        let mut rhs = DVector::zeros(2 * (n + 1));
        let r: Vec<f64> = (0..=n).map(|i| 1.0 + 0.3 * (i as f64).sin()).collect();
        let rt: Vec<f64> = (0..=n).map(|i| 0.5 - 0.2 * (1.3 * i as f64).cos()).collect();
        for i in 0..=n {
            for (q, row) in [2, 3].into_iter().enumerate() {
                let rr = 2 * i + q;
                for j in 0..=n {
                    kz[(rr, j)] = p.k[(ix(i, row), ix(j, P))];
                    kz[(rr, n + 1 + j)] = p.k[(ix(i, row), ix(j, S))];
                    rhs[rr] -= p.k[(ix(i, row), ix(j, R))] * r[j] + p.m[(ix(i, row), ix(j, R))] * rt[j];
                }
            }
        }
        let z = kz.svd(true, true).solve(&rhs, 1e-14).unwrap();
        let pr = &wo.g * DVector::from_vec(r) + &wo.h * DVector::from_vec(rt);
        let d = (pr - z.rows(0, n + 1)).amax();
        assert!(d < 1e-10 * z.amax(), "eta_w {eta_w}: {d:e} of {:e}", z.amax());
        let ones = DVector::from_element(n + 1, 1.0);
        let (g1, h1) = (&wo.g * &ones, &wo.h * &ones);
        for i in 1..n {
            assert!(g1[i] > 0.0, "eta_w {eta_w}: (G 1)_{i} = {:e}", g1[i]);
            if eta_w > 0.0 {
                assert!(h1[i] > 0.0, "(H 1)_{i} = {:e}", h1[i]);
            } else {
                assert_eq!(wo.h.amax(), 0.0);
            }
        }
    }
}

#[test]
fn the_energy_budget_of_lumped_ends_counts_the_end_fluxes() {
    // with the linearised 0D ends the fluxes through x = 0 and x = L are not zero: the production
    // summed over the nodes is the growth rate plus what flows out minus what flows in, and it is
    // the wall part plus the fluid part
    let a = artery(20, 100.0, 0.0);
    let p = pencil(&a, Closure::Lumped(Lumped::default()), Variant::sbp()).unwrap();
    let modes = mode_budgets(&p);
    let mut inflow = 0.0f64;
    for (f, _, b) in &modes {
        let scale = b.growth_per_s.abs().max(1e-3);
        assert!(b.flux_out.abs() > 1e-3 * scale, "{f:.1} Hz: {b:?}");
        inflow = inflow.max(b.flux_in.abs() / scale);
        assert!((b.total_per_s - (b.growth_per_s + b.flux_out - b.flux_in)).abs() < 1e-9 * scale.max(b.flux_in.abs()));
        let parts: f64 = b.wall.iter().chain(&b.fluid).sum();
        assert!((parts - b.total_per_s).abs() < 1e-9 * scale.max(b.total_per_s.abs()), "{f:.1} Hz: {parts:e} {b:?}");
        // no wall split without held ends
        assert_eq!(b.wall_split, [0.0; 3]);
    }
    assert!(modes.len() >= 5 && inflow > 1e-2, "{} modes, largest inflow {inflow:e} of the growth rate", modes.len());
}

/// A held-end pencil of n = 6 whose wall rows are p_i = sum_j G_ij r_j and S_i = 0, with
/// G = 2 I + (c / w_a) e_a e_b^T: the antisymmetric part of H G (H = dx diag(w)) is the pair (a, b)
/// alone.
fn pair_pencil(a: usize, b: usize, c: f64) -> (Pencil, DMatrix<f64>) {
    let n = 6;
    let w = trapezoid_weights(n);
    let mut g = DMatrix::identity(n + 1, n + 1) * 2.0;
    g[(a, b)] += c / w[a];
    let nt = 4 * (n + 1);
    let mut k = DMatrix::identity(nt, nt);
    for i in 0..=n {
        for j in 0..=n {
            k[(ix(i, 2), ix(j, R))] = -g[(i, j)];
        }
        k[(ix(i, 2), ix(i, P))] = 1.0;
    }
    let y = vec![Vector4::new(0.1, 1.0, 1.0, 0.0); n + 1];
    let p = Pencil { n, m: DMatrix::zeros(nt, nt), k, time_scale: 0.5, y, dx: 0.2, residual: 0.0, residual_given: 0.0 };
    (p, g)
}

#[test]
fn the_wall_production_is_split_by_the_ends_its_entries_touch() {
    // a mode with p = G r (the wall rows hold), r of varying phase: the wall production sums to the
    // same in both forms, and all of it goes to the part the pair (a, b) belongs to: touching nodes
    // 0-1, touching n-1..n, both (half each), neither
    let n = 6;
    let lambda = Complex::new(0.05, 3.0);
    for ((a, b), want) in [
        ((0, 3), [1.0, 0.0, 0.0]),
        ((3, 1), [1.0, 0.0, 0.0]),
        ((3, 5), [0.0, 1.0, 0.0]),
        ((6, 2), [0.0, 1.0, 0.0]),
        ((1, 5), [0.5, 0.5, 0.0]),
        ((0, 6), [0.5, 0.5, 0.0]),
        ((2, 4), [0.0, 0.0, 1.0]),
    ] {
        let (p, g) = pair_pencil(a, b, 0.7);
        assert_eq!(wall_operator(&p).g, g);
        let mut z = DVector::from_element(4 * (n + 1), Complex::new(0.0, 0.0));
        for i in 0..=n {
            z[ix(i, R)] = Complex::from_polar(1.0 + 0.1 * i as f64, 0.9 * i as f64);
            z[ix(i, U)] = Complex::new(0.2, -0.1 * i as f64);
        }
        for i in 0..=n {
            z[ix(i, P)] = (0..=n).map(|j| z[ix(j, R)] * g[(i, j)]).sum();
        }
        let bud = energy_budget(&p, lambda, &z);
        let wall: f64 = bud.wall.iter().sum();
        assert!(wall.abs() > 1e-3, "({a}, {b}): {wall:e}");
        for (k, f) in want.iter().enumerate() {
            assert!((bud.wall_split[k] - f * wall).abs() < 1e-12 * wall.abs(), "({a}, {b}): split {:?} of {wall:e}", bud.wall_split);
        }
    }
}

#[test]
fn closure_mismatch_is_the_largest_difference_of_the_rows() {
    // at a state that is not steady (every residual nonzero), against the rows the test assembles:
    // the variant's rows (segment_rows, with S as given) minus discrete::assemble's
    let mut a = artery(12, 100.0, 0.0);
    for i in 0..=12 {
        a.p[i] *= 1.0 + 1e-2 * (i as f64).sin();
        a.r[i] *= 1.0 + 1e-2 * (0.7 * i as f64).cos();
        a.u[i] *= 1.0 + 5e-2 * (0.3 * i as f64).cos();
    }
    // an outflow far from the state's own: the strong outlet row's residual pi R_n^2 u_n - Q_d is then
    // the largest entry a variant changes (p_u enters only the inlet row p_0 + h(u_0) = p_u, which no
    // variant rewrites)
    a.q_d_applied *= 100.0;
    let w = a.build_work();
    let (y, p_u, q_d, s) = solver_state(&a);
    let (m0, k0, r0) = assembled(&w.grid, &y, p_u, q_d).unwrap();
    assert!(r0.amax() > 1e-6);
    for v in variants() {
        let (m1, k1, r1) = segment_rows(&a, &w.grid, &y, p_u, q_d, &s, v).unwrap();
        let want = (&m1 - &m0).amax().max((&k1 - &k0).amax()).max((&r1 - &r0).amax());
        let got = closure_mismatch(&a, v).unwrap();
        assert_eq!(got, want, "{v:?}");
        if v == Variant::sbp() {
            assert!(got < 1e-12, "{got:e}");
        }
    }
}
