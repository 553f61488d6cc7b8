//! The coupling of `cosim` at the communication steps FMI users pick (issue 9): a run whose
//! coupling error passes the bound stops with a message that names the connection; a rejected
//! step leaves both FMUs as they were, bit for bit; the iterative algorithm with IQN-ILS runs the
//! explicit loop that Gauss-Seidel cannot; extrapolating Gauss-Seidel at H = 1e-3 s against the
//! fine run; the adaptive step. The measured table is `cargo bench --bench coupling` (docs/cosim.md).

mod cosim_support;
use artery_cosim::cosim::{Algorithm, Master, RunOptions, System, SystemSpec};
use cosim_support::*;

fn system(partner: &str, n: i64) -> System {
    let spec = SystemSpec {
        fmus: vec![("circulation".into(), fmu(partner).into()), ("artery".into(), fmu("Artery1D").into())],
        sets: vec![(format!("artery.n_cells={n}"), "test".into())],
        ..SystemSpec::default()
    };
    System::build(&spec).unwrap()
}

#[test]
fn jacobi_with_held_inputs_at_1e_3_s_stops_naming_the_connection() {
    // Jacobi with the zero-order hold at H = 1e-3 s (n = 200, 4 s) swings p_mid between -25 and
    // 200 mmHg and used to end with exit 0 (issue 9); now the coupling-error estimate stops it.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let out_s = out.to_str().unwrap();
    // the run as issue 9 tried it; `extra` goes before the output options
    let jacobi_held = |extra: &[&str]| {
        let mut args = vec!["--set", "artery.n_cells=200", "--stop", "4", "--step", "1e-3", "--algorithm", "jacobi", "--no-extrapolation"];
        args.extend_from_slice(extra);
        args.extend(["--record", "artery.p_mid", "--out", out_s]);
        cosim(&args)
    };
    let o = jacobi_held(&[]);
    assert!(!o.ok, "the run must fail: {}", o.stdout);
    for want in ["coupling error estimate of the connection", "artery.Q_u -> circulation.Q_u", "above --max-coupling-error", "--step"] {
        assert!(o.stderr.contains(want), "`{want}` missing from: {}", o.stderr);
    }
    // the rows up to the stop are written, and they end before the swings
    let (h, rows) = read_csv(&out);
    let p = column(&h, &rows, "artery.p_mid");
    assert!(rows.len() > 10 && rows.len() < 4000, "{} rows", rows.len());
    let mmhg = artery_cosim::units::MMHG;
    assert!(p.iter().all(|&x| x > 40.0 * mmhg && x < 160.0 * mmhg), "p_mid left 40..160 mmHg before the stop");
    // the same run with the check off goes on to the wrong answer (the check is what stops it)
    let off = jacobi_held(&["--max-coupling-error", "inf"]);
    assert!(off.ok, "{}", off.stderr);
    let fine_out = dir.path().join("fine.csv");
    let fine = cosim(&["--set", "artery.n_cells=200", "--stop", "4", "--record", "artery.p_mid", "--out", fine_out.to_str().unwrap()]);
    assert!(fine.ok, "{}", fine.stderr);
    let (h, rows) = read_csv(&out);
    let (hf, rf) = read_csv(&fine_out);
    let (p, pf) = (column(&h, &rows, "artery.p_mid"), column(&hf, &rf, "artery.p_mid"));
    // last beat, the coarse run's points against the fine run's (every 10th row)
    let last: Vec<(f64, f64)> = (0..p.len()).filter(|&i| rows[i][0] >= 3.2).map(|i| (p[i], pf[10 * i])).collect();
    let (lo, hi) = last.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(_, y)| (a.min(y), b.max(y)));
    let err = last.iter().fold(0.0f64, |m, &(x, y)| m.max((x - y).abs())) / (hi - lo);
    assert!(err > 0.1, "without the check the run is off by more than 10 % of p_mid's range: {err}");
}

#[test]
fn explicit_loop_through_the_windkessel_stops_and_iterative_runs_it() {
    // The Windkessel's algebraic Q_d = (p_d - P_c)/R_c with R_c below the segment's impedance: the
    // explicit loop diverges at n = 100 (docs/stability.md section 7). Gauss-Seidel stops with the
    // message within a few ms; iterative with IQN-ILS runs the beat.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let wk = format!("circulation={}", fmu("Windkessel"));
    let art = format!("artery={}", fmu("Artery1D"));
    let base =
        [wk.as_str(), art.as_str(), "--set", "artery.n_cells=100", "--record", "artery.p_mid,artery.Q_u", "--out", out.to_str().unwrap()];
    let mut gs = base.to_vec();
    gs.extend(["--stop", "0.4"]);
    let o = cosim(&gs);
    assert!(!o.ok);
    assert!(o.stderr.contains("coupling error estimate of the connection"), "{}", o.stderr);
    // the estimate grew x8 or more over the last four steps: named as an unstable loop
    assert!(o.stderr.contains("over the last four steps: the coupled loop is unstable with this algorithm"), "{}", o.stderr);
    let mut it = base.to_vec();
    it.extend(["--stop", "0.8", "--algorithm", "iterative"]);
    let o = cosim(&it);
    assert!(o.ok, "{}", o.stderr);
    let (h, rows) = read_csv(&out);
    assert_eq!(rows.len(), 8001);
    let (p, q) = (column(&h, &rows, "artery.p_mid"), column(&h, &rows, "artery.Q_u"));
    // against Gauss-Seidel with held inputs on the grid where that explicit loop runs (n = 50;
    // extrapolated inputs raise the loop gain: it stops there too): the same beat
    let coarse = dir.path().join("c.csv");
    let mut gs50 = base.to_vec();
    gs50[3] = "artery.n_cells=50";
    gs50[7] = coarse.to_str().unwrap();
    gs50.extend(["--stop", "0.8", "--no-extrapolation"]);
    let o50 = cosim(&gs50);
    assert!(o50.ok, "{}", o50.stderr);
    let (h50, rows50) = read_csv(&coarse);
    let range = |y: &[f64]| y.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x)) - y.iter().fold(f64::INFINITY, |m, &x| m.min(x));
    let diff = |a: &[f64], b: &[f64]| a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / range(b);
    let (p50, q50) = (column(&h50, &rows50, "artery.p_mid"), column(&h50, &rows50, "artery.Q_u"));
    assert!(diff(&p, &p50) < 2e-3, "p_mid: {}", diff(&p, &p50));
    assert!(diff(&q, &q50) < 1e-2, "Q_u: {}", diff(&q, &q50));
    assert!(range(&q) > 500e-6, "the beat is there: Q_u range {} m3/s", range(&q));
    let mean_sweeps: f64 = o
        .stdout
        .split("iterations per step: mean ")
        .nth(1)
        .and_then(|s| s.split(',').next())
        .and_then(|s| s.trim().parse().ok())
        .expect("summary with the sweeps");
    assert!(mean_sweeps < 4.0, "{mean_sweeps} sweeps a step");
}

/// The iterative algorithm's counts, from the summary: at a tolerance no step can meet, every
/// step takes --max-iterations sweeps and is counted as not converged (one warning for all); at
/// one every sweep meets, one sweep a step; at 1e-8, the extrapolated first guess saves sweeps
/// against the held one.
#[test]
fn iterative_counts_its_sweeps_and_the_steps_that_did_not_converge() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let run = |extra: &[&str]| {
        let mut args = circ_wk_args();
        args.extend(["--algorithm", "iterative", "--step", "1e-3", "--stop", "0.05", "--out", out.to_str().unwrap()].map(String::from));
        args.extend(extra.iter().map(|s| s.to_string()));
        let o = cosim(&strs(&args));
        assert!(o.ok, "{}", o.stderr);
        let it = o.stdout.split("iterations per step: mean ").nth(1).expect("the iterations in the summary").to_string();
        let mean: f64 = it.split(',').next().unwrap().parse().unwrap();
        let change: f64 = it.split("largest final change ").nth(1).unwrap().split(')').next().unwrap().parse().unwrap();
        (it, mean, change, o.stderr.matches("did not converge").count())
    };
    let (it, _, change, warned) = run(&["--tolerance", "1e-300", "--max-iterations", "2"]);
    assert!(it.starts_with("2.00, max 2 (50 steps not converged"), "{it}");
    assert_eq!(warned, 1, "one warning for the run");
    assert!(change > 1e-6 && change < 1e-2, "{it}");
    let (it, _, _, warned) = run(&["--tolerance", "1e10"]);
    assert!(it.starts_with("1.00, max 1 (0 steps not converged"), "{it}");
    assert_eq!(warned, 0);
    let (it, mean, change, _) = run(&["--tolerance", "1e-8"]);
    assert!(it.contains("(0 steps not converged") && change <= 1e-8 && mean > 1.5 && mean < 3.0, "{it}");
    let (held, mean_held, _, _) = run(&["--tolerance", "1e-8", "--no-extrapolation"]);
    assert!(mean < mean_held, "the extrapolated guess takes fewer sweeps: {it} against {held}");
}

/// The summary's largest coupling-error estimate: (estimate, connection, time).
fn largest_estimate(summary: &str) -> (f64, String, f64) {
    let s = summary.split("largest coupling-error estimate ").nth(1).expect("the estimate in the summary");
    let worst: f64 = s.split(' ').next().unwrap().parse().unwrap();
    let conn = s.split('(').nth(1).unwrap().split(" at t = ").next().unwrap().to_string();
    let t: f64 = s.split(" at t = ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    (worst, conn, t)
}

/// The summary's largest coupling-error estimate names its step: a bound just below it stops
/// the same run in that step, at that connection (held inputs: the largest is not the first).
#[test]
fn the_largest_coupling_error_estimate_is_where_a_bound_below_it_stops_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let mut args = circ_wk_args();
    args.extend(["--step", "1e-3", "--stop", "0.8", "--no-extrapolation", "--out", out.to_str().unwrap()].map(String::from));
    let o = cosim(&strs(&args));
    assert!(o.ok, "{}", o.stderr);
    let (worst, conn, t) = largest_estimate(&o.stdout);
    assert!(t > 0.05 && conn == "wk.Q_d", "{}", o.stdout);
    args.extend(["--max-coupling-error".into(), format!("{:e}", worst * 0.995)]);
    let o = cosim(&strs(&args));
    assert!(!o.ok, "{}", o.stdout);
    let want = format!("the coupling error estimate of the connection {conn} -> circ.Q_u in the step from t = {t} s by 0.001 s is ");
    let e = o.stderr.split(&want).nth(1).unwrap_or_else(|| panic!("{want:?} in {}", o.stderr));
    let est: f64 = e.split(' ').next().unwrap().parse().unwrap();
    assert!((est - worst).abs() <= 0.005 * worst, "{est} against the summary's {worst}");
    // a run whose only connection carries a constant 0 (every estimate exactly 0): the summary
    // names it, at the first step
    let o = cosim(&[
        &format!("circ={}", fmu("Circulation0D")),
        &format!("wk={}", fmu("Windkessel")),
        "--connect",
        "wk.p_u=circ.p_d",
        "--set",
        "wk.p_sys=0",
        "--set",
        "wk.p_dia=0",
        "--step",
        "1e-3",
        "--stop",
        "0.01",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.ok && o.stdout.contains("largest coupling-error estimate 0.00e0 (wk.p_u at t = 0 s)"), "{}{}", o.stdout, o.stderr);
}

/// A span that is not a whole number of steps: the last step is the rest, and the run ends on
/// the stop time (0.0025 s by 1e-3 s: steps of 1e-3, 1e-3 and 5e-4 s).
#[test]
fn a_span_of_whole_steps_and_a_rest_ends_on_the_stop_time() {
    let dir = tempfile::tempdir().unwrap();
    let run = |stop: &str| {
        let out = dir.path().join(format!("{stop}.csv"));
        let mut args = circ_wk_args();
        args.extend(["--step", "1e-3", "--stop", stop, "--record", "wk.P_c,circ.p_u", "--out", out.to_str().unwrap()].map(String::from));
        let o = cosim(&strs(&args));
        assert!(o.ok, "{}", o.stderr);
        (o.stdout, read_csv(&out).1)
    };
    let (summary, rows) = run("0.0025");
    let (_, whole) = run("0.003");
    assert!(summary.contains("simulated 0.0025 s (3 steps of 0.001 s"), "{summary}");
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(t, [0.0, 0.001, 0.002, 0.0025]);
    assert_eq!(rows[..3], whole[..3], "the whole steps are those of the run to 0.003 s");
    // the last step is half as long as the run to 0.003 s's last: the change of P_c to it about half
    let (half, full) = (rows[3][1] - rows[2][1], whole[3][1] - whole[2][1]);
    assert!((half / full - 0.5).abs() < 0.05, "P_c changes by {half} in the last 5e-4 s, {full} in 1e-3 s");
}

/// Signals without a declared nominal are scaled by their range so far, and only after the
/// first 20 steps (WARM_UP_STEPS): held inputs at 1e-3 s then stop the run in the step from
/// t = 0.02 s, the first counted, whose range is 20 steps'; extrapolated ones run; a connected
/// signal that stays 0 (p_u with p_sys = p_dia = 0) has no scale (its range is 0) and counts 0, not
/// 0/0.
#[test]
fn signals_without_a_nominal_are_scaled_by_their_range_after_the_warm_up() {
    let dir = tempfile::tempdir().unwrap();
    let strip = |id: &str| {
        let p = dir.path().join(format!("{id}_nonom.fmu"));
        with_model_description(&fmu(id), &p, |x| {
            let mut y = String::new();
            let mut rest = x.as_str();
            while let Some(i) = rest.find(" nominal=\"") {
                y.push_str(&rest[..i]);
                let after = &rest[i + 10..];
                rest = &after[after.find('"').unwrap() + 1..];
            }
            y.push_str(rest);
            assert!(y.len() < x.len(), "the description declares nominals");
            y
        });
        p.display().to_string()
    };
    let (c, w) = (strip("Circulation0D"), strip("Windkessel"));
    let out = dir.path().join("r.csv");
    let run = |extra: &[&str]| {
        let mut a = circ_wk_args_with(&c, &w);
        a.extend(["--step", "1e-3", "--stop", "0.8", "--out", out.to_str().unwrap()].map(String::from));
        a.extend(extra.iter().map(|s| s.to_string()));
        cosim(&strs(&a))
    };
    let o = run(&[]);
    assert!(o.ok, "{}", o.stderr);
    let (worst, conn, t) = largest_estimate(&o.stdout);
    assert!(worst > 1e-4 && worst < 1e-2 && t >= 0.02 && conn == "wk.Q_d", "{}", o.stdout);
    let o = run(&["--no-extrapolation"]);
    assert!(!o.ok && o.stderr.contains("wk.Q_d -> circ.Q_u in the step from t = 0.02 s by 0.001 s"), "{}", o.stderr);
    let o = run(&["--set", "wk.p_sys=0", "--set", "wk.p_dia=0"]);
    assert!(o.ok, "{}", o.stderr);
    // so in the iterative algorithm's residual: that signal is scaled by 1, not 0
    let o = run(&["--set", "wk.p_sys=0", "--set", "wk.p_dia=0", "--algorithm", "iterative"]);
    assert!(o.ok && o.stdout.contains("(0 steps not converged"), "{}{}", o.stdout, o.stderr);
}

/// The 0D model with the Windkessel, in-process.
fn circ_wk_system() -> System {
    let mut spec = SystemSpec {
        fmus: vec![("circ".into(), fmu("Circulation0D").into()), ("wk".into(), fmu("Windkessel").into())],
        ..SystemSpec::default()
    };
    for (a, b) in [("circ.p_u", "wk.p_d"), ("wk.Q_d", "circ.Q_u"), ("wk.p_u", "circ.p_d"), ("circ.Q_d", "wk.Q_u")] {
        spec.connections.push((a.into(), b.into(), "test".into()));
    }
    System::build(&spec).unwrap()
}

/// The 0D model with the Windkessel in-process, initialised: steps of `step` (adaptive at
/// `adaptive`), recording `rec`, to a stop of 1 s.
fn circ_wk_master(rec: &str, step: f64, adaptive: Option<f64>) -> Master {
    let o = RunOptions { stop: 1.0, step, adaptive, record: Some(vec![rec.into()]), ..RunOptions::default() };
    let mut m = Master::new(circ_wk_system(), o).unwrap();
    m.initialize().unwrap();
    m
}

/// After an FMU's state is replaced between steps (the periodic search does it), `refresh` reads
/// its outputs and hands them to the inputs of the others: the Windkessel put back to its state
/// of t = 0.1 s at t = 0.3 s; then circ.Q_u is the Windkessel's Q_d of 0.1 s.
#[test]
fn refresh_hands_a_replaced_state_s_outputs_to_the_others() {
    let rec = "wk.Q_d,circ.Q_u,wk.P_c";
    let mut m = circ_wk_master(rec, 1e-3, None);
    let wk = m.system.names.iter().position(|n| n == "wk").unwrap();
    m.advance_to(0.1, |_| Ok(())).unwrap();
    let at_01 = m.sample().unwrap().to_vec();
    let state = m.instances[wk].serialized_state().unwrap();
    m.advance_to(0.3, |_| Ok(())).unwrap();
    let before = m.sample().unwrap().to_vec();
    m.instances[wk].set_serialized_state(&state).unwrap();
    m.refresh().unwrap();
    let after = m.sample().unwrap().to_vec();
    // the Windkessel's own numbers are 0.1 s's again, and the 0D model's input follows its output
    assert_eq!((after[0], after[2]), (at_01[0], at_01[2]), "wk.Q_d and wk.P_c of t = 0.1 s");
    assert_eq!(after[1], after[0], "circ.Q_u = wk.Q_d after the refresh");
    assert!((before[0] - at_01[0]).abs() > 1e-6 && before[1] != after[1], "the state moved between 0.1 and 0.3 s: {before:?} {after:?}");
}

/// `advance_to` (the periodic search's beats): it returns the steps it took, one call of `each`
/// a step, fixed or adaptive; a span with a rest ends with a shorter step, on the stop time (the
/// Windkessel's prescribed p_u, a function of its own clock, as at 0.1025 s reached by whole
/// steps of 5e-4 s).
#[test]
fn advance_to_counts_its_steps_and_ends_on_the_stop_time() {
    let rec = "wk.p_u";
    let master = |step: f64, adaptive: Option<f64>| circ_wk_master(rec, step, adaptive);
    for adaptive in [None, Some(1e-3)] {
        let mut m = master(1e-3, adaptive);
        let mut calls = 0;
        let n = m
            .advance_to(0.1025, |_| {
                calls += 1;
                Ok(())
            })
            .unwrap();
        assert!(n == calls && n >= 103, "{n} steps, {calls} calls of each ({adaptive:?})");
        eprintln!("FIGURE advance_to 0.1025 s ({adaptive:?}): {n} steps");
        if adaptive.is_none() {
            assert_eq!(n, 103, "102 whole steps and the rest, 5e-4 s");
        } else {
            // the tolerance reaches the steps: at 1e-3 they grow to --step (at 0 every step
            // would be --min-step's 1e-6 s)
            assert!(n < 150, "{n} adaptive steps");
        }
        assert_eq!(m.time, 0.1025);
        let mut whole = master(5e-4, None);
        assert_eq!(whole.advance_to(0.1025, |_| Ok(())).unwrap(), 205);
        let (a, b) = (m.sample().unwrap()[0], whole.sample().unwrap()[0]);
        assert!((a - b).abs() <= 1e-9 * b, "wk.p_u at 0.1025 s: {a} against {b} ({adaptive:?})");
    }
}

/// `restart` (the periodic search restarts the 0D model from a new state so): a fresh instance
/// from now, initialised with its inputs held at the exchanged values, and its new outputs handed
/// to the others.
#[test]
fn a_restarted_fmu_gets_the_exchanged_inputs_and_hands_its_outputs_on() {
    let rec = "circ.p_u,wk.p_d,wk.Q_d,circ.Q_u,wk.p_u,circ.p_d";
    let mut m = circ_wk_master(rec, 1e-3, None);
    m.advance_to(0.3, |_| Ok(())).unwrap();
    let before = m.sample().unwrap().to_vec();
    let c = m.system.names.iter().position(|n| n == "circ").unwrap();
    let x3 = m.system.fmus[c].md.variable("x3_0").unwrap().value_reference;
    m.restart(c, &[(x3, 9000.0)]).unwrap();
    let after = m.sample().unwrap().to_vec();
    // its new output p_u (= x3) reached the Windkessel; its inputs are the Windkessel's outputs
    assert!((after[0] - 9000.0).abs() < 1e-9 && (before[0] - 9000.0).abs() > 100.0, "circ.p_u {} -> {}", before[0], after[0]);
    assert_eq!(after[1], after[0], "wk.p_d = circ.p_u after the restart");
    assert_eq!((after[3], after[5]), (after[2], after[4]), "circ.Q_u = wk.Q_d, circ.p_d = wk.p_u");
}

/// A copy of the project's FMU `id` that declares neither input interpolation nor output
/// derivatives, as many FMUs of other tools do: the master then holds each input at one value over
/// the step and takes the slopes of the outputs from backward differences.
fn plain_fmu(dir: &std::path::Path, id: &str) -> String {
    let p = dir.join(format!("{id}_plain.fmu"));
    with_model_description(&fmu(id), &p, |x| {
        let y = x.replace(r#"canInterpolateInputs="true""#, r#"canInterpolateInputs="false""#);
        let y = y.replace(r#"maxOutputDerivativeOrder="1""#, r#"maxOutputDerivativeOrder="0""#);
        assert_ne!(x, y, "the description declares interpolation and derivatives");
        y
    });
    p.display().to_string()
}

/// The largest difference of column 1 of `rows` from a reference at steps of 1e-5 s.
fn err_against_fine(rows: &[Vec<f64>], fine: &[Vec<f64>]) -> f64 {
    rows.iter().map(|r| (r[1] - fine[(r[0] / 1e-5).round() as usize][1]).abs()).fold(0.0, f64::max)
}

/// FMUs that cannot interpolate their inputs or give their outputs' derivatives (the
/// description edited): an input from an --input table held at the mean of its values at the
/// step's start and end is second order in the step, against first held at the start; connected
/// (the mean of the start and the extrapolated end, the slopes from backward differences), the
/// loop is first order as measured here, and the mean halves the held error.
#[test]
fn fmus_without_interpolation_or_derivatives_get_the_mean_over_the_step() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[String], name: &str| -> Vec<Vec<f64>> {
        let out = dir.path().join(name);
        let mut a = args.to_vec();
        a.extend(["--stop", "0.8", "--max-coupling-error", "inf", "--out", out.to_str().unwrap()].map(String::from));
        let o = cosim(&strs(&a));
        assert!(o.ok, "{}", o.stderr);
        read_csv(&out).1
    };
    // tables of a smooth Q_u and p_d, 1e-3 s apart
    let table = |name: &str, f: &dyn Fn(f64) -> f64| {
        let p = dir.path().join(name);
        let rows: String = (0..=800).map(|k| format!("{},{}\n", k as f64 * 1e-3, f(k as f64 * 1e-3))).collect();
        std::fs::write(&p, format!("time,value\n{rows}")).unwrap();
        p.display().to_string()
    };
    let w = 2.0 * std::f64::consts::PI / 0.8;
    let q = table("q.csv", &|t| 1e-4 * (1.0 + 0.5 * (w * t).sin()));
    let pd = table("p.csv", &|t| 1e4 * (1.0 + 0.2 * (w * t + 1.0).sin()));
    let wk = |f: &str, h: &str, extra: &[&str]| {
        let mut a: Vec<String> =
            [format!("wk={f}"), format!("--input=wk.Q_u={q}"), format!("--input=wk.p_d={pd}"), "--record".into(), "wk.P_c".into()].into();
        a.extend(["--step", h].map(String::from));
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let plain = plain_fmu(dir.path(), "Windkessel");
    let fine = run(&wk(&fmu("Windkessel"), "1e-5", &[]), "fine.csv");
    let e = |h: &str, extra: &[&str]| err_against_fine(&run(&wk(&plain, h, extra), "t.csv"), &fine);
    let (mean2, mean1) = (e("2e-3", &[]), e("1e-3", &[]));
    let (held2, held1) = (e("2e-3", &["--no-extrapolation"]), e("1e-3", &["--no-extrapolation"]));
    eprintln!(
        "FIGURE tables into a plain Windkessel, P_c error (Pa) at H = 2e-3, 1e-3 s: mean {mean2:.3e} {mean1:.3e}, held {held2:.3e} {held1:.3e}"
    );
    assert!(mean2 / mean1 > 3.5 && mean1 < 3e-2, "mean over the step: second order ({mean2:.3e} {mean1:.3e})");
    assert!(held2 / held1 < 2.5 && held1 > 10.0 * mean1, "held: first order ({held2:.3e} {held1:.3e})");

    // the loop Circulation0D <-> Windkessel, both plain, against the FMUs that interpolate
    let connect = |c: &str, w: &str, h: &str, extra: &[&str]| {
        let mut a = circ_wk_args_with(c, w);
        a.extend(["--record", "wk.P_c", "--step", h].map(String::from));
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let (pc, pw) = (plain_fmu(dir.path(), "Circulation0D"), plain.clone());
    let fine = run(&connect(&fmu("Circulation0D"), &fmu("Windkessel"), "1e-5", &[]), "fine.csv");
    let e = |h: &str, extra: &[&str]| err_against_fine(&run(&connect(&pc, &pw, h, extra), "t.csv"), &fine);
    let (mean2, mean1) = (e("2e-3", &[]), e("1e-3", &[]));
    let (held2, held1) = (e("2e-3", &["--no-extrapolation"]), e("1e-3", &["--no-extrapolation"]));
    eprintln!(
        "FIGURE plain Circulation0D + Windkessel, P_c error (Pa) at H = 2e-3, 1e-3 s: mean {mean2:.3e} {mean1:.3e}, held {held2:.3e} {held1:.3e}"
    );
    for (m, h) in [(mean2, held2), (mean1, held1)] {
        assert!((m / h - 0.5).abs() < 0.1, "the mean halves the held error: {m:.3e} against {h:.3e}");
    }
    assert!((mean2 / mean1 - 2.0).abs() < 0.2 && mean1 < 12.0, "first order: {mean2:.3e} {mean1:.3e}");
}

/// Adaptive steps at --min-step (here also --step) with an estimate above the tolerance are
/// accepted and counted, up to the stop, which the last step meets exactly (the time a sum of
/// steps of 1e-3 s: 0.018000000000000009 with 0.0019999999999999914 left, split in two); above
/// --max-coupling-error they stop the run.
#[test]
fn adaptive_steps_at_the_smallest_step_are_counted_and_bounded_by_the_coupling_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let mut args = circ_wk_args();
    args.extend(
        ["--adaptive", "1e-6", "--step", "1e-3", "--min-step", "1e-3", "--stop", "0.02", "--out", out.to_str().unwrap()].map(String::from),
    );
    let o = cosim(&strs(&args));
    assert!(o.ok, "{}", o.stderr);
    assert!(
        o.stdout.contains("adaptive (tolerance 1e-6): 20 steps accepted, 0 rejected, step 1.000e-3 ... 1.000e-3 s, 20 steps at the smallest step above the tolerance"),
        "{}",
        o.stdout
    );
    assert!(o.stdout.contains("simulated 0.02 s (20 steps of 0.001 s"), "{}", o.stdout);
    let (_, rows) = read_csv(&out);
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(t.len(), 21);
    assert_eq!(*t.last().unwrap(), 0.02, "ends on the stop time");
    for w in t.windows(2) {
        assert!((w[1] - w[0] - 1e-3).abs() < 1e-12, "steps of 1e-3 s: {t:?}");
    }
    // the same steps with a bound below their estimates: the first stops the run
    args.extend(["--max-coupling-error", "1e-5"].map(String::from));
    let o = cosim(&strs(&args));
    assert!(!o.ok && o.code == Some(1), "{}", o.stderr);
    assert!(
        o.stderr.contains("in the step from t = 0 s by 0.001 s is ") && o.stderr.contains("above --max-coupling-error 1e-5"),
        "{}",
        o.stderr
    );
}

#[test]
fn a_rejected_step_leaves_both_fmus_as_they_were_bit_for_bit() {
    let opts = || RunOptions { stop: 0.8, step: 1e-4, record: Some(vec![]), ..RunOptions::default() };
    let mut a = Master::new(system("Circulation0D", 50), opts()).unwrap();
    let mut b = Master::new(system("Circulation0D", 50), opts()).unwrap();
    a.initialize().unwrap();
    b.initialize().unwrap();
    for _ in 0..30 {
        a.step(1e-4).unwrap();
        b.step(1e-4).unwrap();
    }
    // a: a long step tried and rejected, then the same steps as b
    let saved = a.save().unwrap();
    let (est, _) = a.try_step(5e-3).unwrap();
    assert!(est > 0.0);
    assert_ne!(a.values, b.values, "the tried step moved the FMUs");
    a.restore(&saved).unwrap();
    assert_eq!(a.values, b.values);
    for _ in 0..50 {
        a.step(1e-4).unwrap();
        b.step(1e-4).unwrap();
    }
    assert_eq!(a.time, b.time);
    for (x, y) in a.values.iter().zip(&b.values) {
        assert_eq!(x.to_bits(), y.to_bits());
    }
    // and every output of both FMUs (the mid-length values, the volumes) agrees bit for bit
    for k in 0..2 {
        let md = a.instances[k].fmu.md.clone();
        let vrs: Vec<u32> = md
            .variables
            .iter()
            .filter(|v| v.ty == artery_cosim::cosim::md::VarType::Real && v.causality.as_str() == "output")
            .map(|v| v.value_reference)
            .collect();
        let (mut ya, mut yb) = (vec![0.0; vrs.len()], vec![0.0; vrs.len()]);
        a.instances[k].get_real(&vrs, &mut ya).unwrap();
        b.instances[k].get_real(&vrs, &mut yb).unwrap();
        assert!(ya.iter().zip(&yb).all(|(x, y)| x.to_bits() == y.to_bits()), "{}: {ya:?} vs {yb:?}", md.model_identifier);
    }
    let _ = Algorithm::GaussSeidel;
}

/// Runs Circulation0D + Artery1D (n cells) for `stop` s; returns (time, p_mid, Q_u, summary).
fn run(n: i64, stop: f64, opts: RunOptions) -> (Vec<f64>, Vec<f64>, Vec<f64>, artery_cosim::cosim::Summary) {
    let opts = RunOptions { stop, record: Some(vec!["artery.p_mid,artery.Q_u".into()]), ..opts };
    let mut m = Master::new(system("Circulation0D", n), opts).unwrap();
    let mut csv = Vec::new();
    let s = m.run(&mut csv, "memory").unwrap();
    let (mut t, mut p, mut q) = (Vec::new(), Vec::new(), Vec::new());
    for line in String::from_utf8(csv).unwrap().lines().skip(1) {
        let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        t.push(f[0]);
        p.push(f[1]);
        q.push(f[2]);
    }
    (t, p, q, s)
}

/// max |y(t) - y_ref(t)| over the last beat (0.8 s) on the reference's points (y linearly
/// interpolated) / peak-to-peak of y_ref there.
fn last_beat_error(tr: &[f64], yr: &[f64], t: &[f64], y: &[f64]) -> f64 {
    let t_end = tr[tr.len() - 1];
    let (mut lo, mut hi, mut worst) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for (&x, &r) in tr.iter().zip(yr) {
        if x < t_end - 0.8 - 1e-12 {
            continue;
        }
        let i = t.partition_point(|&v| v < x).clamp(1, t.len() - 1);
        let w = (x - t[i - 1]) / (t[i] - t[i - 1]);
        let v = y[i - 1] + w * (y[i] - y[i - 1]);
        lo = lo.min(r);
        hi = hi.max(r);
        worst = worst.max((v - r).abs());
    }
    worst / (hi - lo)
}

#[test]
fn extrapolating_gauss_seidel_iterative_and_adaptive_at_large_steps_against_the_fine_run() {
    // two beats at n = 50 (the bench: n = 200, 4 s, docs/cosim.md); reference: iterative at 1e-4 s
    let (n, stop) = (50, 1.6);
    let reference = RunOptions { step: 1e-4, algorithm: Algorithm::Iterative, tolerance: 1e-10, ..RunOptions::default() };
    let (tr, pr, qr, _) = run(n, stop, reference);
    let err = |o: &(Vec<f64>, Vec<f64>, Vec<f64>, artery_cosim::cosim::Summary)| {
        (last_beat_error(&tr, &pr, &o.0, &o.1), last_beat_error(&tr, &qr, &o.0, &o.2))
    };
    // extrapolating Gauss-Seidel at 1e-3 s: within 1e-3 (p_mid) and 1e-2 (Q_u)
    let gs = run(n, stop, RunOptions { step: 1e-3, ..RunOptions::default() });
    let (ep, eq) = err(&gs);
    eprintln!("FIGURE gauss-seidel, extrapolated, H = 1e-3 s: p_mid {ep:.2e}, Q_u {eq:.2e}");
    assert!(ep < 1e-3 && eq < 1e-2, "p_mid {ep:.2e}, Q_u {eq:.2e}");
    // the held inputs at the same step are an order worse (the first-order coupling error)
    let held = run(n, stop, RunOptions { step: 1e-3, extrapolate: false, ..RunOptions::default() });
    let (hp, hq) = err(&held);
    eprintln!("FIGURE gauss-seidel, held, H = 1e-3 s: p_mid {hp:.2e}, Q_u {hq:.2e}");
    assert!(hp > 5.0 * ep && hq > 5.0 * eq, "held {hp:.2e} {hq:.2e} vs extrapolated {ep:.2e} {eq:.2e}");
    // iterative with IQN-ILS at 1e-3 s: at most 3 sweeps a step on average, and as accurate
    let it = run(n, stop, RunOptions { step: 1e-3, algorithm: Algorithm::Iterative, ..RunOptions::default() });
    let (ip, iq) = err(&it);
    let sweeps = it.3.iterations.as_ref().map(|s| s.sweeps as f64 / it.3.steps as f64).unwrap();
    eprintln!("FIGURE iterative (IQN-ILS), H = 1e-3 s: p_mid {ip:.2e}, Q_u {iq:.2e}, {sweeps:.2} sweeps a step");
    assert!(sweeps <= 3.0, "{sweeps} sweeps a step");
    assert!(ip < 1e-3 && iq < 1e-2, "p_mid {ip:.2e}, Q_u {iq:.2e}");
    // adaptive at tolerance 1e-3 (largest step 5e-3 s): at least 5 times fewer exchanges than 1e-4 s
    let ad = run(n, stop, RunOptions { step: 5e-3, adaptive: Some(1e-3), min_step: 1e-4, ..RunOptions::default() });
    let (ap, aq) = err(&ad);
    let stats = ad.3.adaptive.clone().unwrap();
    eprintln!(
        "FIGURE adaptive 1e-3: {} steps ({} rejected), H {:.1e} ... {:.1e} s, p_mid {ap:.2e}, Q_u {aq:.2e}",
        stats.accepted, stats.rejected, stats.min_step, stats.max_step
    );
    assert_eq!(stats.tolerance, 1e-3, "the summary reports the tolerance the run used");
    assert!(stats.accepted * 5 <= 16000, "{} exchanges", stats.accepted);
    assert!(stats.rejected > 0 && stats.max_step > 1e-3, "the step moves: {stats:?}");
    assert!(ap < 2e-3 && aq < 2e-2, "p_mid {ap:.2e}, Q_u {aq:.2e}");
    assert_eq!(*ad.0.last().unwrap(), stop, "ends on the stop time");
    // the stale inputs (the circulation steps first) were extrapolated: Q_u reached the
    // circulation at each step end closer to the segment's value than the held value was
    let mut o = RunOptions { step: 1e-3, stop: 0.8, record: Some(vec!["artery.Q_u,circulation.Q_u".into()]), ..RunOptions::default() };
    let mut cols = Vec::new();
    for extrapolate in [true, false] {
        o.extrapolate = extrapolate;
        let mut m = Master::new(system("Circulation0D", n), o.clone()).unwrap();
        let mut csv = Vec::new();
        m.run(&mut csv, "memory").unwrap();
        let rows: Vec<Vec<f64>> =
            String::from_utf8(csv).unwrap().lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
        cols.push(rows.iter().map(|r| (r[1] - r[2]).abs()).sum::<f64>() / rows.len() as f64);
    }
    eprintln!("FIGURE mean |artery.Q_u - circulation.Q_u| at the step ends: extrapolated {:.3e}, held {:.3e} m3/s", cols[0], cols[1]);
    assert!(cols[0] < 0.2 * cols[1], "{cols:?}");
}
