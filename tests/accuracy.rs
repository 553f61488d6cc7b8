//! `cosim run --accuracy TOL` end to end (issue 10, item 4) and the segment's error control in the
//! coupled case: the error of the last beat against a much finer periodic run falls as TOL (or
//! rtol) falls and stays within what TOL promises. The finer run: n = 200, dt = H = 1e-4 s,
//! periodic to 1e-5 (the work-precision bench measures it within 1.1e-5 / 1.0e-4 of the reference,
//! docs/results.md), so it resolves errors of 1e-4 and more.

mod cosim_support;
use cosim_support::*;

const SIGNALS: [&str; 4] = ["artery.p_mid", "artery.R_mid", "artery.u_mid", "artery.Q_u"];
const T: f64 = 0.8;

/// `cosim run ARGS --record SIGNALS --out DIR/name.csv`: time and the four signals.
fn run(dir: &std::path::Path, name: &str, args: &[&str]) -> (Vec<f64>, Vec<Vec<f64>>, String) {
    let out = dir.join(format!("{name}.csv"));
    let mut all = args.to_vec();
    let rec = SIGNALS.join(",");
    let o = out.display().to_string();
    all.extend_from_slice(&["--record", &rec, "--out", &o]);
    let r = cosim(&all);
    assert!(r.ok, "{name}: {}", r.stderr);
    let (h, rows) = read_csv(&out);
    let t = column(&h, &rows, "time");
    (t, SIGNALS.iter().map(|s| column(&h, &rows, s)).collect(), format!("{}{}", r.stdout, r.stderr))
}

fn interp(t: &[f64], y: &[f64], x: f64) -> f64 {
    let i = t.partition_point(|&v| v < x).clamp(1, t.len() - 1);
    let w = (x - t[i - 1]) / (t[i] - t[i - 1]);
    y[i - 1] + w * (y[i] - y[i - 1])
}

/// The last beat of `a` against the last beat of `b` (by phase), each signal: max |a - b| / peak-to-peak of b.
fn errors(a: &(Vec<f64>, Vec<Vec<f64>>, String), b: &(Vec<f64>, Vec<Vec<f64>>, String)) -> [f64; 4] {
    let (ta, tb) = (&a.0, &b.0);
    let (sa, sb) = (ta.last().unwrap() - T, tb.last().unwrap() - T);
    std::array::from_fn(|k| {
        let (mut lo, mut hi, mut worst) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        for (i, &t) in tb.iter().enumerate() {
            if t < sb - 1e-9 {
                continue;
            }
            let r = b.1[k][i];
            lo = lo.min(r);
            hi = hi.max(r);
            worst = worst.max((interp(ta, &a.1[k], t - sb + sa) - r).abs());
        }
        worst / (hi - lo)
    })
}

#[test]
fn accuracy_meets_what_it_promises_and_falls_with_the_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    let fine = run(
        dir.path(),
        "fine",
        &[
            "--set",
            "artery.n_cells=200",
            "--set",
            "artery.dt_max=1e-4",
            "--step",
            "1e-4",
            "--periodic",
            "1e-5",
            "--periodic-monitor",
            &SIGNALS.join(","),
            "--stop",
            "0.8",
        ],
    );
    let mut last = [f64::INFINITY; 4];
    for tol in [1e-2, 1e-3, 1e-4] {
        let a = run(dir.path(), &format!("acc{tol:e}"), &["--accuracy", &format!("{tol:e}")]);
        assert!(a.2.contains(&format!("--accuracy {tol:e}: n_cells = ")), "{}", a.2);
        let e = errors(&a, &fine);
        println!("--accuracy {tol:e}: p_mid {:.2e}, R_mid {:.2e}, u_mid {:.2e}, Q_u {:.2e}", e[0], e[1], e[2], e[3]);
        assert!(e[0] <= tol && e[1] <= tol && e[2] <= 10.0 * tol && e[3] <= 10.0 * tol, "--accuracy {tol:e}: {e:?}");
        // (1e-2 and 1e-3 pick the same grid, only the periodic search differs: u_mid, Q_u stay)
        if tol < 1e-2 {
            assert!(e[0] < last[0] && e[1] < last[1] && e[2] < 1.05 * last[2], "--accuracy {tol:e}: {e:?} did not fall from {last:?}");
        }
        last = e;
    }
}

#[test]
fn accuracy_refuses_what_contradicts_it() {
    for (args, what) in [
        (vec!["--accuracy", "1e-3", "--step", "1e-3"], "--step"),
        (vec!["--accuracy", "1e-3", "--periodic", "1e-4"], "--periodic"),
        (vec!["--accuracy", "1e-3", "--set", "artery.n_cells=100"], "artery.n_cells"),
        (vec!["--accuracy", "1e-7"], "below the smallest measured accuracy"),
        (vec!["--accuracy", "0"], "must be a positive number"),
    ] {
        let r = cosim(&args);
        assert!(!r.ok && r.stderr.contains(what), "{args:?}: {}", r.stderr);
    }
}

/// The segment's rtol in the coupled case (n = 50, H = 0.5 ms, each run in its periodic state to
/// 1e-4): the error against the same coupling with fixed internal steps of 25 us falls as rtol
/// falls. (At H = 1 ms the 25 us reference grows until the coupling check stops it at t = 30.6 s:
/// without the damping of larger internal steps the explicit loop at that H is unstable.)
#[test]
fn the_coupled_error_falls_with_the_segments_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    let base = [
        "--set",
        "artery.n_cells=50",
        "--step",
        "5e-4",
        "--stop",
        "0.8",
        "--periodic",
        "1e-4",
        "--periodic-monitor",
        "artery.p_mid,artery.R_mid",
    ];
    let with = |extra: &[&'static str]| -> Vec<&str> { base.iter().copied().chain(extra.iter().copied()).collect() };
    let reference = run(dir.path(), "ref", &with(&["--set", "artery.dt_max=2.5e-5"]));
    let mut last = f64::INFINITY;
    for (name, rtol) in [("r7", "artery.rtol=1e-7"), ("r8", "artery.rtol=1e-8"), ("r9", "artery.rtol=1e-9")] {
        let a = run(dir.path(), name, &with(&["--set", "artery.dt_max=5e-4", "--set", rtol]));
        let e = errors(&a, &reference);
        println!("{rtol}: p_mid {:.2e}, R_mid {:.2e}, u_mid {:.2e}, Q_u {:.2e}", e[0], e[1], e[2], e[3]);
        assert!(e[0] < 0.7 * last, "{rtol}: p_mid error {:e} did not fall from {last:e}", e[0]);
        last = e[0];
    }
}
