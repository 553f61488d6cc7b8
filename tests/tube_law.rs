//! The standard 1D model in Artery (issue 11): the tube law against its formula in beta and A, its
//! linear wave speed, the prescribed inflow, the Windkessel outlet against an independent integration
//! of its ODE, the network's junction (mass to round-off, total pressure continuous) and the errors
//! of bad input. The benchmark cases themselves: tests/python/test_boileau.py.

use std::f64::consts::PI;

use artery_cosim::artery::{Artery, ArteryParams, InletCondition, OutletCondition, WallLaw};
use artery_cosim::network::{Inflow, Network, NetworkSpec, VesselSpec, Windkessel};

/// A tube-law vessel of the CCA's wall (Boileau case 2).
fn cca_params(n: usize, dt: f64) -> ArteryParams {
    ArteryParams {
        wall_law: WallLaw::Tube,
        e_wall: 700e3,
        h_wall: 0.3e-3,
        r_d: 3.0e-3,
        p_dia: 10933.0,
        zeta: 9.0,
        length: 0.126,
        l_star: 0.126,
        rho: 1060.0,
        mu: 4e-3,
        n_cells: n,
        dt_max: dt,
        ..ArteryParams::default()
    }
}

/// P(A) of the benchmark's tube law written with beta and areas: P = Pd + beta/Ad (sqrt(A) - sqrt(Ad)),
/// beta = (4/3) sqrt(pi) E h; returns the radius sqrt(A/pi) at the pressure p.
fn tube_law_radius(p: f64, pr: &ArteryParams) -> f64 {
    let beta = 4.0 / 3.0 * PI.sqrt() * pr.e_wall * pr.h_wall;
    let ad = PI * pr.r_d * pr.r_d;
    let sqrt_a = ad.sqrt() + (p - pr.p_dia) * ad / beta;
    (sqrt_a * sqrt_a / PI).sqrt()
}

#[test]
fn the_static_state_follows_the_tube_law_in_beta_and_areas() {
    for p in [8000.0, 10933.0, 16000.0] {
        let mut a = Artery::new(cca_params(20, 1e-3)).unwrap();
        a.equilibrate(p, 0.0).unwrap();
        let r = tube_law_radius(p, a.params());
        for &ri in a.r() {
            assert!((ri - r).abs() <= 1e-13 * r, "p = {p}: R = {ri}, the tube law gives {r}");
        }
        for (s, x) in a.s().iter().zip(a.x()) {
            assert!((s - x).abs() <= 1e-12 * a.params().length, "S = {s} at x = {x}");
        }
        // the beta of cases.json: 496.3 Pa/m for the CCA
        let beta = 4.0 / 3.0 * PI.sqrt() * 700e3 * 0.3e-3;
        assert!((beta - 496.3).abs() < 0.1, "beta = {beta}");
    }
}

/// A long tube-law vessel with a small Gaussian inflow and an absorbing outlet (the single pulse
/// of the benchmark, shortened): the crest arrives at x with the speed c = sqrt(beta sqrt(Ad)/(2 rho Ad)).
#[test]
fn a_small_pulse_travels_at_the_tube_laws_wave_speed_and_keeps_its_crest() {
    let (e, h, r0, rho) = (400e3, 1.5e-3, 0.01, 1050.0);
    let beta = 4.0 / 3.0 * PI.sqrt() * e * h;
    let ad = PI * r0 * r0;
    let c0 = (beta * ad.sqrt() / (2.0 * rho * ad)).sqrt();
    assert!((c0 - 6.17).abs() < 0.01, "c0 = {c0} (cases.json: 6.17 m/s)");
    let zc = rho * c0 / ad;
    let spec = NetworkSpec {
        rho,
        mu: 0.0,
        zeta: 9.0,
        alpha: 1.0,
        p_dia: 0.0,
        dt: 1e-4,
        inflow: Inflow::Gaussian { peak: 1e-6, t0: 0.05, rate: 1e4 },
        vessels: vec![VesselSpec {
            name: "v".into(),
            length: 3.0,
            r_d: r0,
            e,
            h,
            n_cells: 1500,
            daughters: vec![],
            windkessel: Some(Windkessel { r1: zc, c: 0.0, r2: 0.0, p_out: 0.0 }),
        }],
    };
    let mut net = Network::new(spec).unwrap();
    let (i1, i2) = (500, 1000); // x = 1 m, 2 m
    let (mut best1, mut best2) = ((0.0, 0.0), (0.0, 0.0));
    for _ in 0..4500 {
        net.step().unwrap();
        let p = net.vessels[0].p();
        if p[i1] > best1.1 {
            best1 = (net.time, p[i1]);
        }
        if p[i2] > best2.1 {
            best2 = (net.time, p[i2]);
        }
    }
    let speed = 1.0 / (best2.0 - best1.0);
    assert!((speed / c0 - 1.0).abs() < 0.01, "crest speed {speed} m/s, c0 = {c0} m/s");
    // the crest's amplitude: linear theory gives Zc Q_peak at the inlet, unchanged along an inviscid tube
    let crest = zc * 1e-6;
    for (x, b) in [(1.0, best1), (2.0, best2)] {
        assert!((b.1 / crest - 1.0).abs() < 0.01, "crest at x = {x} m: {} Pa, Zc Q_peak = {crest} Pa", b.1);
    }
}

#[test]
fn a_prescribed_inflow_enters_exactly_and_the_volume_balances() {
    let mut pr = cca_params(16, 1e-3);
    pr.inlet = InletCondition::Flow;
    pr.outlet = OutletCondition::Windkessel;
    pr.wk_r1 = 2.4875e8;
    pr.wk_c = 1.7529e-10;
    pr.wk_r2 = 1.8697e9;
    let mut a = Artery::new(pr).unwrap();
    a.equilibrate(10933.0, 0.0).unwrap();
    let v0 = a.volume();
    let q = |t: f64| 6.5e-6 + 3e-6 * (2.0 * PI * t / 1.1).sin();
    let mut net = 0.0;
    let mut worst: f64 = 0.0;
    for k in 1..=2200 {
        let t = k as f64 * 1e-3;
        a.advance(1e-3, q(t), 0.0).unwrap();
        worst = worst.max((a.q_u() - q(t)).abs() / 6.5e-6);
        net = a.net_inflow();
    }
    // the inflow enters through the inlet half cell's mass row, exact to the Newton tolerance
    // (1e-9 on the update in solver units: here ~3e-7 of the mean flow); Q_u is the flux that closes
    // the volume balance to round-off
    assert!(worst < 1e-6, "inlet flux differs from the prescribed inflow by {worst:e} (relative)");
    // no axial wall motion: every wall point stays at its own x (S = X)
    for (s, x) in a.s().iter().zip(a.x()) {
        assert!((s - x).abs() <= 1e-12 * a.params().length, "S = {s} at x = {x}");
    }
    let dv = a.volume() - v0;
    assert!((dv - net).abs() <= 1e-10 * a.volume(), "volume change {dv:e} vs net inflow {net:e}");
}

/// The outlet Windkessel's compliance pressure against an independent integration of its ODE
/// C dp_c/dt = Q_out - (p_c - p_out)/R2 driven by the segment's Q_out (RK4 on the linear
/// interpolant, 10 sub-steps a step), and Q_out = (p_n - p_c)/R1 at every step.
#[test]
fn the_windkessel_outlet_follows_its_ode() {
    let mut pr = cca_params(16, 1e-3);
    pr.inlet = InletCondition::Flow;
    pr.outlet = OutletCondition::Windkessel;
    let (r1, c, r2, p_out) = (2.4875e8, 1.7529e-10, 1.8697e9, 0.0);
    pr.wk_r1 = r1;
    pr.wk_c = c;
    pr.wk_r2 = r2;
    pr.wk_p_out = p_out;
    let q = |t: f64| 6.5e-6 + 3e-6 * (2.0 * PI * t / 1.1).sin();
    let dt = 2.5e-4;
    pr.dt_max = dt;
    let mut a = Artery::new(pr).unwrap();
    a.equilibrate(10933.0, 0.0).unwrap();
    let mut pc = a.windkessel_pressure();
    assert_eq!(pc, 10933.0, "at rest the compliance holds the outlet pressure");
    let mut q_prev = a.q_out();
    let mut worst: f64 = 0.0;
    for k in 1..=4400 {
        let t = k as f64 * dt;
        a.advance(dt, q(t), 0.0).unwrap();
        let q_now = a.q_out();
        let n = a.params().n_cells;
        let ohm = (a.p()[n] - a.windkessel_pressure()) / r1;
        assert!((ohm - q_now).abs() <= 1e-12 * q_now.abs().max(1e-6), "Q_out {q_now} vs (p_n - p_c)/R1 = {ohm}");
        let f = |s: f64, p: f64| (q_prev + s / dt * (q_now - q_prev) - (p - p_out) / r2) / c;
        let hs = dt / 10.0;
        for m in 0..10 {
            let s = m as f64 * hs;
            let k1 = f(s, pc);
            let k2 = f(s + hs / 2.0, pc + hs / 2.0 * k1);
            let k3 = f(s + hs / 2.0, pc + hs / 2.0 * k2);
            let k4 = f(s + hs, pc + hs * k3);
            pc += hs / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        q_prev = q_now;
        worst = worst.max((a.windkessel_pressure() - pc).abs());
    }
    // BDF2 against RK4 of the same input: the difference is BDF2's error, O(dt^2)
    assert!(worst < 2.0, "compliance pressure differs from the ODE's by {worst} Pa (of ~1e4)");
    assert!(worst > 0.0);
}

fn bifurcation(dt: f64, n: usize) -> NetworkSpec {
    let wk = Windkessel { r1: 6.8123e7, c: 3.6664e-10, r2: 3.1013e9, p_out: 0.0 };
    let iliac = |name: &str| VesselSpec {
        name: name.into(),
        length: 0.085,
        r_d: 0.006,
        e: 700e3,
        h: 0.72e-3,
        n_cells: n,
        daughters: vec![],
        windkessel: Some(wk),
    };
    NetworkSpec {
        rho: 1060.0,
        mu: 4e-3,
        zeta: 9.0,
        alpha: 1.0,
        p_dia: 9466.0,
        dt,
        inflow: Inflow::Fourier { period: 1.1, mean: 7.9853, harmonics: vec![[1.0, 26.617, 0.29498], [2.0, 23.616, -1.1403]], scale: 1e-6 },
        vessels: vec![
            VesselSpec {
                name: "aorta".into(),
                length: 0.086,
                r_d: 0.0086,
                e: 500e3,
                h: 1.032e-3,
                n_cells: n,
                daughters: vec!["iliac_1".into(), "iliac_2".into()],
                windkessel: None,
            },
            iliac("iliac_1"),
            iliac("iliac_2"),
        ],
    }
}

#[test]
fn the_junction_conserves_mass_to_round_off_and_continues_the_total_pressure() {
    let mut net = Network::new(bifurcation(5e-4, 12)).unwrap();
    let v0 = net.volume();
    let mut worst_mass: f64 = 0.0;
    let mut worst_p: f64 = 0.0;
    for _ in 0..2200 {
        net.step().unwrap();
        for d in net.junction_mass_defects() {
            worst_mass = worst_mass.max(d.abs());
        }
        for d in net.junction_pressure_defects() {
            worst_p = worst_p.max(d.abs());
        }
    }
    // mass: the parent's outflow is the float sum of the daughters' inflows
    assert!(worst_mass <= 1e-19, "junction mass defect {worst_mass:e} m^3/s (flows ~1e-5)");
    // total pressure: the parent's p_n + rho u_n^2/2 against each daughter's inlet total pressure
    assert!(worst_p < 1e-3, "junction pressure defect {worst_p:e} Pa");
    // the network's volume: each vessel's discrete balance holds, and the junction moves nothing
    let balance: f64 = net.vessels.iter().map(|a| a.volume() - a.volume_at_reset() - a.net_inflow()).map(f64::abs).sum();
    assert!(balance <= 1e-12 * v0, "vessel volume balances off by {balance:e} m^3");
    // the inflow of the whole network minus the Windkessels' outflows: the daughters' inflows cancel the
    // aorta's outflow exactly, so the network's net inflow is the sum of the vessels' net inflows
    let total_net: f64 = net.vessels.iter().map(Artery::net_inflow).sum();
    assert!(((net.volume() - v0) - total_net).abs() <= 1e-12 * v0);
    assert!(net.evals > net.steps, "the junction iteration ran ({} evaluations, {} steps)", net.evals, net.steps);
}

/// The junction's coupling is the implicit scheme's: the bifurcation's periodic state converges in
/// dt at second order (the aorta's mid-length pressure over the 15th period, sampled every 1 ms,
/// with dt = 1, 0.5, 0.25 ms; the start from rest with the inflow switched on is not smooth, so the
/// transient is left to decay first).
#[test]
fn the_bifurcations_periodic_state_converges_in_dt_at_second_order() {
    let run = |dt: f64| {
        let mut net = Network::new(bifurcation(dt, 12)).unwrap();
        let per = (1.1 / dt).round() as usize;
        let every = (1e-3 / dt).round() as usize;
        let mut p = Vec::new();
        for k in 1..=15 * per {
            net.step().unwrap();
            if k > 14 * per && k % every == 0 {
                p.push(net.vessels[0].p()[6]);
            }
        }
        p
    };
    let (a, b, c) = (run(1e-3), run(5e-4), run(2.5e-4));
    let diff = |x: &[f64], y: &[f64]| x.iter().zip(y).fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
    let (e1, e2) = (diff(&a, &b), diff(&b, &c));
    let order = (e1 / e2).log2();
    assert!(order > 1.7 && order < 2.5, "observed order {order} (differences {e1:e}, {e2:e} Pa)");
}

#[test]
fn bad_tube_law_parameters_and_network_files_are_named() {
    let err = |p: ArteryParams| Artery::new(p).err().map(|e| e.to_string()).unwrap_or_default();
    let mut p = cca_params(16, 1e-3);
    p.e_wall = -1.0;
    assert!(err(p).contains("E"), "negative E");
    let mut p = cca_params(16, 1e-3);
    p.alpha = 2.0;
    assert!(err(p).contains("alpha"));
    let mut p = cca_params(16, 1e-3);
    p.zeta = -3.0;
    assert!(err(p).contains("zeta"));
    let mut p = cca_params(16, 1e-3);
    p.c_s = 400.0;
    assert!(err(p).contains("c_s"));
    let mut p = cca_params(16, 1e-3);
    p.outlet = OutletCondition::Windkessel;
    assert!(err(p).contains("R1"), "a Windkessel without R1");
    let p = ArteryParams { zeta: 9.0, ..ArteryParams::default() };
    assert!(err(p).contains("zeta"), "zeta with the membrane");
    let mut p = cca_params(16, 1e-3);
    p.p_dia = f64::NAN;
    assert!(err(p).contains("P_dia"));

    let spec_err = |s: NetworkSpec| Network::new(s).err().map(|e| e.to_string()).unwrap_or_default();
    let mut s = bifurcation(1e-3, 8);
    s.vessels[0].daughters[1] = "nowhere".into();
    assert!(spec_err(s).contains("no vessel named nowhere"));
    let mut s = bifurcation(1e-3, 8);
    s.vessels[1].windkessel = None;
    assert!(spec_err(s).contains("needs daughters or a windkessel"));
    let mut s = bifurcation(1e-3, 8);
    s.vessels[1].daughters = vec!["aorta".into()];
    s.vessels[1].windkessel = None;
    assert!(spec_err(s).contains("root"), "a cycle leaves no root");
    let mut s = bifurcation(1e-3, 8);
    s.vessels[2].e = -5.0;
    let m = spec_err(s);
    assert!(m.contains("iliac_2") && m.contains("E"), "{m}");
    let mut s = bifurcation(1e-3, 8);
    s.dt = 0.0;
    assert!(spec_err(s).contains("dt"));
    let mut s = bifurcation(1e-3, 8);
    s.inflow = Inflow::Table { period: 1.0, points: vec![[0.0, 1.0]] };
    assert!(spec_err(s).contains("at least 2 points"));
    assert!(Network::from_json("{\"rho\": 1}").err().unwrap().to_string().contains("missing field"));
}

#[test]
fn the_periodic_table_inflow_interpolates_and_wraps() {
    let f = Inflow::Table { period: 1.0, points: vec![[0.0, 1.0], [0.5, 3.0]] };
    assert_eq!(f.at(0.25), 2.0);
    assert_eq!(f.at(0.75), 2.0);
    assert_eq!(f.at(1.25), 2.0);
    assert_eq!(f.at(-0.75), 2.0);
    let g = Inflow::Fourier { period: 2.0, mean: 1.0, harmonics: vec![[1.0, 2.0, 0.0]], scale: 1e-6 };
    assert!((g.at(0.5) - 3e-6).abs() < 1e-18);
}

/// A communication step of several internal steps ramps the inflow from the static state's own
/// (the first version ramped it from the initial pressure, as a pressure inlet's, and failed at
/// once): 10 internal steps a communication step, the inflow ramped 0 -> 1e-5 m^3/s.
#[test]
fn a_flow_inlet_ramps_its_inflow_over_the_internal_steps() {
    let pr = ArteryParams { wall_law: WallLaw::Tube, inlet: InletCondition::Flow, n_cells: 16, mu: 4e-3, ..ArteryParams::default() };
    let mut a = Artery::new(pr).unwrap();
    a.equilibrate(12665.0, 0.0).unwrap();
    for k in 1..=50 {
        a.advance(1e-3, 1e-5 * (k as f64 / 50.0).min(1.0), 0.0).unwrap();
    }
    assert!(a.stats().rejected_steps == 0, "{:?}", a.stats());
    // the influx of the last internal step is the ramp's end value
    assert!((a.q_u() / 1e-5 - 1.0).abs() < 1e-6, "Q_u = {}", a.q_u());
}

/// A network step that fails (an inflow that empties the aorta: the wall collapses) is an error
/// naming the vessel, and leaves every vessel at the start of the step.
#[test]
fn a_failed_network_step_names_the_vessel_and_keeps_the_state() {
    let mut net = Network::new(bifurcation(5e-4, 12)).unwrap();
    for _ in 0..20 {
        net.step().unwrap();
    }
    let before: Vec<Vec<f64>> = net.vessels.iter().map(|a| a.p().to_vec()).collect();
    let t = net.time;
    net.inflow_override = Some(-1.0);
    let e = net.step().unwrap_err().to_string();
    assert!(e.contains("aorta"), "{e}");
    assert_eq!(net.time, t);
    for (a, b) in net.vessels.iter().zip(&before) {
        assert_eq!(a.p(), &b[..]);
    }
    // and it goes on with a sane inflow
    net.inflow_override = None;
    net.step().unwrap();
}

/// Steady flow through a tube-law vessel against the steady 1D equations integrated independently:
/// Q constant, d/dx (p + alpha rho Q^2/(2 pi^2 R^4)) = -2 (zeta + 2) mu Q/(pi R^4) with R(p) from the
/// tube law (alpha = 1 and 4/3: the momentum-flux term moves the drop by about 4e-4), RK4 from the outlet pressure of the run back to the inlet. The pressure drop (about 280 Pa
/// for the CCA's vessel at zeta = 9) is reproduced to 1e-5 (measured 3e-8); zeta = 2 gives about 4/11
/// of it.
#[test]
fn steady_flow_loses_the_friction_of_its_profile() {
    for (zeta, alpha) in [(9.0, 1.0), (2.0, 1.0), (2.0, 4.0 / 3.0)] {
        let mut pr = cca_params(64, 1e-3);
        pr.zeta = zeta;
        pr.alpha = alpha;
        pr.inlet = InletCondition::Flow;
        pr.outlet = OutletCondition::Windkessel;
        // a resistance outlet: C = 0, R1 + R2 = 1.7e9 (about the CCA's peripheral resistance)
        (pr.wk_r1, pr.wk_c, pr.wk_r2, pr.wk_p_out) = (2.5e8, 0.0, 1.45e9, 0.0);
        let q = 6.5e-6;
        let mut a = Artery::new(pr.clone()).unwrap();
        a.equilibrate(q * 1.7e9, q).unwrap();
        let n = pr.n_cells;
        // the static equilibrium with the through-flow (its own steady rows: Bernoulli with
        // trapezoidal friction), before any step
        let static_drop = (a.p()[0], a.p()[n]);
        for _ in 0..3000 {
            a.advance(1e-3, q, 0.0).unwrap();
        }
        let (p_in, p_out) = (a.p()[0], a.p()[n]);
        // the independent steady solution
        let k = pr.tube_stiffness();
        let radius = |p: f64| pr.r_d + (p - pr.p_dia) / k;
        let fric = 2.0 * (zeta + 2.0) * pr.mu * q / PI;
        // state: the total pressure H = p + alpha rho Q^2/(2 pi^2 R^4); p from H by fixed point
        let p_of = |h: f64| {
            let mut p = h;
            for _ in 0..50 {
                let r = radius(p);
                p = h - alpha * pr.rho * q * q / (2.0 * PI * PI * r.powi(4));
            }
            p
        };
        let dh = |h: f64| fric / radius(p_of(h)).powi(4);
        // the drop from the outlet pressure p_out back to the inlet, RK4 in x
        let drop = |p_out: f64| {
            let r_out = radius(p_out);
            let mut h = p_out + alpha * pr.rho * q * q / (2.0 * PI * PI * r_out.powi(4));
            let steps = 1000;
            let dx = pr.length / steps as f64;
            for _ in 0..steps {
                let k1 = dh(h);
                let k2 = dh(h + 0.5 * dx * k1);
                let k3 = dh(h + 0.5 * dx * k2);
                let k4 = dh(h + dx * k3);
                h += dx / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            }
            p_of(h) - p_out
        };
        let expected = drop(p_out);
        let got = p_in - p_out;
        assert!(
            (got / expected - 1.0).abs() < 1e-5,
            "zeta = {zeta}, alpha = {alpha}: pressure drop {got} Pa, steady equations {expected} Pa"
        );
        // the static state's drop: the same steady equations from its own outlet pressure, to the
        // trapezoid rule's O(dx^2)
        let (static_got, static_expected) = (static_drop.0 - static_drop.1, drop(static_drop.1));
        assert!(
            (static_got / static_expected - 1.0).abs() < 1e-3,
            "zeta = {zeta}, alpha = {alpha}: static drop {static_got} Pa, steady equations {static_expected} Pa"
        );
        assert!(expected > 50.0);
    }
}

/// The benchmark's CCA against the published FVM code's curves (../shared/benchmarks/boileau2015/
/// cca, the paper's Eqs. 10-11 over the last of 5 periods on the reference time base): P within
/// 0.1 % RMS, Q within 0.3 % of its peak, the pressure drop dP = P(0) - P(L) within 0.3 % (measured
/// 0.06, 0.03, 0.10 %). dP is the quantity the convective and momentum-flux terms act on most
/// (docs/benchmark.md: alpha = 4/3 gives 1.45 %). The same check in Python with the 3D curves:
/// tests/python/test_boileau.py.
#[test]
fn the_cca_matches_the_published_finite_volume_code() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let bench = root.join("../shared/benchmarks/boileau2015/cca");
    let read = |name: &str| -> Vec<f64> {
        let text =
            std::fs::read_to_string(bench.join(name)).unwrap_or_else(|e| panic!("{name}: {e} (the benchmark data beside the repository)"));
        text.lines().skip(1).filter(|l| !l.trim().is_empty()).map(|l| l.split(',').nth(1).unwrap().trim().parse().unwrap()).collect()
    };
    let (p_ref, q_ref, dp_ref) = (read("FVM_mid_P_Pa.csv"), read("FVM_mid_Q_m3s.csv"), read("FVM_mid_dP_Pa.csv"));
    assert_eq!(p_ref.len(), 1100);
    let text = std::fs::read_to_string(root.join("scripts/benchmark/networks/cca.json")).unwrap();
    let mut net = Network::from_json(&text).unwrap();
    let dt = net.spec.dt;
    let per = (1.1 / dt).round() as usize;
    // the reference time base: t = 4 T + phi + t_ref, phi = 0.056 s; sampled every 1 ms
    let (phi, every) = ((0.056 / dt).round() as usize, (1e-3 / dt).round() as usize);
    let mut rows = Vec::new();
    for k in 1..=5 * per + phi {
        net.step().unwrap();
        if k >= 4 * per + phi && (k - 4 * per - phi).is_multiple_of(every) && rows.len() < 1100 {
            rows.push(net.sites(0));
        }
    }
    assert_eq!(rows.len(), 1100);
    let n = rows.len();
    let rms = |e: &dyn Fn(usize) -> f64| ((0..n).map(|i| e(i).powi(2)).sum::<f64>() / n as f64).sqrt();
    let q_max = q_ref.iter().cloned().fold(0.0f64, f64::max);
    let dp_max = dp_ref.iter().cloned().fold(0.0f64, f64::max);
    let e_p = rms(&|i| (rows[i][1] - p_ref[i]) / p_ref[i]);
    let e_q = rms(&|i| (rows[i][4] - q_ref[i]) / q_max);
    let e_dp = rms(&|i| (rows[i][0] - rows[i][2] - dp_ref[i]) / dp_max);
    assert!(e_p < 1e-3 && e_q < 3e-3 && e_dp < 3e-3, "RMS against FVM: P {e_p:e}, Q {e_q:e}, dP {e_dp:e}");
}
