//! The static equilibrium of the segment ([`Artery::equilibrate`]): the paper's initialisation.

use std::f64::consts::PI;

use nalgebra::Vector4;

use super::discrete::{self, Mode};
use super::newton::NewtonOptions;
use super::{Artery, ArteryError, Work, check_input, physics};

/// Newton options of the static solves: a fresh Jacobian whenever a step is not accepted at once.
const VISCOUS: NewtonOptions = NewtonOptions { max_evals: 30, tol: 1e-11, reuse: false };
const CONTINUATION: NewtonOptions = NewtonOptions { max_evals: 25, tol: 1e-11, reuse: false };

/// The continuation's step (a fraction of the way to the target): 1/8 at first, at most 1/4.
const FIRST_CONTINUATION_STEP: f64 = 0.125;
const MAX_CONTINUATION_STEP: f64 = 0.25;
/// The continuation stalls when its step falls below this.
const MIN_CONTINUATION_STEP: f64 = 1e-5;

/// The continuation's next step after a solve: grown by 1.5 (up to [`MAX_CONTINUATION_STEP`]) after
/// an easy one (`Some(evals)`, at most 5 residual evaluations), kept after a harder one, halved
/// after a failure (`None`).
fn continuation_step(ds: f64, evals: Option<usize>) -> f64 {
    match evals {
        Some(e) if e <= 5 => (ds * 1.5).min(MAX_CONTINUATION_STEP),
        Some(_) => ds,
        None => ds * 0.5,
    }
}

/// The wall length L* of the prestretch continuation at s in [0, 1], from L (s = 0) to the target.
fn prestretch_at(l_len: f64, l_target: f64, s: f64) -> f64 {
    l_len + s * (l_target - l_len)
}

/// The predictor of a prestretch step: S scaled so that the wall ends at `l_star` (its shape kept).
fn stretch_axially(y: &mut [Vector4<f64>], l_star: f64) {
    let end = y[y.len() - 1][3];
    for yi in y.iter_mut() {
        yi[3] = yi[3] * l_star / end;
    }
}

impl Artery {
    /// Static equilibrium for the inputs `p_u` (Pa) and `q_d` (m^3/s), the paper's initialisation.
    /// Unstented inviscid wall: the uniform Laplace radius for p_u (scalar root of R p = T2 with
    /// lambda1 = L/L*), u = Q_d/(pi R^2), S = x L*/L (an exact steady state of the discrete equations).
    /// Otherwise (stent or mu > 0): Newton on the static equations, by continuation from the
    /// unstressed state: first the axial prestretch from L* = L to the given L* at p = 0, then the
    /// pressure (and flow) from 0 to the inputs. Resets the BDF history (next step is BDF1), the
    /// inflow integral and the reference volume. Time is unchanged.
    pub fn equilibrate(&mut self, p_u: f64, q_d: f64) -> Result<(), ArteryError> {
        check_input("p_u", p_u)?;
        check_input("Q_d", q_d)?;
        let mut work = self.take_work();
        let res = self.static_state(&mut work, p_u, q_d);
        let out = match res {
            Ok(()) => {
                self.store_solver(&work.y);
                // steady state: the flux is uniform, Q_u = pi R_0^2 u_0 = Q_d
                self.q_u = PI * self.r[0] * self.r[0] * self.u[0];
                // the inputs the next step's ramp starts from: with a flow inlet the inlet's input is
                // the inflow, which the static state carries through (Q_in = Q_d)
                self.p_u_applied = if self.params.inlet == super::InletCondition::Flow { q_d } else { p_u };
                self.q_d_applied = q_d;
                self.q_out = q_d;
                // the outlet Windkessel in its steady state for the through-flow: p_c = p_n - R1 Q_d
                let pn = self.p[self.params.n_cells];
                let pc = if self.params.wk_r2 == 0.0 { self.params.wk_p_out } else { pn - self.params.wk_r1 * q_d };
                self.wk_pc = [pc, pc];
                self.prev = None;
                self.prev2 = None;
                self.prev_h = None;
                self.last_h = None;
                self.h_next = None;
                self.inflow = 0.0;
                self.inflow_prev = 0.0;
                self.volume_ref = self.volume();
                Ok(())
            }
            Err(message) => {
                work.grid.l_star = self.params.wall_length() / self.scales.length;
                Err(ArteryError::Solver { time: self.time, message: format!("equilibrate(p_u = {p_u} Pa, Q_d = {q_d} m^3/s): {message}") })
            }
        };
        self.work = Some(work);
        out
    }

    /// The static state into `work.y`: uniform when the wall is (viscous through-flow by Newton from
    /// there), else by continuation.
    fn static_state(&mut self, work: &mut Work, p_u: f64, q_d: f64) -> Result<(), String> {
        if self.params.stent_delta() == 0.0 {
            self.uniform_state(work, p_u, q_d)?;
            if self.params.mu == 0.0 {
                return Ok(());
            }
            // viscous through-flow: Newton from the uniform state
            let mode = Mode::Steady { p_u: p_u / self.scales.pressure, q_d: q_d / self.scales.flow };
            let mut y = work.y.clone();
            match work.newton.solve(&work.grid, mode, &mut y, &VISCOUS) {
                Ok(c) => {
                    self.stats.record_static_newton(&c);
                    work.y = y;
                    return Ok(());
                }
                // fall back to the continuation; the failed attempt counts its factorisations only
                Err(f) => self.stats.jacobians += f.count.factorisations,
            }
        }
        self.continuation(work, p_u, q_d)
    }

    /// The uniform Laplace state of an unstented wall (exact steady state of the inviscid discrete
    /// equations): p_u is the total pressure of the inflow, so p = p_u - rho u^2/2 with u = Q_d/(pi R^2)
    /// (a fixed point; the dynamic head is ~1e-3 of p, so it contracts at once).
    fn uniform_state(&self, work: &mut Work, p_u: f64, q_d: f64) -> Result<(), String> {
        let (sc, pr) = (&self.scales, &self.params);
        let n = pr.n_cells;
        if let discrete::Wall::Tube { k, rd, pd } = work.grid.wall {
            // the tube law p = pd + k (R - rd): R = rd + (p - pd)/k, p = p_u - u^2/2 (fixed point)
            let pt = p_u / sc.pressure;
            // R for the flow velocity u (the start: u = 0)
            let radius = |u: f64| rd + (pt - discrete::inlet_head(u).0 - pd) / k;
            let mut r = radius(0.0);
            let mut u = 0.0;
            for _ in 0..100 {
                if !(r > 0.0) {
                    return Err(format!("the tube collapses: the tube law gives no positive radius at p_u = {p_u} Pa"));
                }
                u = q_d / sc.flow / (PI * r * r);
                let rn = radius(u);
                let done = (rn - r).abs() <= 1e-15 * r;
                r = rn;
                if done {
                    break;
                }
            }
            let p = pd + k * (r - rd);
            let dx = work.grid.dx;
            for i in 0..=n {
                work.y[i] = Vector4::new(u, p, r, i as f64 * dx);
            }
            return Ok(());
        }
        let mat = pr.material();
        let l1 = pr.length / pr.l_star;
        let pt = p_u / sc.pressure;
        let mut l2 = physics::laplace_stretch(pt, l1, 1.0, &mat)
            .ok_or_else(|| format!("the wall collapses: no positive radius satisfies Laplace's law R p = T2 at p_u = {p_u} Pa"))?;
        // the flow velocity and static pressure for the stretch l2
        let flow = |l2: f64| {
            let u = q_d / sc.flow / (PI * l2 * l2);
            (u, pt - discrete::inlet_head(u).0)
        };
        let (mut u, mut p) = flow(l2);
        for _ in 0..100 {
            let l2n = physics::laplace_stretch(p, l1, 1.0, &mat).ok_or_else(|| {
                format!(
                    "the wall collapses: no positive radius satisfies Laplace's law R p = T2 at p = {} Pa (p_u = {p_u} Pa minus the dynamic head)",
                    p * sc.pressure
                )
            })?;
            let done = (l2n - l2).abs() <= 1e-15 * l2;
            l2 = l2n;
            (u, p) = flow(l2);
            if done {
                break;
            }
        }
        let ls = pr.l_star / sc.length;
        for i in 0..=n {
            work.y[i] = Vector4::new(u, p, l2, ls * i as f64 / n as f64);
        }
        Ok(())
    }

    /// Continuation from the unstressed state (uniform for any stiffness profile when L* = L): phase 0
    /// the axial prestretch from L* = L to the given L* at p = 0, phase 1 the pressure and flow from 0 to
    /// the inputs, with an adaptive continuation step.
    fn continuation(&mut self, work: &mut Work, p_u: f64, q_d: f64) -> Result<(), String> {
        let sc = self.scales;
        let n = self.params.n_cells;
        let dx = work.grid.dx;
        let l_target = self.params.wall_length() / sc.length;
        let l_len = self.params.length / sc.length;
        for i in 0..=n {
            work.y[i] = Vector4::new(0.0, 0.0, 1.0, i as f64 * dx);
        }
        let (pt, qt) = (p_u / sc.pressure, q_d / sc.flow);
        for phase in 0..2 {
            if phase == 0 && l_target == l_len {
                continue;
            }
            let mut s: f64 = 0.0;
            let mut ds = FIRST_CONTINUATION_STEP;
            while s < 1.0 {
                let s_new = (s + ds).min(1.0);
                let (pp, qq) = if phase == 0 { (0.0, 0.0) } else { (s_new * pt, s_new * qt) };
                work.grid.l_star = if phase == 0 { prestretch_at(l_len, l_target, s_new) } else { l_target };
                let mode = Mode::Steady { p_u: pp, q_d: qq };
                let mut y = work.y.clone();
                if phase == 0 {
                    stretch_axially(&mut y, work.grid.l_star);
                }
                y[0][1] = pp;
                match work.newton.solve(&work.grid, mode, &mut y, &CONTINUATION) {
                    Ok(c) => {
                        self.stats.record_static_newton(&c);
                        work.y = y;
                        s = s_new;
                        ds = continuation_step(ds, Some(c.evals));
                    }
                    Err(f) => {
                        self.stats.record_static_newton(&f.count);
                        ds = continuation_step(ds, None);
                        if ds < MIN_CONTINUATION_STEP {
                            return Err(format!(
                                "static continuation stalled at {} = {:.6} of the target: {}",
                                if phase == 0 { "prestretch" } else { "pressure" },
                                s,
                                f.message
                            ));
                        }
                    }
                }
            }
        }
        work.grid.l_star = l_target;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    //! The static states checked against the discrete steady equations themselves (their residual,
    //! assembled by `discrete`, not by the code under test), and against what a steady state must
    //! carry: a uniform flux Q_d, the inlet's total pressure p_u, the wall's ends.
    use super::*;
    use crate::artery::numerics::BlockTridiag;
    use crate::artery::{ArteryParams, OutletCondition, WallLaw};
    use crate::units::MMHG;

    const P_U: f64 = 95.0 * MMHG;
    const Q_D: f64 = 1e-4;

    fn params() -> ArteryParams {
        ArteryParams { n_cells: 32, ..Default::default() }
    }

    fn stented(l_star_ratio: f64) -> ArteryParams {
        let p = params();
        ArteryParams { c_s: 3.0 * p.c0, l_star: p.length / l_star_ratio, ..p }
    }

    /// The max-norm of the steady residual F(y) of the segment's state (solver units).
    fn steady_residual(a: &Artery, p_u: f64, q_d: f64) -> f64 {
        let w = a.work.as_ref().unwrap();
        let mut sys = BlockTridiag::new(w.y.len());
        let mode = Mode::Steady { p_u: p_u / a.scales.pressure, q_d: q_d / a.scales.flow };
        discrete::assemble(&w.grid, mode, &w.y, &mut sys, &mut Vec::new(), false).unwrap();
        sys.rhs.iter().map(|r| r.abs().max()).fold(0.0, f64::max)
    }

    #[test]
    fn static_states_are_roots_of_the_steady_equations() {
        let cases = [
            ("unstented, inviscid (the uniform Laplace state)", params()),
            ("unstented, inviscid, prestretched L/L* = 1.2", ArteryParams { l_star: 0.08 / 1.2, ..params() }),
            ("unstented, viscous (Newton from the uniform state)", ArteryParams { mu: 3.5e-3, ..params() }),
            ("stented, L* = L (continuation in pressure)", stented(1.0)),
            ("stented, L/L* = 1.2 (continuation in prestretch, then pressure)", stented(1.2)),
            ("stented, viscous", ArteryParams { mu: 3.5e-3, ..stented(1.2) }),
            ("tube law, inviscid (uniform)", ArteryParams { wall_law: WallLaw::Tube, ..params() }),
            ("tube law, viscous", ArteryParams { wall_law: WallLaw::Tube, mu: 3.5e-3, ..params() }),
            ("tube law, P_d = 10 kPa", ArteryParams { wall_law: WallLaw::Tube, p_dia: 1e4, ..params() }),
        ];
        for (what, prm) in cases {
            let mut a = Artery::new(prm.clone()).unwrap();
            a.equilibrate(P_U, Q_D).unwrap_or_else(|e| panic!("{what}: {e}"));
            let res = steady_residual(&a, P_U, Q_D);
            eprintln!("{what}: steady residual {res:e}");
            assert!(res < 1e-9, "{what}: steady residual {res:e}");
            let n = prm.n_cells;
            for i in 0..=n {
                let q = PI * a.r[i] * a.r[i] * a.u[i];
                assert!((q - Q_D).abs() <= 1e-9 * Q_D, "{what}: flux {q:e} at node {i}");
            }
            assert!((a.q_u - Q_D).abs() <= 1e-9 * Q_D, "{what}: Q_u {}", a.q_u);
            let head = 0.5 * prm.rho * a.u[0] * a.u[0];
            assert!((a.p[0] + head - P_U).abs() <= 1e-9 * P_U, "{what}: total inlet pressure {}", a.p[0] + head);
            assert_eq!(a.s[0], 0.0, "{what}");
            assert!((a.s[n] - prm.wall_length()).abs() <= 1e-12 * prm.wall_length(), "{what}: S(L) = {}", a.s[n]);
        }
    }

    /// The outlet Windkessel starts in its steady state for the through-flow: its capacitor at
    /// p_c = p_n - R1 Q_d, so that R1 carries Q_d (and with R2 = 0 the capacitor sits at p_out).
    #[test]
    fn the_outlet_windkessel_starts_with_r1_carrying_the_through_flow() {
        let wk =
            |r2: f64| ArteryParams { outlet: OutletCondition::Windkessel, wk_r1: 2e7, wk_c: 1e-8, wk_r2: r2, wk_p_out: 700.0, ..params() };
        let mut a = Artery::new(wk(1.5e8)).unwrap();
        a.equilibrate(P_U, Q_D).unwrap();
        let pn = a.p[32];
        assert!(((pn - a.wk_pc[0]) / 2e7 - Q_D).abs() <= 1e-12 * Q_D, "R1 carries {:e}", (pn - a.wk_pc[0]) / 2e7);
        assert_eq!(a.wk_pc[0], a.wk_pc[1]);
        assert_eq!(a.q_out, Q_D);
        let mut a = Artery::new(wk(0.0)).unwrap();
        a.equilibrate(P_U, Q_D).unwrap();
        assert_eq!(a.wk_pc, [700.0, 700.0]);
    }

    /// A failed equilibrate names the problem and leaves the segment as it was: the next steps are
    /// those of a segment that never saw the call (to 1e-12: the failed solves leave other kept
    /// factors and rates behind, which change the next Newton iterates within the tolerance).
    #[test]
    fn a_failed_equilibrate_leaves_the_segment_as_it_was() {
        for (what, prm, bad, expected) in [
            ("stented", stented(1.2), -3e4, "static continuation stalled at pressure"),
            ("unstented", params(), -3e4, "the wall collapses"),
            ("tube law", ArteryParams { wall_law: WallLaw::Tube, ..params() }, -1e6, "the tube collapses"),
        ] {
            let mut a = Artery::new(prm.clone()).unwrap();
            a.equilibrate(P_U, Q_D).unwrap();
            let mut twin = a.clone();
            let e = a.equilibrate(bad, Q_D).unwrap_err().to_string();
            assert!(e.contains(&format!("equilibrate(p_u = {bad} Pa")) && e.contains(expected), "{what}: {e}");
            for k in 1..=5 {
                let p_u = P_U + 500.0 * k as f64;
                a.advance(1e-3, p_u, Q_D).unwrap();
                twin.advance(1e-3, p_u, Q_D).unwrap();
            }
            let d = a.p.iter().zip(&twin.p).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            assert!(d <= 1e-12 * P_U, "{what}: pressures differ by {d:e} Pa after the failed call");
            let d = a.s.iter().zip(&twin.s).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            assert!(d <= 1e-12 * prm.length, "{what}: S differs by {d:e} m");
        }
    }

    /// The continuation's prestretch phase is what makes a stiff, sharp stent under a strong
    /// prestretch reachable: c_s = 10 c0, sigma = 2 mm, L/L* = 2, twice the mean pressure, n = 200.
    /// Started at the full prestretch (pressure continuation only), Newton fails at the first
    /// pressure step (measured: "stalled at pressure = 0.000000"); with it, the state is a root.
    #[test]
    fn the_prestretch_continuation_reaches_a_strongly_prestretched_stent() {
        let a = equilibrated_sharp_stent(200, 2.0);
        assert!((a.s[200] - 0.04).abs() <= 1e-12, "S(L) = {}", a.s[200]);
    }

    /// A stiff, sharp stent (c_s = 10 c0, sigma = 2 mm) of n cells at L/L* = `l_ratio`, equilibrated
    /// at twice the mean pressure, whose state is checked to be a root of the steady equations.
    fn equilibrated_sharp_stent(n: usize, l_ratio: f64) -> Artery {
        let p = ArteryParams { n_cells: n, sigma: 0.002, ..params() };
        let prm = ArteryParams { c_s: 10.0 * p.c0, l_star: p.length / l_ratio, ..p };
        let mut a = Artery::new(prm).unwrap();
        a.equilibrate(2.0 * P_U, Q_D).unwrap();
        let res = steady_residual(&a, 2.0 * P_U, Q_D);
        assert!(res < 1e-9, "steady residual {res:e}");
        a
    }

    /// A viscous through-flow of an unstented wall is one Newton solve from the uniform state, and
    /// costs that solve. Where that solve fails it falls back to the continuation, and the
    /// statistics count the failed attempt's factorisations (mu = 0.35 Pa s, 1 l/s: the viscous
    /// pressure drop leaves no steady state, so the continuation fails too). The expected counts are
    /// those of the solves made here one by one.
    #[test]
    fn a_failed_viscous_solve_falls_back_to_the_continuation_and_is_counted() {
        // a viscous through-flow that Newton reaches from the uniform state: that solve is the cost
        let prm = ArteryParams { mu: 3.5e-3, ..params() };
        let mut a = Artery::new(prm.clone()).unwrap();
        a.equilibrate(P_U, 5e-4).unwrap();
        let mut b = Artery::new(prm).unwrap();
        let mut work = b.take_work();
        b.uniform_state(&mut work, P_U, 5e-4).unwrap();
        let mode = Mode::Steady { p_u: P_U / b.scales.pressure, q_d: 5e-4 / b.scales.flow };
        let direct = work.newton.solve(&work.grid, mode, &mut work.y, &VISCOUS).unwrap();
        assert_eq!((a.stats.static_iterations, a.stats.jacobians), (direct.evals as u64, direct.factorisations));
        // one that it does not reach
        let prm = ArteryParams { mu: 0.35, ..params() };
        let (p_u, q_d) = (P_U, 1e-3);
        let mut a = Artery::new(prm.clone()).unwrap();
        let e = a.equilibrate(p_u, q_d).unwrap_err().to_string();
        assert!(e.contains("static continuation stalled at pressure"), "{e}");
        // the Newton solve from the uniform state, alone
        let mut b = Artery::new(prm.clone()).unwrap();
        let mut work = b.take_work();
        b.uniform_state(&mut work, p_u, q_d).unwrap();
        let mode = Mode::Steady { p_u: p_u / b.scales.pressure, q_d: q_d / b.scales.flow };
        let mut y = work.y.clone();
        let viscous = work.newton.solve(&work.grid, mode, &mut y, &VISCOUS).unwrap_err().count;
        assert!(viscous.factorisations >= 1);
        // the continuation, alone
        let mut c = Artery::new(prm).unwrap();
        let mut work = c.take_work();
        assert!(c.continuation(&mut work, p_u, q_d).is_err());
        assert_eq!(a.stats.jacobians, viscous.factorisations + c.stats.jacobians);
        assert_eq!(a.stats.static_iterations, c.stats.static_iterations, "the failed attempt counts its factorisations only");
    }

    /// The continuation's step rule, exactly: grown by 1.5 after a solve of at most 5 evaluations
    /// (up to 1/4), kept after a harder one, halved after a failure; the continuation stalls below
    /// 1e-5, which 1/8 reaches after 14 halvings.
    #[test]
    fn the_continuation_step_grows_after_easy_solves_and_halves_after_failures() {
        assert_eq!(continuation_step(0.125, Some(5)), 0.1875);
        assert_eq!(continuation_step(0.125, Some(1)), 0.1875);
        assert_eq!(continuation_step(0.125, Some(6)), 0.125);
        assert_eq!(continuation_step(0.2, Some(4)), 0.25);
        assert_eq!(continuation_step(0.25, Some(2)), 0.25);
        assert_eq!(continuation_step(0.125, None), 0.0625);
        let mut ds = FIRST_CONTINUATION_STEP;
        let mut halvings = 0;
        while ds >= MIN_CONTINUATION_STEP {
            ds = continuation_step(ds, None);
            halvings += 1;
        }
        assert_eq!(halvings, 14);
    }

    /// A continuation step that Newton cannot take is halved and retried: c_s = 10 c0, sigma = 2 mm,
    /// L/L* = 1.2, twice the mean pressure, n = 100 (measured: the step from 3/4 of the pressure
    /// fails three times, at 1/8, 1/16 and 1/32), and the state reached is a root.
    #[test]
    fn a_failed_continuation_step_is_halved_and_retried() {
        equilibrated_sharp_stent(100, 1.2);
    }

    /// The prestretch continuation's path and predictor: L* goes linearly from L to the target, and
    /// each step starts from the last state with S scaled to the new L* (the rest kept).
    #[test]
    fn the_prestretch_path_is_linear_and_its_predictor_scales_s() {
        assert_eq!(prestretch_at(10.0, 8.0, 0.0), 10.0);
        assert_eq!(prestretch_at(10.0, 8.0, 0.25), 9.5);
        assert_eq!(prestretch_at(10.0, 8.0, 1.0), 8.0);
        let mut y: Vec<Vector4<f64>> = (0..=4).map(|i| Vector4::new(0.1 * i as f64, 2.0, 1.1, 2.5 * i as f64)).collect();
        let before = y.clone();
        stretch_axially(&mut y, 8.0);
        for (a, b) in y.iter().zip(&before) {
            assert_eq!((a[0], a[1], a[2]), (b[0], b[1], b[2]));
            assert!((a[3] - b[3] * 0.8).abs() <= 1e-15 * b[3].max(1.0), "{} vs {}", a[3], b[3] * 0.8);
        }
        assert_eq!(y[4][3], 8.0);
    }

    /// With the predictor, the prestretch phase of an unstented wall (L/L* = 1.2, at p = 0, by the
    /// continuation itself) is easy: every solve in at most 5 evaluations, so the step grows each
    /// time (1/8, 3/16, 1/4, 1/4, the rest: 5 steps), and the pressure phase at p = 0 is 5 steps of
    /// one evaluation: at most 30 in all (measured 25; 31 without the predictor).
    #[test]
    fn the_prestretch_phase_of_a_uniform_wall_takes_easy_steps() {
        let mut a = Artery::new(ArteryParams { l_star: 0.08 / 1.2, ..params() }).unwrap();
        let mut work = a.take_work();
        a.continuation(&mut work, 0.0, 0.0).unwrap();
        assert!(a.stats.static_iterations <= 30, "{} residual evaluations", a.stats.static_iterations);
        assert!((work.y[32][3] - 0.08 / 1.2 / a.scales.length).abs() <= 1e-12);
    }
}
