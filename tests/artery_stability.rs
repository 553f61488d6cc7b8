//! Linear stability of the semi-discrete segment (issue 14, docs/stability.md, tool
//! `artery::stability`, table printer `examples/eigen.rs`). Unstented default wall at 95 mmHg, n = 50
//! and 100 (each case well under a second in release).
//!
//! Before the fix (`Variant::legacy()`, the scheme as it was: Laplace end rows, box inlet momentum,
//! linear-profile half cells): with a mean flow every standing wave of the segment grows, converged in
//! n, and the energy enters through the Laplace end rows; without mean flow it is neutral; with
//! eta_w > 0 the spurious (odd-even) branch grows even without flow. After the fix (the closures now
//! assembled): neutral with held ends, damped with eta_w > 0, and with the lumped ends no growth in
//! the physical band.
use artery_cosim::artery::stability::{self, Closure, Eig, Lumped, Variant};
use artery_cosim::artery::{Artery, ArteryParams};

use artery_cosim::units::MMHG;

fn artery(n: usize, q_ml: f64, eta_w: f64) -> Artery {
    let mut a = Artery::new(ArteryParams { n_cells: n, eta_w, ..Default::default() }).unwrap();
    a.equilibrate(95.0 * MMHG, q_ml * 1e-6).unwrap();
    a
}

fn spectrum(n: usize, q_ml: f64, eta_w: f64, closure: Closure, variant: Variant) -> Vec<Eig> {
    let a = artery(n, q_ml, eta_w);
    let p = stability::pencil(&a, closure, variant).unwrap();
    assert!(p.residual < 1e-11, "not a steady state: {:e}", p.residual);
    stability::eigenvalues(&p, 0.5)
}

fn max_re(e: &[Eig]) -> f64 {
    e.iter().map(|e| e.growth_per_s).fold(f64::NEG_INFINITY, f64::max)
}

/// the eigenvalue nearest to `f` Hz
fn near(e: &[Eig], f: f64) -> Eig {
    *e.iter().min_by(|a, b| (a.freq_hz - f).abs().partial_cmp(&(b.freq_hz - f).abs()).unwrap()).unwrap()
}

fn lumped() -> Closure {
    Closure::Lumped(Lumped::default())
}

#[test]
fn tool_rows_match_assemble_and_zero_flow_spectrum_matches_wave_speed() {
    let a = artery(50, 100.0, 1e-3);
    assert!(stability::closure_mismatch(&a, Variant::sbp()).unwrap() < 1e-12);
    // no mean flow: neutral, standing quarter waves in 8 cm at the long-wave speed with the curvature
    // correction (modes 2-4; the first is stiffened by the axial constraint int S' = L*)
    for v in [Variant::legacy(), Variant::sbp()] {
        let e = spectrum(100, 0.0, 0.0, Closure::Held, v);
        assert!(max_re(&e).abs() < 1e-6, "{v:?}: max Re {:e}", max_re(&e));
        let prm = ArteryParams::default();
        let p0 = artery(100, 0.0, 0.0).p()[0];
        let (c, t1) = prm.laplace_wave_speed(p0).unwrap();
        let r0 = prm.laplace_radius(p0).unwrap();
        for j in 2..=4 {
            let k = (2 * j - 1) as f64 * std::f64::consts::PI / (2.0 * prm.length);
            let f = (c * c * k * k + t1 * r0 / (2.0 * prm.rho) * k.powi(4)).sqrt() / (2.0 * std::f64::consts::PI);
            let m = near(&e, f);
            assert!((m.freq_hz - f).abs() < 0.01 * f, "mode {j}: {} Hz vs {f} Hz", m.freq_hz);
        }
        let m1 = near(&e, 15.7);
        assert!((m1.freq_hz - 15.73).abs() < 0.05, "first mode {}", m1.freq_hz);
    }
}

#[test]
fn before_the_fix_every_standing_wave_grows_with_mean_flow() {
    // held ends (p_u, Q_d prescribed), Q = 100 ml/s
    let e100 = spectrum(100, 100.0, 0.0, Closure::Held, Variant::legacy());
    let un: Vec<_> = stability::unstable(&e100, 1e-6);
    assert_eq!(un.len(), 48, "unstable eigenvalues, n = 100");
    assert!(max_re(&e100) > 3.0 && max_re(&e100) < 5.0);
    // the physical standing waves, converged in n: (Hz, 1/s) at n = 100; n = 50 within 15 %
    let e50 = spectrum(50, 100.0, 0.0, Closure::Held, Variant::legacy());
    for (f, g) in [(15.70, 2.82e-3), (44.59, 2.49e-2), (74.51, 5.57e-2), (105.35, 0.119)] {
        for (e, tol) in [(&e100, 0.02), (&e50, 0.25)] {
            let m = near(e, f);
            assert!((m.freq_hz - f).abs() < 0.02 * f, "{} vs {f}", m.freq_hz);
            assert!((m.growth_per_s - g).abs() < tol * g, "{f} Hz: growth {} vs {g}", m.growth_per_s);
        }
    }
    // the growth scales with the mean flow: about linear in Q for the first modes
    let e50q = spectrum(100, 50.0, 0.0, Closure::Held, Variant::legacy());
    let r = near(&e50q, 44.6).growth_per_s / near(&e100, 44.6).growth_per_s;
    assert!(r > 0.4 && r < 0.6, "growth ratio 50/100 ml/s: {r}");
    // closed by the linearised 0D side: still growing in the band of the issue (100-800 Hz)
    let el = spectrum(100, 100.0, 0.0, lumped(), Variant::legacy());
    let unl = stability::unstable(&el, 1e-6);
    assert_eq!(unl.len(), 43);
    assert!(unl.iter().filter(|e| e.freq_hz > 100.0 && e.freq_hz < 800.0).count() == 13);
    let m = near(&el, 243.2);
    assert!(m.growth_per_s > 0.3 && m.growth_per_s < 0.4, "{m:?}");
}

#[test]
fn before_the_fix_the_energy_enters_at_the_laplace_end_rows() {
    let a = artery(100, 100.0, 0.0);
    let p = stability::pencil(&a, Closure::Held, Variant::legacy()).unwrap();
    // the wall operator p = G r is not symmetric in the trapezoid norm, only in the end rows/columns
    let wo = stability::wall_operator(&p);
    let (ratio, (i, j, _), _, _) = stability::symmetry(&wo.g, &stability::trapezoid_weights(100));
    assert!(ratio > 1e-2);
    assert!(i.min(j) <= 1 || i.max(j) >= 99, "largest antisymmetric entry ({i}, {j})");
    let e = stability::eigenvalues(&p, 0.5);
    for f in [15.7, 105.35] {
        let m = near(&e, f);
        let (z, lam) = stability::eigenvector(&p, m.lambda);
        let b = stability::energy_budget(&p, lam, &z);
        // the budget closes: production summed over the nodes = growth rate
        assert!((b.total_per_s - b.growth_per_s).abs() < 1e-6 * b.growth_per_s.abs().max(1e-3));
        let wall: f64 = b.wall.iter().sum();
        let fluid: f64 = b.fluid.iter().sum();
        // the wall part dominates (the fluid end rows a few % at n = 100), it comes from the end rows only,
        // and the outlet end feeds it
        assert!(wall > 0.9 * b.growth_per_s, "{f} Hz: wall {wall}, fluid {fluid}, growth {}", b.growth_per_s);
        assert!(b.wall_split[2].abs() < 1e-9 * b.growth_per_s.abs().max(1.0));
        assert!(b.wall_split[1] > 0.0 && b.wall_split[1] > -b.wall_split[0]);
        // the inner fluid rows telescope exactly
        let inner: f64 = b.fluid[1..100].iter().sum();
        assert!(inner.abs() < 1e-9);
    }
}

#[test]
fn before_the_fix_wall_viscosity_pumps_the_odd_even_branch() {
    // eta_w = 1e-3 s without mean flow: unstable, at the frequencies of the spurious branch (they double
    // with n), and the viscous operator is indefinite
    let e = spectrum(100, 0.0, 1e-3, Closure::Held, Variant::legacy());
    let un = stability::unstable(&e, 1e-6);
    assert_eq!(un.len(), 3, "{un:?}");
    for (f, g) in [(63.8, 0.543), (190.9, 2.21), (317.3, 1.37)] {
        let m = near(&un, f);
        assert!((m.freq_hz - f).abs() < 0.5 && (m.growth_per_s - g).abs() < 0.05 * g, "{m:?}");
    }
    let e50 = spectrum(50, 0.0, 1e-3, Closure::Held, Variant::legacy());
    assert!((near(&e50, 31.5).freq_hz - 31.5).abs() < 0.1 && near(&e50, 31.5).growth_per_s > 0.05);
    let a = artery(100, 0.0, 1e-3);
    let p = stability::pencil(&a, Closure::Held, Variant::legacy()).unwrap();
    let (_, _, lo, _) = stability::symmetry(&stability::wall_operator(&p).h, &stability::trapezoid_weights(100));
    assert!(lo < 0.0, "viscous operator not dissipative: min eigenvalue {lo}");
}

#[test]
fn after_the_fix_the_spectrum_is_neutral_or_damped() {
    for n in [50, 100] {
        for q in [0.0, 100.0] {
            // held ends: neutral to round-off
            let e = spectrum(n, q, 0.0, Closure::Held, Variant::sbp());
            assert!(max_re(&e) < 1e-6, "held, n = {n}, Q = {q}: {:e}", max_re(&e));
            // Kelvin-Voigt wall: everything damped, with either end closure
            for cl in [Closure::Held, lumped()] {
                let e = spectrum(n, q, 1e-3, cl, Variant::sbp());
                assert!(max_re(&e) < -1e-2, "eta_w = 1e-3, n = {n}, Q = {q}: {:e}", max_re(&e));
            }
            // lumped ends with the strong outlet (pi R_n^2 u_n = Q_d, p_d = p_n: the first fix): the
            // standing waves are damped; what still grows (the outlet junction with the spurious odd-even
            // branch and grid-scale modes) grows at < 2e-2 1/s without flow and < 0.5 1/s with 100 ml/s,
            // against 3.8 1/s before
            let strong = Variant { weak_outlet: false, ..Variant::sbp() };
            let e = spectrum(n, q, 0.0, lumped(), strong);
            for f in [15.7, 45.3, 75.1] {
                assert!(near(&e, f).growth_per_s < -0.05, "n = {n}, Q = {q}: {:?}", near(&e, f));
            }
            for x in stability::unstable(&e, 1e-6) {
                assert!(x.growth_per_s < if q > 0.0 { 0.5 } else { 2e-2 }, "n = {n}, Q = {q}: {x:?}");
            }
            // with the outlet pressure of the half cell (outlet_pressure 3) the junction is exact too
            let exact = Variant { outlet_pressure: 3, ..strong };
            let e = spectrum(n, q, 0.0, lumped(), exact);
            assert!(max_re(&e) < 1e-5, "exact outlet, n = {n}, Q = {q}: {:e}", max_re(&e));
        }
    }
    // the wall operator is symmetric and positive also at the unstressed state (T1 = 0)
    for p_mmhg in [0.0, 95.0] {
        let mut a = Artery::new(ArteryParams { n_cells: 50, ..Default::default() }).unwrap();
        a.equilibrate(p_mmhg * MMHG, 0.0).unwrap();
        let p = stability::pencil(&a, Closure::Held, Variant::sbp()).unwrap();
        let (ratio, _, lo, _) = stability::symmetry(&stability::wall_operator(&p).g, &stability::trapezoid_weights(50));
        assert!(ratio < 1e-12 && lo > 0.0, "p = {p_mmhg} mmHg: {ratio:e}, {lo:e}");
    }
}

/// The outlet junction (docs/stability.md section 7): with the flow imposed weakly (the penalty
/// 2 gamma (G_n - Q_d/pi)/dx in a nodal outlet momentum row, gamma = 4 Z_c, p_d = p_n, as assembled)
/// the linearised coupled spectrum with the lumped ends has no eigenvalue with a positive real part,
/// with and without mean flow, where the strong outlet left the odd-even branch and grid-scale modes
/// growing; the spurious branch is damped fast.
#[test]
fn after_the_junction_fix_the_coupled_spectrum_is_stable() {
    let strong = Variant { weak_outlet: false, ..Variant::sbp() };
    for n in [50, 100] {
        for q in [0.0, 50.0, 100.0] {
            let e = spectrum(n, q, 0.0, lumped(), Variant::sbp());
            let un = stability::unstable(&e, 1e-6);
            assert!(un.is_empty(), "n = {n}, Q = {q}: {} unstable, e.g. {:?}", un.len(), un[0]);
            assert!(max_re(&e) < -1e-6, "n = {n}, Q = {q}: max Re {:e}", max_re(&e));
            // the physical standing waves as damped as with the strong outlet
            for f in [45.3, 75.1, 106.0] {
                assert!(near(&e, f).growth_per_s < -0.2, "n = {n}, Q = {q}: {:?}", near(&e, f));
            }
            if q > 0.0 {
                let s = spectrum(n, q, 0.0, lumped(), strong);
                assert!(!stability::unstable(&s, 1e-6).is_empty(), "n = {n}, Q = {q}: the strong outlet was unstable");
            }
        }
    }
    // n = 100, Q = 100 ml/s: the least damped mode in 100-800 Hz is a physical standing wave, no slower
    // than -2e-2 1/s (the strong outlet: the odd-even branch at 192 Hz, +5e-3 1/s)
    let e = spectrum(100, 100.0, 0.0, lumped(), Variant::sbp());
    let worst = e.iter().filter(|x| x.freq_hz > 100.0 && x.freq_hz < 800.0).map(|x| x.growth_per_s).fold(f64::MIN, f64::max);
    assert!(worst < -2e-2, "least damped in 100-800 Hz: {worst:e}");
}

/// The discrete energy rate with a Kelvin-Voigt wall is never above the elastic one (issue 14): for
/// eta_w = 1e-4, 1e-3 and 3e-3 s, with held ends and with the linearised 0D side, the largest growth
/// rate of the spectrum and the rate of each physical standing wave (the elastic spectrum's modes
/// below 400 Hz, followed to the nearest viscous eigenvalue) are at most the elastic ones.
#[test]
fn wall_viscosity_never_raises_a_growth_rate() {
    for cl in [Closure::Held, lumped()] {
        let elastic = spectrum(50, 100.0, 0.0, cl, Variant::sbp());
        let waves: Vec<Eig> = elastic.iter().copied().filter(|e| e.freq_hz > 1.0 && e.freq_hz < 400.0).collect();
        assert!(waves.len() >= 5, "{} standing waves below 400 Hz", waves.len());
        for eta_w in [1e-4, 1e-3, 3e-3] {
            let visc = spectrum(50, 100.0, eta_w, cl, Variant::sbp());
            assert!(max_re(&visc) <= max_re(&elastic) + 1e-9, "eta_w = {eta_w}: {:e} > {:e}", max_re(&visc), max_re(&elastic));
            for w in &waves {
                let v = near(&visc, w.freq_hz);
                assert!(
                    v.growth_per_s <= w.growth_per_s + 1e-9,
                    "eta_w = {eta_w}: {:.1} Hz {:e} vs elastic {:e}",
                    w.freq_hz,
                    v.growth_per_s,
                    w.growth_per_s
                );
            }
        }
    }
}
