//! The `cosim` binary on real FMUs: systems that run, the stepping order, the coupling algorithms
//! against each other, and the .ssd input.

mod cosim_support;
use cosim_support::*;

#[test]
fn circulation_with_windkessel_runs_and_writes_every_step() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let mut args = circ_wk_args();
    args.extend(["--stop", "0.8", "--out", out.to_str().unwrap()].map(String::from));
    let o = cosim(&strs(&args));
    assert!(o.ok, "{}", o.stderr);
    assert!(o.stdout.contains("simulated 0.8 s (8000 steps of 0.0001 s, gauss-seidel)"), "{}", o.stdout);
    assert!(o.stdout.contains("time in FMUs: circ ") && o.stdout.contains(", wk "), "{}", o.stdout);
    assert!(!o.stderr.contains("warning"), "all four inputs are connected: {}", o.stderr);
    let (header, rows) = read_csv(&out);
    assert_eq!(header[0], "time");
    // default record set: every output, then the connected inputs
    for c in ["circ.p_u", "circ.Q_d", "circ.V_total", "circ.Q_u", "circ.p_d", "wk.p_u", "wk.Q_d", "wk.P_c", "wk.V_in", "wk.Q_u", "wk.p_d"] {
        assert!(header.iter().any(|h| h == c), "{c} missing from {header:?}");
    }
    assert_eq!(rows.len(), 8001);
    assert_eq!(rows[0][0], 0.0);
    assert_eq!(rows[8000][0], 0.8);
    assert!(rows.iter().flatten().all(|x| x.is_finite()));
    // the connected input ends each step at its source's value (Gauss-Seidel, circ first: wk's
    // input p_d follows the line from circ's p_u at t_n to its new value at t_n+1; the FMU computes
    // u + u' h, so to round-off)
    let (pu, pd) = (column(&header, &rows, "circ.p_u"), column(&header, &rows, "wk.p_d"));
    assert!(pu.iter().zip(&pd).all(|(a, b)| (a - b).abs() <= 1e-12 * a.abs()), "wk.p_d is not circ.p_u at the step ends");
    // wk.V_in integrates the flow it was given: the line between the step ends, i.e. the trapezoid rule
    let q = column(&header, &rows, "wk.Q_u");
    let v = column(&header, &rows, "wk.V_in");
    let integral: f64 = q.windows(2).map(|w| 0.5 * (w[0] + w[1]) * 1e-4).sum();
    assert!((v[8000] - integral).abs() <= 1e-11 * integral.abs().max(1e-12), "{} vs {integral}", v[8000]);
}

#[test]
fn default_naming_connects_a_circulation_to_an_artery_interface_circulation_first() {
    // The Artery1D interface (a renamed Windkessel) connected to Circulation0D purely by names.
    let dir = tempfile::tempdir().unwrap();
    let mock = artery_mock(dir.path());
    let out = dir.path().join("r.csv");
    let o = cosim(&[
        &format!("circulation={}", fmu("Circulation0D")),
        &format!("artery={mock}"),
        "--stop",
        "0.01",
        "--no-extrapolation",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.ok, "{}", o.stderr);
    assert!(!o.stderr.contains("not connected"), "every input is matched by name: {}", o.stderr);
    let (h, rows) = read_csv(&out);
    let col = |n: &str| column(&h, &rows, n);
    // Gauss-Seidel with held inputs, circulation first: the artery's inputs at t1 are the
    // circulation's outputs at t1; the circulation's inputs at t1 are the artery's outputs at t0
    // (extrapolated inputs: tests/coupling.rs).
    assert_eq!(col("artery.p_u")[1], col("circulation.p_u")[1]);
    assert_eq!(col("artery.Q_d")[1], col("circulation.Q_d")[1]);
    assert_eq!(col("circulation.Q_u")[1], col("artery.Q_u")[0]);
    assert_eq!(col("circulation.p_d")[1], col("artery.p_d")[0]);
    // initialisation propagated the circulation's start values x3(0), x4(0) into the artery
    assert_eq!(col("artery.p_u")[0], col("circulation.p_u")[0]);
    assert_eq!(col("artery.p_u")[0], artery_cosim::circulation::CirculationParams::default().x0[2]);

    // an explicit order reverses it
    let out2 = dir.path().join("r2.csv");
    let o = cosim(&[
        &format!("circulation={}", fmu("Circulation0D")),
        &format!("artery={mock}"),
        "--stop",
        "0.01",
        "--order",
        "artery,circulation",
        "--no-extrapolation",
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert!(o.ok, "{}", o.stderr);
    let (h2, rows2) = read_csv(&out2);
    assert_eq!(column(&h2, &rows2, "circulation.Q_u")[1], column(&h2, &rows2, "artery.Q_u")[1]);
    assert_eq!(column(&h2, &rows2, "artery.p_u")[1], column(&h2, &rows2, "circulation.p_u")[0]);
}

#[test]
fn the_default_system_runs() {
    // the default system is target/fmu/{Circulation0D,Artery1D}.fmu: both must be built (a missing
    // Artery1D.fmu is a failure, not a skip; the message for a missing file: tests/cosim_errors.rs)
    fmu("Circulation0D");
    fmu("Artery1D");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let o = cosim(&["--stop", "0.002", "--set", "artery.n_cells=100", "--out", out.to_str().unwrap()]);
    assert!(o.ok, "{}", o.stderr);
    assert!(o.stdout.contains("time in FMUs: circulation ") && o.stdout.contains(", artery "), "{}", o.stdout);
    let (_, rows) = read_csv(&out);
    assert_eq!(rows.len(), 21);
}

#[test]
fn windkessel_in_place_of_the_circulation_drives_artery1d() {
    fmu("Artery1D"); // fails, with the fix, when it was not built
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    // iterative: the Windkessel's characteristic resistance R_c = 0.05 mmHg s/ml is below the
    // segment's characteristic impedance (R_c/Z_c ~ 0.74), and an explicit pressure-flow loop with
    // a partner resistance below Z_c diverges once the grid resolves the step (docs/stability.md
    // section 7); Gauss-Seidel and Jacobi stop with the coupling-error message (tests/coupling.rs)
    let o = cosim(&[
        &format!("circulation={}", fmu("Windkessel")),
        &format!("artery={}", fmu("Artery1D")),
        "--stop",
        "0.05",
        "--set",
        "artery.n_cells=100",
        "--algorithm",
        "iterative",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.ok, "{}", o.stderr);
    assert!(!o.stderr.contains("not connected"), "{}", o.stderr);
    let (h, rows) = read_csv(&out);
    assert_eq!(rows.len(), 501);
    assert!(column(&h, &rows, "artery.p_mid").iter().all(|x| x.is_finite()));
}

#[test]
fn the_first_row_shows_the_values_after_the_initial_exchange() {
    // Circulation0D is initialised first, so its inputs Q_u, p_d had only their start values when
    // Artery1D took its equilibrium; row 0 must show the connected values (as libcosim does)
    fmu("Artery1D"); // fails, with the fix, when it was not built
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let o = cosim(&["--stop", "0.001", "--set", "artery.n_cells=100", "--out", out.to_str().unwrap()]);
    assert!(o.ok, "{}", o.stderr);
    let (h, rows) = read_csv(&out);
    for (input, source) in [("circulation.p_d", "artery.p_d"), ("circulation.Q_u", "artery.Q_u"), ("artery.p_u", "circulation.p_u")] {
        let (a, b) = (column(&h, &rows, input)[0], column(&h, &rows, source)[0]);
        assert_eq!(a, b, "t = 0: {input} = {a} but its source {source} = {b}");
    }
    // the start value of circulation.p_d (x3(0)) is not what the segment's equilibrium gives
    let start = 10528.32;
    assert!((column(&h, &rows, "circulation.p_d")[0] - start).abs() > 1.0);
}

#[test]
fn an_fmu_stepped_before_its_source_is_initialised_at_the_source_value() {
    // --order artery,circulation: the segment comes first, so the first initialisation pass gives it
    // only its start value p_u = 95 mmHg; the second pass gives it x3(0) = 79 mmHg before it leaves
    // initialisation mode, so its static state is the one at x3 (docs/stability.md section 7)
    fmu("Artery1D"); // fails, with the fix, when it was not built
    let dir = tempfile::tempdir().unwrap();
    let row0 = |order: &[&str], tag: &str| {
        let out = dir.path().join(format!("{tag}.csv"));
        let mut args = vec!["--stop", "0.001", "--set", "artery.n_cells=50", "--out", out.to_str().unwrap()];
        args.extend_from_slice(order);
        let o = cosim(&args);
        assert!(o.ok, "{}", o.stderr);
        let (h, rows) = read_csv(&out);
        (column(&h, &rows, "artery.p_u")[0], column(&h, &rows, "artery.p_d")[0], column(&h, &rows, "artery.Q_u")[0])
    };
    let (pu, pd, qu) = row0(&["--order", "artery,circulation"], "a");
    let default = row0(&[], "d");
    assert_eq!((pu, pd, qu), default, "t = 0 row with the segment first differs from the default order");
    // equilibrated at x3(0) = 10528.32 Pa less the dynamic head (a few Pa), not at 95 mmHg = 12665.6 Pa
    assert!((pd - 10528.32).abs() < 50.0, "p_d(0) = {pd}");
}

fn run_exchange(dir: &std::path::Path, tag: &str, extra: &[&str]) -> (Vec<String>, Vec<Vec<f64>>, String) {
    let out = dir.join(format!("{tag}.csv"));
    let mut args = circ_wk_args();
    args.extend(["--stop", "0.4", "--record", "circ.p_u,circ.Q_d,wk.p_u,wk.Q_d", "--out", out.to_str().unwrap()].map(String::from));
    args.extend(extra.iter().map(|s| s.to_string()));
    let o = cosim(&strs(&args));
    assert!(o.ok, "{}", o.stderr);
    let (h, r) = read_csv(&out);
    (h, r, o.stdout)
}

/// Largest relative difference over the exchanged variables, at the communication points both
/// runs share (`stride_b` rows of `b` per row of `a`).
fn diff(a: &(Vec<String>, Vec<Vec<f64>>, String), b: &(Vec<String>, Vec<Vec<f64>>, String), stride_a: usize, stride_b: usize) -> f64 {
    let mut worst: f64 = 0.0;
    for name in ["circ.p_u", "circ.Q_d", "wk.Q_d"] {
        let x: Vec<f64> = column(&a.0, &a.1, name).into_iter().step_by(stride_a).collect();
        let y: Vec<f64> = column(&b.0, &b.1, name).into_iter().step_by(stride_b).collect();
        let n = x.len().min(y.len());
        worst = worst.max(max_rel_diff(&x[..n], &y[..n]));
    }
    worst
}

/// One beat (0.8 s) of the default coupled system Circulation0D + Artery1D (n = 50, communication
/// step `h`, the segment's dt_max = 1e-4 s), recording the exchanged values and the two volumes.
fn run_coupled(dir: &std::path::Path, tag: &str, h: &str, extra: &[&str]) -> (Vec<String>, Vec<Vec<f64>>, String) {
    let out = dir.join(format!("{tag}.csv"));
    let mut args = vec![format!("circulation={}", fmu("Circulation0D")), format!("artery={}", fmu("Artery1D"))];
    args.extend(
        [
            "--stop",
            "0.8",
            "--step",
            h,
            "--set",
            "artery.n_cells=50",
            "--record",
            "circulation.p_u,circulation.Q_d,artery.Q_u,artery.p_d,circulation.V_total,artery.V_segment",
            "--out",
            out.to_str().unwrap(),
        ]
        .map(String::from),
    );
    args.extend(extra.iter().map(|s| s.to_string()));
    let o = cosim(&strs(&args));
    assert!(o.ok, "{}", o.stderr);
    let (hd, r) = read_csv(&out);
    (hd, r, o.stdout)
}

/// `diff` over the coupled system's exchanged values.
fn diff_coupled(a: &(Vec<String>, Vec<Vec<f64>>, String), b: &(Vec<String>, Vec<Vec<f64>>, String)) -> f64 {
    let mut worst: f64 = 0.0;
    for name in ["circulation.p_u", "circulation.Q_d", "artery.Q_u", "artery.p_d"] {
        worst = worst.max(max_rel_diff(&column(&a.0, &a.1, name), &column(&b.0, &b.1, name)));
    }
    worst
}

/// The coupled system as a system: one beat with each algorithm (Gauss-Seidel, Jacobi, iterative),
/// held and extrapolated inputs. The blood volume V = V_total (Circulation0D: its compartments only;
/// coupled, C2 x3' = x2 - Q_u and x4 flows into C3, so V_total' = Q_d - Q_u) + V_segment is conserved
/// up to the coupling error: each side integrates the other's flow as its input model, not as the
/// other side's output, and over a step a held input differs from the true signal by at most the
/// signal's variation on that step, so |V(t) - V(0)| <= h (TV(Q_u) + TV(Q_d)) (TV: total variation
/// over the run, from the recorded samples). Linear extrapolation is second order: its error is
/// below 1 % of that bound. Measured (h = 1e-4 s): held 4.2e-9 .. 6.2e-9 m^3 against the bound
/// 4.6e-8; extrapolated 0.8e-11 .. 1.5e-11 m^3.
#[test]
fn coupled_beat_with_each_algorithm_conserves_blood_volume_to_the_coupling_error() {
    let dir = tempfile::tempdir().unwrap();
    let h = 1e-4;
    let mut runs = Vec::new();
    for alg in ["gauss-seidel", "jacobi", "iterative"] {
        for held in [true, false] {
            let mut extra = vec!["--algorithm", alg];
            if held {
                extra.push("--no-extrapolation");
            }
            let r = run_coupled(dir.path(), &format!("{alg}{held}"), "1e-4", &extra);
            assert_eq!(r.1.len(), 8001, "{alg}: one beat of 8000 steps");
            let col = |n: &str| column(&r.0, &r.1, n);
            let (v0d, vseg, qu, qd) = (col("circulation.V_total"), col("artery.V_segment"), col("artery.Q_u"), col("circulation.Q_d"));
            let tv = |q: &[f64]| q.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>();
            let bound = h * (tv(&qu) + tv(&qd));
            let drift = v0d.iter().zip(&vseg).map(|(a, b)| (a + b - v0d[0] - vseg[0]).abs()).fold(0.0, f64::max);
            let swing = vseg.iter().map(|v| (v - vseg[0]).abs()).fold(0.0, f64::max);
            eprintln!(
                "FIGURE coupled beat, {alg}, {}: max |V - V(0)| = {drift:.3e} m^3, bound h TV = {bound:.3e} m^3, segment volume swing {swing:.3e} m^3, stroke (max Q_u) {:.1} ml/s",
                if held { "held" } else { "extrapolated" },
                qu.iter().cloned().fold(f64::MIN, f64::max) * 1e6
            );
            assert!(qu.iter().chain(&qd).all(|x| x.is_finite()));
            assert!(swing > 1e-7, "the segment must exchange volume over the beat: {swing}");
            assert!(drift < bound, "{alg}: volume drift {drift} above the coupling-error bound {bound}");
            if !held {
                assert!(drift < 1e-2 * bound, "{alg}, extrapolated: drift {drift} not second order (bound {bound})");
            }
            runs.push(((alg, held), r));
        }
    }
    // the three algorithms solve the same problem: they agree to the coupling error
    for held in [true, false] {
        let get = |a: &str| &runs.iter().find(|((x, hh), _)| *x == a && *hh == held).unwrap().1;
        let (gs, ja, it) = (get("gauss-seidel"), get("jacobi"), get("iterative"));
        let (d_gj, d_gi) = (diff_coupled(gs, ja), diff_coupled(gs, it));
        eprintln!("FIGURE coupled beat, held = {held}: GS vs Jacobi {d_gj:.3e}, GS vs iterative {d_gi:.3e}");
        assert!(d_gj < if held { 5e-3 } else { 1e-4 }, "GS vs Jacobi {d_gj}");
        assert!(d_gi < if held { 5e-3 } else { 1e-4 }, "GS vs iterative {d_gi}");
    }
}

#[test]
fn jacobi_and_gauss_seidel_differ_at_first_order_held_and_second_order_extrapolated() {
    let dir = tempfile::tempdir().unwrap();
    let pair = |h: &str, extra: &[&str]| {
        let mut g = vec!["--step", h];
        g.extend_from_slice(extra);
        let mut j = g.clone();
        j.extend(["--algorithm", "jacobi"]);
        let tag = format!("{h}{}", extra.len());
        diff(&run_exchange(dir.path(), &format!("gs{tag}"), &g), &run_exchange(dir.path(), &format!("ja{tag}"), &j), 1, 1)
    };
    let (h1, h2) = (pair("1e-4", &["--no-extrapolation"]), pair("2e-4", &["--no-extrapolation"]));
    let (e1, e2) = (pair("1e-4", &[]), pair("2e-4", &[]));
    eprintln!(
        "FIGURE jacobi vs gauss-seidel, max relative difference of the exchanged values over 0.4 s: held: h = 1e-4: {h1:.3e}, 2e-4: {h2:.3e} (ratio {:.3}); extrapolated: {e1:.3e}, {e2:.3e} (ratio {:.3})",
        h2 / h1,
        e2 / e1
    );
    assert!(h1 > 0.0 && e1 > 0.0, "the two algorithms must differ");
    assert!(h1 < 1e-2, "difference {h1} too large for a coupling error at h = 1e-4");
    assert!((1.7..2.3).contains(&(h2 / h1)), "held inputs: the difference should be O(h): ratio {}", h2 / h1);
    assert!((3.4..4.6).contains(&(e2 / e1)), "extrapolated inputs: the difference should be O(h^2): ratio {}", e2 / e1);
    assert!(e1 < 0.1 * h1, "extrapolation must be much closer: {e1} vs {h1}");

    // the coupled system Circulation0D + Artery1D, one beat at n = 50 (measured: held 1.65e-3 at
    // h = 1e-4, 3.32e-3 at 2e-4, ratio 2.01; extrapolated 1.78e-5, 5.66e-5, ratio 3.17: between first
    // and second order, ~1.7, not the Windkessel partner's clean 4; the largest difference is in
    // Q_u, the segment's inlet flow, at a time that moves with h)
    let pair = |h: &str, extra: &[&str]| {
        let mut j = extra.to_vec();
        j.extend(["--algorithm", "jacobi"]);
        let tag = format!("c{h}{}", extra.len());
        diff_coupled(&run_coupled(dir.path(), &format!("gs{tag}"), h, extra), &run_coupled(dir.path(), &format!("ja{tag}"), h, &j))
    };
    let (h1, h2) = (pair("1e-4", &["--no-extrapolation"]), pair("2e-4", &["--no-extrapolation"]));
    let (e1, e2) = (pair("1e-4", &[]), pair("2e-4", &[]));
    eprintln!(
        "FIGURE coupled Circulation0D + Artery1D, jacobi vs gauss-seidel over one beat: held: h = 1e-4: {h1:.3e}, 2e-4: {h2:.3e} (ratio {:.3}); extrapolated: {e1:.3e}, {e2:.3e} (ratio {:.3})",
        h2 / h1,
        e2 / e1
    );
    assert!(h1 > 0.0 && e1 > 0.0, "the two algorithms must differ");
    assert!((1.7..2.3).contains(&(h2 / h1)), "coupled, held inputs: the difference should be O(h): ratio {}", h2 / h1);
    assert!((2.8..4.6).contains(&(e2 / e1)), "coupled, extrapolated inputs: the difference should be O(h^1.5..2): ratio {}", e2 / e1);
    assert!(e1 < 0.02 * h1, "coupled: extrapolation must be much closer: {e1} vs {h1}");
}

#[test]
fn iterative_converges_and_gauss_seidel_and_jacobi_sweeps_meet() {
    let dir = tempfile::tempdir().unwrap();
    let it_gs = run_exchange(dir.path(), "itgs", &["--algorithm", "iterative", "--tolerance", "1e-12", "--max-iterations", "30"]);
    let it_ja = run_exchange(
        dir.path(),
        "itja",
        &["--algorithm", "iterative", "--sweep", "jacobi", "--tolerance", "1e-12", "--max-iterations", "30"],
    );
    let gs = run_exchange(dir.path(), "gs", &[]);
    let ja = run_exchange(dir.path(), "ja", &["--algorithm", "jacobi"]);
    for s in [&it_gs.2, &it_ja.2] {
        assert!(s.contains("(0 steps not converged"), "{s}");
    }
    let mean = |s: &str| -> f64 {
        let i = s.find("iterations per step: mean ").unwrap() + "iterations per step: mean ".len();
        s[i..].split(',').next().unwrap().parse().unwrap()
    };
    let d_iter = diff(&it_gs, &it_ja, 1, 1);
    let d_plain = diff(&gs, &ja, 1, 1);
    let d_gs = diff(&gs, &it_gs, 1, 1);
    let d_ja = diff(&ja, &it_gs, 1, 1);
    eprintln!(
        "FIGURE iterative (tol 1e-12): mean iterations per step {:.2} (gauss-seidel sweeps), {:.2} (jacobi sweeps); iterated GS vs iterated Jacobi {d_iter:.3e}; plain GS vs plain Jacobi {d_plain:.3e}; GS vs iterated {d_gs:.3e}; Jacobi vs iterated {d_ja:.3e}",
        mean(&it_gs.2),
        mean(&it_ja.2)
    );
    assert!(d_iter < 1e-8, "both sweeps must reach the same fixed point: {d_iter}");
    assert!(d_iter < 1e-4 * d_plain);
    assert!(d_gs < d_plain && d_ja < d_plain * 1.5);
}

#[test]
fn an_ssd_file_gives_the_same_run_as_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let ssd = dir.path().join("system.ssd");
    std::fs::write(
        &ssd,
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="circ-wk">
  <ssd:System name="root">
    <ssd:Elements>
      <ssd:Component name="circ" source="{}" type="application/x-fmu-sharedlibrary"/>
      <ssd:Component name="wk" source="{}" type="application/x-fmu-sharedlibrary">
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="p">
                <ssv:Parameters>
                  <ssv:Parameter name="R_c"><ssv:Real value="1e7"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="circ" startConnector="p_u" endElement="wk" endConnector="p_d"/>
      <ssd:Connection startElement="wk" startConnector="Q_d" endElement="circ" endConnector="Q_u"/>
      <ssd:Connection startElement="wk" startConnector="p_u" endElement="circ" endConnector="p_d"/>
      <ssd:Connection startElement="circ" startConnector="Q_d" endElement="wk" endConnector="Q_u"/>
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>"#,
            fmu("Circulation0D"),
            fmu("Windkessel")
        ),
    )
    .unwrap();
    let a = dir.path().join("a.csv");
    let o = cosim(&["--ssd", ssd.to_str().unwrap(), "--stop", "0.1", "--out", a.to_str().unwrap()]);
    assert!(o.ok, "{}", o.stderr);
    let b = dir.path().join("b.csv");
    let mut args = circ_wk_args();
    args.extend(["--set", "wk.R_c=1e7", "--stop", "0.1", "--out", b.to_str().unwrap()].map(String::from));
    assert!(cosim(&strs(&args)).ok);
    assert_eq!(std::fs::read_to_string(&a).unwrap(), std::fs::read_to_string(&b).unwrap());
    let c = dir.path().join("c.csv");
    let mut args = circ_wk_args();
    args.extend(["--stop", "0.1", "--out", c.to_str().unwrap()].map(String::from));
    assert!(cosim(&strs(&args)).ok);
    assert_ne!(std::fs::read_to_string(&a).unwrap(), std::fs::read_to_string(&c).unwrap(), "the .ssd parameter must take effect");
}

#[test]
fn without_a_cycle_the_fmu_that_feeds_the_other_steps_first() {
    // wk -> circ only (circ given first): Gauss-Seidel must step wk first, so circ's input p_d at
    // t1 is wk's p_u at t1.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let o = cosim(&[
        &format!("circ={}", fmu("Circulation0D")),
        &format!("wk={}", fmu("Windkessel")),
        "--connect",
        "wk.p_u=circ.p_d",
        "--stop",
        "0.01",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.ok, "{}", o.stderr);
    let (h, rows) = read_csv(&out);
    let (pd, pu) = (column(&h, &rows, "circ.p_d"), column(&h, &rows, "wk.p_u"));
    assert_eq!(pd, pu);
    assert_ne!(pu[1], pu[0], "the prescribed pressure moves between t0 and t1");
}

#[test]
fn csv_and_set_values_are_in_si_whatever_unit_the_fmu_declares() {
    // The same binary, its description declaring p_u and P_c0 in kPa: the CSV shows p_u in Pa
    // (1000 x the FMU's number) and --set P_c0 (Pa) reaches the FMU as kPa.
    let dir = tempfile::tempdir().unwrap();
    let kpa = dir.path().join("kpa.fmu");
    with_model_description(&fmu("Windkessel"), &kpa, |x| set_unit(&set_unit(&x, "p_u", "kPa"), "P_c0", "kPa"));
    let run = |path: &str, tag: &str, set: &str| {
        let out = dir.path().join(format!("{tag}.csv"));
        let o =
            cosim(&[&format!("wk={path}"), "--stop", "0.001", "--set", set, "--record", "wk.p_u,wk.P_c", "--out", out.to_str().unwrap()]);
        assert!(o.ok, "{}", o.stderr);
        read_csv(&out).1
    };
    let plain = run(&fmu("Windkessel"), "plain", "wk.P_c0=12000");
    let scaled = run(kpa.to_str().unwrap(), "kpa", "wk.P_c0=12000");
    assert_eq!(plain[0][2], 12000.0);
    assert_eq!(scaled[0][2], 12.0, "P_c0 = 12000 Pa reaches the FMU as 12 kPa");
    assert_eq!(scaled[3][1], 1000.0 * plain[3][1]);
    // a unit with an offset (SI = factor x value + offset): P_c declared in Pa + 50
    let offset = dir.path().join("offset.fmu");
    with_model_description(&fmu("Windkessel"), &offset, |x| {
        set_unit(&x, "P_c", "Pa50").replacen(
            r#"<Unit name="Pa">"#,
            r#"<Unit name="Pa50"><BaseUnit kg="1" m="-1" s="-2" offset="50.0"/></Unit><Unit name="Pa">"#,
            1,
        )
    });
    let shifted = run(offset.to_str().unwrap(), "offset", "wk.P_c0=12000");
    for (a, b) in shifted.iter().zip(&plain) {
        assert_eq!((a[1], a[2]), (b[1], b[2] + 50.0), "P_c shifted by the offset, p_u as it was");
    }
}

#[test]
fn ssd_parameters_from_a_referenced_ssv_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("params.ssv"),
        r#"<?xml version="1.0"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="p">
  <ssv:Parameters><ssv:Parameter name="P_c0"><ssv:Real value="9000"/></ssv:Parameter></ssv:Parameters>
</ssv:ParameterSet>"#,
    )
    .unwrap();
    let ssd = dir.path().join("s.ssd");
    std::fs::write(
        &ssd,
        format!(
            r#"<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="s">
  <ssd:System name="root"><ssd:Elements>
    <ssd:Component name="wk" source="{}"><ssd:ParameterBindings><ssd:ParameterBinding source="params.ssv"/></ssd:ParameterBindings></ssd:Component>
  </ssd:Elements></ssd:System>
</ssd:SystemStructureDescription>"#,
            fmu("Windkessel")
        ),
    )
    .unwrap();
    let out = dir.path().join("r.csv");
    let o = cosim(&["--ssd", ssd.to_str().unwrap(), "--stop", "0.001", "--record", "wk.P_c", "--out", out.to_str().unwrap()]);
    assert!(o.ok, "{}", o.stderr);
    assert_eq!(read_csv(&out).1[0][1], 9000.0);
    // the command line's --set wins over the .ssd
    let o = cosim(&[
        "--ssd",
        ssd.to_str().unwrap(),
        "--set",
        "wk.P_c0=9500",
        "--stop",
        "0.001",
        "--record",
        "wk.P_c",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.ok, "{}", o.stderr);
    assert_eq!(read_csv(&out).1[0][1], 9500.0);
}

#[test]
fn info_lists_the_variables_of_an_fmu() {
    let o = cosim_raw(&["info", &fmu("Windkessel")]);
    assert!(o.ok, "{}", o.stderr);
    assert!(
        o.stdout.starts_with("Windkessel (FMI 2.0, modelIdentifier Windkessel, GUID {cf16c1fe-c582-4bff-9f10-adf24e9f37eb})"),
        "{}",
        o.stdout
    );
    assert!(o.stdout.contains("p_d          input       Real     Pa"), "{}", o.stdout);
    let o = cosim_raw(&["info", "/nonexistent.fmu"]);
    assert_eq!(o.code, Some(1));
    assert!(o.stderr.contains("/nonexistent.fmu: no such file"));
}

#[test]
fn write_ssp_then_read_it_back_gives_the_same_run() {
    let dir = tempfile::tempdir().unwrap();
    let (ssp, a, b) = (dir.path().join("system.ssp"), dir.path().join("a.csv"), dir.path().join("b.csv"));
    let mut args = circ_wk_args();
    args.extend(["--set", "wk.R_c=1.1e7", "--set", "circ.coupled=true", "--stop", "0.2", "--step", "1e-3"].map(String::from));
    let mut first = args.clone();
    first.extend(["--write-ssp", ssp.to_str().unwrap(), "--out", a.to_str().unwrap()].map(String::from));
    let o = cosim(&strs(&first));
    assert!(o.ok, "{}", o.stderr);
    assert!(o.stderr.contains(&format!("wrote the system to {}", ssp.display())), "{}", o.stderr);
    // the archive: the .ssd and both FMUs
    let mut z = zip::ZipArchive::new(std::fs::File::open(&ssp).unwrap()).unwrap();
    let mut names: Vec<String> = z.file_names().map(|n| n.unwrap().to_string()).collect();
    names.sort();
    assert_eq!(names, ["SystemStructure.ssd", "resources/Circulation0D.fmu", "resources/Windkessel.fmu"]);
    let mut ssd = String::new();
    std::io::Read::read_to_string(&mut z.by_name("SystemStructure.ssd").unwrap(), &mut ssd).unwrap();
    assert!(ssd.contains(r#"<ssv:Parameter name="R_c"><ssv:Real value="11000000.0"/></ssv:Parameter>"#), "{ssd}");
    assert!(ssd.contains(r#"<ssv:Parameter name="coupled"><ssv:Boolean value="true"/></ssv:Parameter>"#), "{ssd}");
    assert!(ssd.contains(r#"<ssd:Connection startElement="circ" startConnector="p_u" endElement="wk" endConnector="p_d"/>"#), "{ssd}");
    // the archive alone (nothing else on the command line) runs the very system
    let o = cosim(&["--ssd", ssp.to_str().unwrap(), "--stop", "0.2", "--step", "1e-3", "--out", b.to_str().unwrap()]);
    assert!(o.ok, "{}", o.stderr);
    assert_eq!(std::fs::read_to_string(&a).unwrap(), std::fs::read_to_string(&b).unwrap());
}

/// The `--set`s of the benchmark's CCA in Artery1D (tube law, flow inlet; `outlet` 1: the
/// in-unit Windkessel, 0: the outlet flow from a partner), at n = 32 and internal steps of `dt`.
fn cca_artery_args(outlet: u8, dt: &str) -> Vec<String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let table = root.join("../shared/benchmarks/boileau2015/cca/inflow_Q_m3s.csv");
    assert!(table.exists(), "the benchmark data ../shared/benchmarks/boileau2015 is beside the repository");
    let mut args: Vec<String> = vec![
        format!("artery={}", fmu("Artery1D")),
        "--input".into(),
        format!("artery.Q_in={}", table.display()),
        "--input-period".into(),
        "1.1".into(),
    ];
    let outlet = format!("outlet={outlet}");
    let dt_max = format!("dt_max={dt}");
    for s in [
        "wall_law=1",
        "inlet=1",
        &outlet,
        "E=700e3",
        "h=0.3e-3",
        "r_d=3e-3",
        "P_dia=10933",
        "zeta=2",
        "L=0.126",
        "L_star=0.126",
        "rho=1060",
        "mu=0.004",
        "n_cells=32",
        &dt_max,
        "R1=2.4875e8",
        "C=1.7529e-10",
        "R2=1.8697e9",
        "p_out=0",
        "p_u=10933",
    ] {
        args.extend(["--set".into(), format!("artery.{s}")]);
    }
    args.extend(["--step", dt, "--record", "artery.p_mid,artery.Q_u", "--out"].map(String::from));
    args
}

fn run_cca(mut args: Vec<String>, out: &std::path::Path) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    args.push(out.to_str().unwrap().into());
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = cosim(&refs);
    assert!(o.ok, "{}", o.stderr);
    assert!(!o.stderr.contains("warning: input artery"), "the modes' unread inputs are no warning: {}", o.stderr);
    let (h, rows) = read_csv(out);
    (column(&h, &rows, "time"), column(&h, &rows, "artery.p_mid"), column(&h, &rows, "artery.Q_u"))
}

/// The benchmark's CCA as one FMU in cosim: Artery1D with the tube law, the flow inlet fed from
/// the benchmark's inflow table (`--input`, periodic) and the Windkessel outlet, against the
/// network runner on the same case (the Fourier inflow itself): the last of 5 periods agrees to
/// 2e-5 in P_mid and 1e-4 in Q_u (the 1 ms table's linear interpolation).
#[test]
fn the_cca_through_cosim_with_an_input_table_is_the_network_runner() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = cca_artery_args(1, "5e-4");
    args.splice(0..0, ["--stop".to_string(), "5.5".to_string()]);
    let (t, p, q) = run_cca(args, &dir.path().join("r.csv"));
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("scripts/benchmark/networks/cca.json")).unwrap();
    let mut net = artery_cosim::network::Network::from_json(&text).unwrap();
    let (mut worst_p, mut worst_q, mut p_max, mut q_max) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 1..=11000 {
        net.step().unwrap();
        if k > 8800 {
            let s = net.sites(0);
            let i = t.iter().position(|&x| (x - net.time).abs() < 1e-9).unwrap();
            worst_p = worst_p.max((p[i] - s[1]).abs());
            worst_q = worst_q.max((q[i] - s[3]).abs());
            p_max = p_max.max(s[1].abs());
            q_max = q_max.max(s[3].abs());
        }
    }
    assert!(worst_p <= 2e-5 * p_max, "P_mid differs by {worst_p} Pa");
    assert!(worst_q <= 1e-4 * q_max, "Q_u differs by {worst_q} m^3/s");
}

/// The CCA's Windkessel as a separate FMU (the Windkessel FMU, R_c = R1 = Z_c), coupled explicitly
/// (Gauss-Seidel, extrapolated inputs) at H = dt = 0.1 ms: below the guaranteed-dissipative bound
/// of 4 Z_c, measured stable (docs/benchmark.md section 2); the fifth period is within 1e-4 of the
/// in-unit Windkessel's (the explicit lag) and the start's coupling error needs the stop raised.
#[test]
fn the_ccas_windkessel_as_an_fmu_coupled_explicitly_is_stable() {
    let dir = tempfile::tempdir().unwrap();
    let mut wk = cca_artery_args(0, "1e-4");
    wk.splice(
        0..0,
        ["--stop", "5.5", "--max-coupling-error", "inf", "--connect", "artery.p_d=wk.p_d", "--connect", "wk.Q_d=artery.Q_d"]
            .map(String::from),
    );
    wk.insert(0, format!("wk={}", fmu("Windkessel")));
    for s in ["R_c=2.4875e8", "C=1.7529e-10", "R_p=1.8697e9", "p_out=0", "P_c0=10933", "p_d=10933", "p_d_max=1e6"] {
        wk.splice(1..1, ["--set".to_string(), format!("wk.{s}")]);
    }
    let (t, p, _) = run_cca(wk, &dir.path().join("wk.csv"));
    let mut inner = cca_artery_args(1, "1e-4");
    inner.splice(0..0, ["--stop".to_string(), "5.5".to_string()]);
    let (t2, p2, _) = run_cca(inner, &dir.path().join("in.csv"));
    assert_eq!(t.len(), t2.len());
    let last = t.iter().position(|&x| x >= 4.4 - 1e-9).unwrap();
    let peak = p2[last..].iter().cloned().fold(0.0f64, f64::max);
    let worst = p[last..].iter().zip(&p2[last..]).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(p.iter().all(|x| x.is_finite()));
    assert!(worst <= 1e-4 * peak, "explicit Windkessel FMU against the in-unit one: {worst} Pa");
}
