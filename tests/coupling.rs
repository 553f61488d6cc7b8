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
    let o = cosim(&[
        "--set",
        "artery.n_cells=200",
        "--stop",
        "4",
        "--step",
        "1e-3",
        "--algorithm",
        "jacobi",
        "--no-extrapolation",
        "--record",
        "artery.p_mid",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.ok, "the run must fail: {}", o.stdout);
    for want in ["coupling error estimate of the connection", "artery.Q_u -> circulation.Q_u", "above --max-coupling-error", "--step"] {
        assert!(o.stderr.contains(want), "`{want}` missing from: {}", o.stderr);
    }
    // the rows up to the stop are written, and they end before the swings
    let (h, rows) = read_csv(&out);
    let p = column(&h, &rows, "artery.p_mid");
    assert!(rows.len() > 10 && rows.len() < 4000, "{} rows", rows.len());
    let mmhg = 133.322_387_415;
    assert!(p.iter().all(|&x| x > 40.0 * mmhg && x < 160.0 * mmhg), "p_mid left 40..160 mmHg before the stop");
    // the same run with the check off goes on to the wrong answer (the check is what stops it)
    let off = cosim(&[
        "--set",
        "artery.n_cells=200",
        "--stop",
        "4",
        "--step",
        "1e-3",
        "--algorithm",
        "jacobi",
        "--no-extrapolation",
        "--max-coupling-error",
        "inf",
        "--record",
        "artery.p_mid",
        "--out",
        out.to_str().unwrap(),
    ]);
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
    let mut it = base.to_vec();
    it.extend(["--stop", "0.8", "--algorithm", "iterative"]);
    let o = cosim(&it);
    assert!(o.ok, "{}", o.stderr);
    let (h, rows) = read_csv(&out);
    assert_eq!(rows.len(), 8001);
    let (p, q) = (column(&h, &rows, "artery.p_mid"), column(&h, &rows, "artery.Q_u"));
    // against Gauss-Seidel on the grid where the explicit loop runs (n = 50): the same beat
    let coarse = dir.path().join("c.csv");
    let mut gs50 = base.to_vec();
    gs50[3] = "artery.n_cells=50";
    gs50[7] = coarse.to_str().unwrap();
    gs50.extend(["--stop", "0.8"]);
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
