//! `--periodic`: the periodic steady state of the coupled system (Circulation0D + Artery1D, small
//! grids) and of the 0D model alone, through the library (Master + find_periodic) and the binary.
//! The Anderson routine itself: the unit tests in src/cosim/periodic.rs.

mod cosim_support;
use cosim_support::*;

use artery_cosim::cosim::periodic::{PeriodicOptions, PeriodicReport, find_periodic};
use artery_cosim::cosim::{Master, RunOptions, System, SystemSpec};

const T: f64 = 0.8;
/// The beat-to-beat change of these is what "periodic" means here.
const MONITOR: &str = "artery.p_mid,artery.R_mid,artery.u_mid,artery.Q_u";

fn coupled(n_cells: u32) -> System {
    let mut spec = SystemSpec::default();
    spec.fmus.push(("circulation".into(), fmu("Circulation0D").into()));
    spec.fmus.push(("artery".into(), fmu("Artery1D").into()));
    spec.sets.push((format!("artery.n_cells={n_cells}"), "test".into()));
    System::build(&spec).unwrap()
}

fn master(system: System) -> Master {
    Master::new(system, RunOptions { stop: T, record: Some(vec![MONITOR.into()]), ..RunOptions::default() }).unwrap()
}

/// The 0D state x1..x12 now.
fn states(m: &mut Master) -> Vec<f64> {
    let k = m.system.names.iter().position(|n| n == "circulation").unwrap();
    let md = m.system.fmus[k].md.clone();
    (1..=12)
        .map(|i| {
            let vr = md.variable(&format!("x{i}")).unwrap().value_reference;
            let mut v = [0.0];
            m.instances[k].get_real(&[vr], &mut v).unwrap();
            v[0]
        })
        .collect()
}

/// One beat from now: the monitored variables at every step.
fn beat(m: &mut Master) -> Vec<Vec<f64>> {
    let mut rows = vec![m.sample().unwrap().to_vec()];
    let t = m.time + T;
    m.advance_to(t, |m| {
        rows.push(m.sample().unwrap().to_vec());
        Ok(())
    })
    .unwrap();
    rows
}

/// max over the columns of max |a - b| / peak-to-peak of b (same sampling).
fn change(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len());
    assert!(!b[0].is_empty() && a.iter().chain(b).all(|r| r.len() == b[0].len()), "every row has the monitored columns");
    (0..b[0].len())
        .map(|j| {
            let (lo, hi) = b.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| (l.min(r[j]), h.max(r[j])));
            // (a signal that does not move would make the change 0/0, which the max would drop)
            assert!(hi > lo, "column {j} does not move over the beat: {lo} ... {hi}");
            a.iter().zip(b).map(|(x, y)| (x[j] - y[j]).abs()).map(|d| if d.is_nan() { f64::INFINITY } else { d }).fold(0.0, f64::max)
                / (hi - lo)
        })
        .fold(0.0, f64::max)
}

fn scaled_distance(a: &[f64], b: &[f64], scales: &[f64]) -> f64 {
    // (a NaN counts as infinitely far: f64::max would drop it)
    a.iter()
        .zip(b)
        .zip(scales)
        .map(|((x, y), s)| ((x - y) / s).abs())
        .map(|d| if d.is_nan() { f64::INFINITY } else { d })
        .fold(0.0, f64::max)
}

fn periodic(n_cells: u32, tolerance: f64, depth: usize, whole_state: bool) -> (Master, PeriodicReport) {
    let mut m = master(coupled(n_cells));
    let p = PeriodicOptions { tolerance, depth, whole_state, monitor: Some(vec![MONITOR.into()]), ..PeriodicOptions::default() };
    let r = find_periodic(&mut m, &p).unwrap();
    (m, r)
}

#[test]
fn the_periodic_state_is_a_fixed_point_of_the_beat_map() {
    let tol = 1e-4;
    for (depth, whole) in [(0, false), (4, false), (4, true)] {
        let (mut m, r) = periodic(50, tol, depth, whole);
        assert!(r.residual < tol && r.beat_change < tol, "depth {depth}: {r}");
        // one more plain beat from where the run goes on: the states come back, the signals repeat
        let x0 = states(&mut m);
        for ((name, v), x) in r.states.iter().zip(&x0) {
            assert_eq!(v, x, "{name}: the reported state is where the master stands");
        }
        let b1 = beat(&mut m);
        let x1 = states(&mut m);
        let d = scaled_distance(&x0, &x1, &r.scales);
        assert!(d < tol, "depth {depth}: the 0D state moved by {d:.2e} (scaled) over a beat from the periodic state");
        let b2 = beat(&mut m);
        let c = change(&b1, &b2);
        assert!(c < tol, "depth {depth}: beat-to-beat change {c:.2e} of {MONITOR} after the periodic state");
    }
}

#[test]
fn the_periodic_state_agrees_with_many_plain_beats_accelerated_or_not() {
    // plain time stepping for 40 beats (n = 50: the slowest mode decays ~0.75 a beat)
    let mut plain = master(coupled(50));
    plain.set_open_ended();
    plain.initialize().unwrap();
    plain.advance_to(39.0 * T, |_| Ok(())).unwrap();
    let b_plain = beat(&mut plain);
    let x_plain = states(&mut plain);
    for (depth, whole) in [(0, false), (4, false), (4, true)] {
        let (mut m, r) = periodic(50, 1e-5, depth, whole);
        let x = states(&mut m);
        let d = scaled_distance(&x, &x_plain, &r.scales);
        let b = beat(&mut m);
        let c = change(&b, &b_plain);
        eprintln!("depth {depth} whole {whole}: {} evaluations; state {d:.2e}, signals {c:.2e} from the 40th plain beat", r.evaluations);
        // stated tolerances: 1e-4 of each state's range, 2e-4 of each signal's peak-to-peak
        assert!(d < 1e-4, "depth {depth}: the 0D state differs from 40 plain beats' by {d:.2e} (scaled); {r}");
        assert!(c < 2e-4, "depth {depth}: {MONITOR} differ from the 40th plain beat's by {c:.2e}; {r}");
    }
}

#[test]
fn anderson_pays_when_the_slow_modes_are_restartable_the_0d_model_alone() {
    // the 0D loop alone (standalone equations) from a perturbed state: the whole state restartable
    let run = |depth: usize| {
        let mut spec = SystemSpec::default();
        spec.fmus.push(("c".into(), fmu("Circulation0D").into()));
        for s in ["c.coupled=false", "c.x5_0=800", "c.x12_0=1e-4"] {
            spec.sets.push((s.into(), "test".into()));
        }
        let mut m = Master::new(System::build(&spec).unwrap(), RunOptions { stop: T, ..RunOptions::default() }).unwrap();
        let p = PeriodicOptions { tolerance: 1e-8, depth, max_beats: 200, ..PeriodicOptions::default() };
        find_periodic(&mut m, &p).unwrap()
    };
    let (plain, fast) = (run(0), run(4));
    assert!(fast.evaluations * 2 < plain.evaluations, "Anderson(4): {fast}; plain: {plain}");
    assert!(fast.accelerated > 0 && plain.accelerated == 0);
    let scales = &plain.scales;
    let d = plain.states.iter().zip(&fast.states).zip(scales).map(|(((_, a), (_, b)), s)| ((a - b) / s).abs()).fold(0.0, f64::max);
    assert!(d < 1e-7, "the two periodic states differ by {d:.2e} (scaled)");
}

#[test]
fn cosim_run_periodic_writes_the_periodic_beat_from_time_zero() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.csv");
    let o = cosim(&[
        &format!("circulation={}", fmu("Circulation0D")),
        &format!("artery={}", fmu("Artery1D")),
        "--set",
        "artery.n_cells=50",
        "--periodic",
        "1e-4",
        "--periodic-monitor",
        MONITOR,
        "--record",
        MONITOR,
        "--stop",
        "1.6",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.ok, "{}", o.stderr);
    assert!(o.stdout.contains("periodic state (period 0.8 s): "), "{}", o.stdout);
    assert!(o.stdout.contains("simulated 1.6 s (16000 steps of 0.0001 s, gauss-seidel)"), "{}", o.stdout);
    let (h, rows) = read_csv(&out);
    assert_eq!(rows.len(), 16001);
    assert_eq!(rows[0][0], 0.0);
    assert_eq!(rows[16000][0], 1.6);
    assert!((rows[8000][0] - 0.8).abs() < 1e-12);
    let beats: Vec<Vec<f64>> = rows.iter().map(|r| r[1..].to_vec()).collect();
    let c = change(&beats[..8001], &beats[8000..]);
    assert!(c < 1e-4, "the two beats written differ by {c:.2e} ({h:?})");
}

#[test]
fn bad_periodic_input_is_refused_with_the_reason() {
    let sys = [format!("circulation={}", fmu("Circulation0D")), format!("artery={}", fmu("Artery1D"))];
    let run = |extra: &[&str]| {
        let mut a: Vec<&str> = sys.iter().map(String::as_str).collect();
        a.extend(["--set", "artery.n_cells=20", "--stop", "0.01", "--out", "-", "-q"]);
        a.extend_from_slice(extra);
        cosim(&a)
    };
    for (args, want) in [
        (&["--periodic", "0"][..], "--periodic: the tolerance must be a positive number, is 0"),
        (&["--periodic=-1e-5"][..], "the tolerance must be a positive number, is -0.00001"),
        (&["--periodic", "NaN"][..], "the tolerance must be a positive number, is NaN"),
        (&["--periodic", "1e-5", "--period", "0"][..], "--period must be a positive number of seconds, is 0"),
        (&["--periodic", "1e-5", "--period=-0.8"][..], "--period must be a positive number of seconds, is -0.8"),
        (&["--periodic", "1e-5", "--periodic-max-beats", "1"][..], "--periodic-max-beats must be at least 2"),
        (&["--period", "0.8"][..], "--period is an option of --periodic, which is not given"),
        (&["--periodic", "1e-5", "--periodic-state", "circulation.x1_0"][..], "expected FMU.param=FMU.var"),
        (
            &["--periodic", "1e-5", "--periodic-state", "circulation.x1=circulation.x1_0"][..],
            "the first of the pair must be a Real parameter",
        ),
        (&["--periodic", "1e-5", "--periodic-state", "circulation.x1_0=artery.p_mid"][..], "of different FMUs"),
        (&["--periodic", "1e-5", "--periodic-monitor", "artery.nope"][..], "unknown variable `artery.nope`"),
        (&["--periodic", "1e-9", "--periodic-max-beats", "2"][..], "the periodic state was not found in 2 beat-map evaluations"),
    ] {
        let o = run(args);
        assert!(!o.ok, "{args:?} was accepted");
        assert!(o.stderr.contains(want), "{args:?}: expected `{want}` in: {}", o.stderr);
    }
    // a system without restartable states, and one without a period
    let alone = format!("artery={}", fmu("Artery1D"));
    let o = cosim(&[&alone, "--set", "artery.n_cells=20", "--stop", "0.01", "--out", "-", "-q", "--periodic", "1e-5", "--period", "0.8"]);
    assert!(
        !o.ok && o.stderr.contains("--periodic: no restartable state found: no FMU of the system (artery) has a Real parameter NAME_0"),
        "{}",
        o.stderr
    );
    let o = cosim(&[&alone, "--set", "artery.n_cells=20", "--stop", "0.01", "--out", "-", "-q", "--periodic", "1e-5"]);
    assert!(!o.ok && o.stderr.contains("--periodic needs the period: no FMU of the system has a Real parameter t_c"), "{}", o.stderr);
}

#[test]
fn the_segment_state_numbers_round_trip_through_the_serialised_fmu_state() {
    // --periodic-whole-state reads and writes the f64 numbers of Artery1D's serialised state
    let mut m = master(coupled(20));
    m.initialize().unwrap();
    m.advance_to(0.01, |_| Ok(())).unwrap();
    let k = m.system.names.iter().position(|n| n == "artery").unwrap();
    let bytes = m.instances[k].serialized_state().unwrap();
    let md = m.system.fmus[k].md.clone();
    let layout = artery_cosim::cosim::statevec::decode(&md.model_identifier, &md.guid, &bytes).expect("an FMU of this crate").unwrap();
    let v = layout.values();
    assert!(v.len() > 20 * 4, "{} numbers", v.len());
    assert_eq!(layout.encode(&v).unwrap(), bytes, "unchanged numbers give the same buffer");
    // an edited state is taken by the FMU and shows in its outputs
    let p_mid = m.system.fmus[k].md.variable("p_mid").unwrap().value_reference;
    let mut before = [0.0];
    m.instances[k].get_real(&[p_mid], &mut before).unwrap();
    let edited: Vec<f64> = v.iter().map(|x| x * 1.001).collect();
    m.instances[k].set_serialized_state(&layout.encode(&edited).unwrap()).unwrap();
    let mut after = [0.0];
    m.instances[k].get_real(&[p_mid], &mut after).unwrap();
    assert!(after[0] != before[0] && after[0].is_finite(), "{} -> {}", before[0], after[0]);
    // another FMU: not known
    assert!(artery_cosim::cosim::statevec::decode("Other", &md.guid, &bytes).is_none());
}

/// `--periodic` with adaptive steps (plain beats: --periodic-depth 0), the 0D model with the
/// Windkessel: the beats of the search and the written run both by adaptive steps; the CSV counts
/// from time zero to the stop, and its two beats repeat.
#[test]
fn cosim_run_periodic_with_adaptive_steps_writes_the_periodic_beats_from_time_zero() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.csv");
    let mut args = circ_wk_args();
    args.extend(
        ["--periodic", "1e-3", "--periodic-depth", "0", "--adaptive", "1e-3", "--step", "2e-3", "--stop", "1.6", "--record", "wk.P_c"]
            .map(String::from),
    );
    args.extend(["--out".into(), out.to_str().unwrap().to_string()]);
    let o = cosim(&strs(&args));
    assert!(o.ok, "{}", o.stderr);
    assert!(o.stdout.contains("periodic state (period 0.8 s): ") && o.stdout.contains("simulated 1.6 s ("), "{}", o.stdout);
    let steps: usize = o.stdout.split("adaptive (tolerance 1e-3): ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    let (_, rows) = read_csv(&out);
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(rows.len(), steps + 1, "a row a step");
    assert_eq!((t[0], *t.last().unwrap()), (0.0, 1.6), "from time zero to the stop");
    assert!(t.windows(2).all(|w| w[1] > w[0] && w[1] - w[0] <= 2e-3 * (1.0 + 1e-9)), "steps within --step");
    assert!(steps > 800 && steps < 12800, "{steps} steps: adaptive, between --step and a sixteenth of it");
    // the two beats repeat: P_c at the same phase, linear between the rows
    let at = |x: f64| {
        let i = t.partition_point(|&s| s <= x).clamp(1, t.len() - 1);
        rows[i - 1][1] + (rows[i][1] - rows[i - 1][1]) * (x - t[i - 1]) / (t[i] - t[i - 1])
    };
    let (lo, hi) = rows.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| (l.min(r[1]), h.max(r[1])));
    let c = (0..800).map(|k| (at(k as f64 * 1e-3) - at(0.8 + k as f64 * 1e-3)).abs()).fold(0.0, f64::max) / (hi - lo);
    eprintln!("FIGURE adaptive periodic: {steps} steps, beat-to-beat change of P_c {c:.2e}");
    assert!(hi - lo > 1000.0 && c < 2e-3, "beat-to-beat change {c:.2e} of P_c ({lo} ... {hi} Pa)");
}

/// A run that does not start at time zero (the library's `RunOptions::start`): the periodic
/// search from there, then the written run counts from the start time, as a run without the
/// search would, and its two beats repeat (the 0D loop alone, whole state restartable).
#[test]
fn the_periodic_state_from_a_start_time_other_than_zero() {
    let mut spec = SystemSpec::default();
    spec.fmus.push(("c".into(), fmu("Circulation0D").into()));
    spec.sets.push(("c.coupled=false".into(), "test".into()));
    let opts = RunOptions { start: 0.4, stop: 0.4 + 2.0 * T, step: 1e-3, record: Some(vec!["c.x3".into()]), ..RunOptions::default() };
    let mut m = Master::new(System::build(&spec).unwrap(), opts).unwrap();
    let p = PeriodicOptions { tolerance: 1e-8, depth: 4, max_beats: 200, ..PeriodicOptions::default() };
    let r = find_periodic(&mut m, &p).unwrap();
    let mut csv = Vec::new();
    let searched = m.time;
    let s = m.run(&mut csv, "memory").unwrap();
    assert!((s.start, s.end, s.steps) == (0.4, 0.4 + 2.0 * T, 1600), "{s}");
    // the master's own clock (the FMUs') went on from the search's end by the run's span
    assert!(searched > 0.4 + T && (m.time - (searched + 2.0 * T)).abs() < 1e-9, "{searched} -> {}", m.time);
    let rows: Vec<Vec<f64>> =
        String::from_utf8(csv).unwrap().lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 1601);
    assert_eq!((rows[0][0], rows[1600][0]), (0.4, 0.4 + 2.0 * T), "from the start time to the stop");
    assert!(rows.iter().enumerate().all(|(k, r)| (r[0] - (0.4 + k as f64 * 1e-3)).abs() < 1e-12), "every step's time");
    let beats: Vec<Vec<f64>> = rows.iter().map(|r| r[1..].to_vec()).collect();
    let c = change(&beats[..801], &beats[800..]);
    assert!(c < 1e-6, "beat-to-beat change {c:.2e} of x3 from the periodic state; {r}");
}

/// An accelerated beat the system cannot take: the Windkessel refuses p_d above 14450 Pa, which the
/// first plain beats of the search stay below and the first extrapolated state passes. A fixed-step
/// run undoes that beat (saved FMU states) and takes the plain one; an adaptive run, whose steps use
/// the one save slot, cannot, and says so.
#[test]
fn a_failed_accelerated_beat_is_undone_in_a_fixed_step_run_and_reported_in_an_adaptive_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.csv");
    for adaptive in [false, true] {
        let mut args = circ_wk_args();
        args.extend(["--periodic", "1e-3", "--step", "2e-3", "--stop", "1.6", "--set", "wk.p_d_max=14450"].map(String::from));
        args.extend(["--out".into(), out.to_str().unwrap().to_string()]);
        if adaptive {
            args.extend(["--adaptive".into(), "1e-3".into()]);
        }
        let o = cosim(&strs(&args));
        if adaptive {
            assert!(!o.ok);
            assert!(
                o.stderr
                    .contains("an accelerated beat (restarted from an extrapolated state) failed and cannot be undone here (an --adaptive"),
                "{}",
                o.stderr
            );
            assert!(!o.stderr.contains("the plain beat instead"), "{}", o.stderr);
        } else {
            // undone, the search goes on (its later plain beats reach the limit too, where the run
            // stops on the discard)
            assert!(
                o.stderr.contains("periodic: the accelerated beat failed (") && o.stderr.contains("the plain beat instead"),
                "{}",
                o.stderr
            );
        }
    }
}
