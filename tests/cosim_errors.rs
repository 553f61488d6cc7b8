//! Every way a `cosim run` can go wrong gives a clear message and a non-zero exit (and no panic).

mod cosim_support;
use cosim_support::*;

fn fails_with(args: &[&str], expected: &[&str]) -> Output {
    // never write the default cosim.csv into the repository
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let mut args = args.to_vec();
    if !args.contains(&"--out") {
        args.extend(["--out", out.to_str().unwrap()]);
    }
    let o = cosim(&args);
    assert!(!o.ok, "expected a failure: {}", o.stdout);
    assert_eq!(o.code, Some(1), "exit code 1 (not a panic's 101): {}", o.stderr);
    assert!(!o.stderr.contains("panicked"), "{}", o.stderr);
    for e in expected {
        assert!(o.stderr.contains(e), "expected {e:?} in:\n{}", o.stderr);
    }
    o
}

fn wk() -> String {
    format!("wk={}", fmu("Windkessel"))
}

#[test]
fn missing_fmu_file() {
    fails_with(&["a=/nonexistent/thing.fmu"], &["cosim: error: /nonexistent/thing.fmu: no such file"]);
}

#[test]
fn corrupt_fmu_not_a_zip() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.fmu");
    std::fs::write(&p, b"this is not a zip archive").unwrap();
    fails_with(&[&format!("a={}", p.display())], &["bad.fmu: not a valid FMU: not a zip archive"]);
}

#[test]
fn corrupt_fmu_without_model_description() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("nomd.fmu");
    repackage(&fmu("Windkessel"), &p, |n, b| (n != "modelDescription.xml").then(|| (n.to_string(), b)));
    fails_with(&[&format!("a={}", p.display())], &["nomd.fmu: not a valid FMU: the archive has no modelDescription.xml at its root"]);
}

#[test]
fn model_description_missing_a_required_attribute_names_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("noid.fmu");
    with_model_description(&fmu("Windkessel"), &p, |x| x.replace(r#"<CoSimulation modelIdentifier="Windkessel""#, "<CoSimulation"));
    fails_with(
        &[&format!("a={}", p.display())],
        &["noid.fmu!modelDescription.xml:4: <CoSimulation> has no required attribute modelIdentifier"],
    );
    let p = dir.path().join("novr.fmu");
    with_model_description(&fmu("Windkessel"), &p, |x| x.replacen(r#"name="p_d" valueReference="1""#, r#"name="p_d""#, 1));
    fails_with(&[&format!("a={}", p.display())], &["<ScalarVariable> has no required attribute valueReference"]);
}

#[test]
fn no_linux64_binary() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("win.fmu");
    repackage(&fmu("Windkessel"), &p, |n, b| {
        if n.starts_with("binaries/linux64/") {
            Some(("binaries/win64/Windkessel.dll".into(), b"MZ".to_vec()))
        } else {
            Some((n.to_string(), b))
        }
    });
    fails_with(
        &[&format!("a={}", p.display())],
        &[
            "win.fmu: no binary for linux64: the archive has no binaries/linux64/Windkessel.so (binaries found: binaries/win64/Windkessel.dll)",
        ],
    );
}

#[test]
fn guid_mismatch_between_xml_and_binary() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("guid.fmu");
    with_model_description(&fmu("Windkessel"), &p, |x| {
        x.replace(artery_cosim::fmus::windkessel::GUID, "{00000000-0000-0000-0000-000000000000}")
    });
    fails_with(
        &[&format!("a={}", p.display()), "--stop", "0.001"],
        &[
            "a: fmi2Instantiate failed (GUID {00000000-0000-0000-0000-000000000000} from modelDescription.xml)",
            "wrong GUID: this binary is {cf16c1fe-c582-4bff-9f10-adf24e9f37eb}",
        ],
    );
}

#[test]
fn unknown_variables_in_connect_set_and_record() {
    let circ = format!("circ={}", fmu("Circulation0D"));
    fails_with(
        &[&wk(), &circ, "--connect", "wk.p_x=circ.p_d"],
        &["--connect wk.p_x=circ.p_d: unknown variable `wk.p_x`: wk (Windkessel", "outputs: p_u, Q_d"],
    );
    fails_with(&[&wk(), &circ, "--connect", "nope.p_u=circ.p_d"], &["unknown FMU `nope`: the system has wk, circ"]);
    fails_with(&[&wk(), "--set", "wk.R_x=1"], &["--set wk.R_x=1: unknown variable `wk.R_x`", "parameters: p_sys, p_dia"]);
    fails_with(&[&wk(), "--record", "wk.p_u,wk.zzz"], &["--record: unknown variable `wk.zzz`"]);
    fails_with(&[&wk(), "--set", "wk.R_c=abc"], &["--set wk.R_c=abc: `abc` is not a finite number (wk.R_c is Real)"]);
    fails_with(&[&wk(), "--set", "wk.p_u=1"], &["--set wk.p_u=1: wk.p_u is an output variable and cannot be set"]);
}

#[test]
fn output_connected_to_output() {
    fails_with(
        &[&wk(), &format!("circ={}", fmu("Circulation0D")), "--connect", "wk.p_u=circ.p_u"],
        &["output connected to output: wk.p_u and circ.p_u are both outputs"],
    );
}

#[test]
fn unit_mismatch_between_connected_variables() {
    fails_with(
        &[&wk(), &format!("circ={}", fmu("Circulation0D")), "--connect", "wk.p_u=circ.Q_u"],
        &["--connect wk.p_u=circ.Q_u: unit mismatch: wk.p_u is in Pa but circ.Q_u is in m3/s"],
    );
    // and when matching by name: a unit changed in one model description
    let dir = tempfile::tempdir().unwrap();
    let mock = dir.path().join("kpa.fmu");
    with_model_description(&artery_mock(dir.path()), &mock, |x| set_unit(&x, "p_u", "kPa"));
    fails_with(
        &[&format!("circulation={}", fmu("Circulation0D")), &format!("artery={}", mock.display())],
        &["unit mismatch: circulation.p_u is in Pa but artery.p_u is in kPa"],
    );
}

#[test]
fn a_discarded_step_reports_the_time_and_the_fmu_message_and_keeps_the_csv() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let mut args = circ_wk_args();
    // wk refuses a step once its input p_d (= circ.p_u) exceeds 11030 Pa (82.7 mmHg, passed on the
    // first systolic upstroke)
    args.extend(["--set", "wk.p_d_max=11030", "--out", out.to_str().unwrap()].map(String::from));
    let o = fails_with(
        &strs(&args),
        &["cosim: error: wk: fmi2DoStep returned fmi2Discard at t = ", "is above the plausibility limit p_d_max = 11030 Pa"],
    );
    let after = o.stderr.split("fmi2Discard at t = ").nth(1).unwrap();
    let t: f64 = after.split(' ').next().unwrap().parse().unwrap();
    assert!(o.stderr.contains(&format!("last successful time {t} s")), "{}", o.stderr);
    assert!(t > 0.0 && t < 0.8, "the threshold is crossed in the first beat, not at t = {t}");
    let (_, rows) = read_csv(&out);
    assert_eq!(rows.len(), (t / 1e-4).round() as usize + 1, "rows up to t = {t} s are kept");
    assert!((rows.last().unwrap()[0] - t).abs() < 1e-9);
}

/// The adaptive step's answers to an FMU that cannot take a step: a discarded step is undone and
/// retried at a quarter, down to --min-step, where the discard stops the run; an error is not
/// retried.
#[test]
fn an_adaptive_run_retries_a_discarded_step_shorter_but_not_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let mut args = circ_wk_args();
    args.extend(
        ["--set", "wk.p_d_max=11030", "--adaptive", "1e-3", "--step", "1e-3", "--min-step", "1e-5", "--out", out.to_str().unwrap()]
            .map(String::from),
    );
    let o = fails_with(&strs(&args), &["cosim: error: wk: fmi2DoStep returned fmi2Discard at t = ", "step of 0.00001 s not completed"]);
    // the retries: (t, h) of each discarded step; at one t each is a quarter of the one before
    let retries: Vec<(f64, f64)> = o
        .stderr
        .lines()
        .filter(|l| l.ends_with("retried shorter"))
        .map(|l| {
            let rest = l.split("discarded the step from t = ").nth(1).unwrap();
            let t: f64 = rest.split(' ').next().unwrap().parse().unwrap();
            let h: f64 = rest.split(" s by ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
            (t, h)
        })
        .collect();
    assert!(retries.len() >= 3, "{retries:?}");
    assert_eq!(retries[0].1, 1e-3, "the first discarded step is the largest: {retries:?}");
    let mut quarters = 0;
    for w in retries.windows(2) {
        if w[1].0 == w[0].0 {
            assert!((w[1].1 - (0.25 * w[0].1).max(1e-5)).abs() <= 1e-18, "{w:?}");
            quarters += 1;
        }
    }
    assert!(quarters >= 2, "{retries:?}");
    assert!(retries.iter().all(|&(_, h)| h > 1e-5), "a step at --min-step is not retried: {retries:?}");
    // the run went on after the first discard, up to the time of the last retry, where the step
    // of --min-step was discarded too
    let after = o.stderr.split("fmi2Discard at t = ").nth(1).unwrap();
    let t: f64 = after.split(' ').next().unwrap().parse().unwrap();
    assert_eq!(t, retries.last().unwrap().0);
    assert!(t > retries[0].0, "{t} after {retries:?}");
    let (_, rows) = read_csv(&out);
    assert!((rows.last().unwrap()[0] - t).abs() < 1e-12, "rows up to t = {t} s are kept");
    // an error (a step the network cannot take: not a whole number of its dt = 5e-4 s) is not
    // retried: the first step, a sixteenth of --step, fails
    let o = fails_with(
        &[&format!("net={}", fmu("Network1D")), "--adaptive", "1e-3", "--step", "1e-3", "--stop", "0.01"],
        &["net: fmi2DoStep returned fmi2Error at t = 0 s: step of 0.0000625 s failed", "is not a whole number of the network's steps"],
    );
    assert!(!o.stderr.contains("retried shorter"), "{}", o.stderr);
}

/// A discard that a shorter step recovers is a rejected step of the summary. The Windkessel stepped
/// first sees Circulation0D's p_u extrapolated over the step (value and slope at its start), so a
/// long step in the systolic rise overshoots p_d_max = 14505 Pa, which the trajectory stays below,
/// and a quarter of it does not; at tolerance 1e-1 no estimate rejects a step, so every rejection
/// of the summary is such a discard.
#[test]
fn an_adaptive_run_counts_the_discards_it_recovered_as_rejected_steps() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let (circ, wk) = (fmu("Circulation0D"), fmu("Windkessel"));
    let rejected = |limit: Option<&str>| -> (usize, usize) {
        let mut args: Vec<String> = vec![format!("wk={wk}"), format!("circ={circ}")];
        args.extend(circ_wk_args().into_iter().skip(2));
        args.extend(
            ["--adaptive", "1e-1", "--step", "2e-2", "--min-step", "1e-5", "--stop", "3", "--out", out.to_str().unwrap()].map(String::from),
        );
        if let Some(l) = limit {
            args.extend(["--set".into(), format!("wk.p_d_max={l}")]);
        }
        let o = cosim(&strs(&args));
        assert!(o.ok, "{}", o.stderr);
        let retried = o.stderr.lines().filter(|l| l.contains("discarded the step from t = ") && l.ends_with("retried shorter")).count();
        let n: usize = o.stdout.split(" steps accepted, ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
        (retried, n)
    };
    assert_eq!(rejected(None), (0, 0));
    let (retried, n) = rejected(Some("14505"));
    assert!(retried >= 1, "no discard recovered");
    assert_eq!(n, retried, "the summary's rejected steps against the discards recovered");
}

#[test]
fn a_parameter_refused_at_initialisation_is_an_error_with_the_fmu_message() {
    let mut args = circ_wk_args();
    args.extend(["--set", "wk.R_c=-1"].map(String::from));
    fails_with(&strs(&args), &["wk: ", "returned fmi2Error at t = 0 s", "invalid parameter R_c: must be > 0, is -1"]);
    let mut args = circ_wk_args();
    args.extend(["--set", "circ.C1=0"].map(String::from));
    fails_with(&strs(&args), &["circ: ", "returned fmi2Error", "parameter C1: must be > 0, is 0"]);
}

#[test]
fn an_unconnected_input_is_a_warning_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let o = cosim(&[
        &format!("circ={}", fmu("Circulation0D")),
        &wk(),
        "--connect",
        "circ.p_u=wk.p_d",
        "--connect",
        "wk.Q_d=circ.Q_u",
        "--stop",
        "0.01",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.ok, "{}", o.stderr);
    assert!(o.stderr.contains("cosim: warning: input circ.p_d is not connected: it keeps its start value "), "{}", o.stderr);
    assert!(o.stderr.contains("cosim: warning: input wk.Q_u is not connected"), "{}", o.stderr);
    assert!(!o.stderr.contains("input wk.p_d is not connected"));
}

#[test]
fn bad_command_lines() {
    fails_with(&["justaname"], &["`justaname` is not of the form NAME=PATH.fmu"]);
    fails_with(&[&wk(), "--step=-1"], &["--step must be a positive number"]);
    fails_with(&[&wk(), "--connect", "wk.p_u"], &["--connect wk.p_u: expected A.x=B.y"]);
    fails_with(&[&wk(), &format!("wk={}", fmu("Windkessel"))], &["the FMU name `wk` is used twice"]);
    fails_with(&[&wk(), "--order", "wk,other"], &["--order: unknown FMU `other`"]);
    fails_with(&[&wk(), "--ssd", "/nonexistent/s.ssd"], &["/nonexistent/s.ssd: no such file"]);
    let o = cosim_raw(&["run", "--algorithm", "magic"]);
    assert_eq!(o.code, Some(2), "clap's usage error");
    assert!(o.stderr.contains("invalid value 'magic'"));
}

#[test]
fn iterative_needs_fmu_state_support() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("nostate.fmu");
    with_model_description(&fmu("Windkessel"), &p, |x| x.replace(r#"canGetAndSetFMUstate="true""#, r#"canGetAndSetFMUstate="false""#));
    fails_with(
        &[&format!("a={}", p.display()), "--algorithm", "iterative"],
        &["--algorithm iterative needs fmi2GetFMUstate/fmi2SetFMUstate, but a (Windkessel) declares canGetAndSetFMUstate=\"false\""],
    );
}

#[test]
fn an_fmu_returning_error_is_reported_with_its_message() {
    // A description that does not match its binary: V_in's value reference does not exist there,
    // so the first fmi2GetReal of the recorded variables returns fmi2Error.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("badvr.fmu");
    with_model_description(&fmu("Windkessel"), &p, |x| {
        x.replace(r#"name="V_in" valueReference="6""#, r#"name="V_in" valueReference="99""#)
    });
    fails_with(
        &[&format!("wk={}", p.display()), "--stop", "0.001"],
        &["wk: fmi2GetReal returned fmi2Error at t = 0 s: fmi2GetReal: unknown Real value reference 99."],
    );
}

/// What an archive gets beside its normal entries.
enum Evil {
    File(String),
    Symlink(&'static str, &'static str),
}

/// An FMU archive (`ssp` false: the Windkessel FMU's entries) or an SSP archive (`ssp` true: a
/// SystemStructure.ssd with the Windkessel FMU under resources/) with one `evil` entry added.
fn evil_archive(dst: &std::path::Path, ssp: bool, evil: Evil) {
    use std::io::Write;
    let opts = zip::write::SimpleFileOptions::default();
    let mut z = zip::ZipWriter::new(std::fs::File::create(dst).unwrap());
    if ssp {
        z.start_file("SystemStructure.ssd", opts).unwrap();
        z.write_all(
            br#"<?xml version="1.0"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="s">
  <ssd:System name="root"><ssd:Elements>
    <ssd:Component name="wk" source="resources/Windkessel.fmu" type="application/x-fmu-sharedlibrary"/>
  </ssd:Elements></ssd:System>
</ssd:SystemStructureDescription>"#,
        )
        .unwrap();
        z.start_file("resources/Windkessel.fmu", opts).unwrap();
        z.write_all(&std::fs::read(fmu("Windkessel")).unwrap()).unwrap();
    } else {
        let mut zin = zip::ZipArchive::new(std::fs::File::open(fmu("Windkessel")).unwrap()).unwrap();
        for i in 0..zin.len() {
            let f = zin.by_index(i).unwrap();
            z.raw_copy_file(f).unwrap();
        }
    }
    match evil {
        Evil::File(name) => {
            z.start_file(name, opts).unwrap();
            z.write_all(b"written outside").unwrap();
        }
        Evil::Symlink(name, target) => z.add_symlink(name, target, opts).unwrap(),
    }
    z.finish().unwrap();
}

#[test]
fn archives_with_escaping_entries_are_refused_fmu_and_ssp() {
    let dir = tempfile::tempdir().unwrap();
    // the unpack folder is a fresh folder in the temporary directory: `../NAME` would land beside it
    let climb = format!("../cosim-traversal-test-{}", std::process::id());
    let landed = std::env::temp_dir().join(&climb[3..]);
    for (ssp, kind, ext) in [(false, "not a valid FMU", "fmu"), (true, "not a valid SSP archive", "ssp")] {
        let cases: Vec<(Evil, String)> = vec![
            (
                Evil::File(climb.clone()),
                format!("the archive entry `{climb}` is a path that leaves the folder it is unpacked to: refused (path traversal)"),
            ),
            (Evil::File("resources/../../x".into()), "the archive entry `resources/../../x` is a path that leaves the folder".into()),
            (Evil::File("/tmp/cosim-absolute".into()), "the archive entry `/tmp/cosim-absolute` is an absolute path: refused".into()),
            (
                Evil::Symlink("resources/up", "../../outside"),
                "the archive entry `resources/up` is a symbolic link to `../../outside`, outside the archive: refused".into(),
            ),
            (Evil::Symlink("etc", "/etc"), "the archive entry `etc` is a symbolic link to `/etc`, outside the archive: refused".into()),
        ];
        for (i, (evil, message)) in cases.into_iter().enumerate() {
            let p = dir.path().join(format!("evil{i}.{ext}"));
            evil_archive(&p, ssp, evil);
            let expected = format!("evil{i}.{ext}: {kind}: {message}");
            if ssp {
                fails_with(&["--ssd", p.to_str().unwrap()], &[&expected]);
            } else {
                fails_with(&[&format!("a={}", p.display())], &[&expected]);
            }
            assert!(!landed.exists(), "{} was written", landed.display());
        }
    }
    // a symbolic link that stays inside is accepted (the system runs)
    let p = dir.path().join("inside.ssp");
    evil_archive(&p, true, Evil::Symlink("resources/same.fmu", "Windkessel.fmu"));
    let o = cosim(&["--ssd", p.to_str().unwrap(), "--stop", "0.01", "--out", dir.path().join("o.csv").to_str().unwrap()]);
    assert!(o.ok, "{}", o.stderr);
}

#[test]
fn ssp_without_system_structure_or_with_a_source_outside() {
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("empty.ssp");
    let mut z = zip::ZipWriter::new(std::fs::File::create(&p).unwrap());
    z.start_file("resources/readme.txt", zip::write::SimpleFileOptions::default()).unwrap();
    z.write_all(b"no ssd").unwrap();
    z.finish().unwrap();
    fails_with(
        &["--ssd", p.to_str().unwrap()],
        &["empty.ssp: not a valid SSP archive: the archive has no SystemStructure.ssd at its root"],
    );

    // an .ssp whose component refers to a file beside the archive, not in it
    std::fs::copy(fmu("Windkessel"), dir.path().join("Windkessel.fmu")).unwrap();
    let p = dir.path().join("outside.ssp");
    let mut z = zip::ZipWriter::new(std::fs::File::create(&p).unwrap());
    z.start_file("SystemStructure.ssd", zip::write::SimpleFileOptions::default()).unwrap();
    z.write_all(
        br#"<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="s">
  <ssd:System name="root"><ssd:Elements>
    <ssd:Component name="wk" source="../Windkessel.fmu"/>
  </ssd:Elements></ssd:System>
</ssd:SystemStructureDescription>"#,
    )
    .unwrap();
    z.finish().unwrap();
    fails_with(
        &["--ssd", p.to_str().unwrap()],
        &["outside.ssp!SystemStructure.ssd:3: component wk: source `../Windkessel.fmu` lies outside the archive: refused"],
    );
}

/// Artery1D's `Q_in` is read only with its flow inlet: unconnected in the paper's system it is no
/// warning; with `--set artery.inlet=1` it is (the flow inlet would run on Q_in's start value).
#[test]
fn artery_q_in_unconnected_is_a_warning_only_with_the_flow_inlet() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let circ = format!("circulation={}", fmu("Circulation0D"));
    let art = format!("artery={}", fmu("Artery1D"));
    let base = [circ.as_str(), art.as_str(), "--stop", "0.002", "--set", "artery.n_cells=20", "--out", out.to_str().unwrap()];
    let o = cosim(&base);
    assert!(o.ok, "{}", o.stderr);
    assert!(!o.stderr.contains("Q_in"), "{}", o.stderr);
    let mut flow = base.to_vec();
    flow.extend(["--set", "artery.inlet=1"]);
    let o = cosim(&flow);
    assert!(o.stderr.contains("cosim: warning: input artery.Q_in is not connected"), "{}", o.stderr);
}

#[test]
fn bad_input_tables_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let art = format!("artery={}", fmu("Artery1D"));
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let good = write("good.csv", "time_s,value\n0,1e-6\n1,2e-6\n");
    let bad_num = write("bad.csv", "time_s,value\n0,1e-6\n1,x\n");
    let back = write("back.csv", "time_s,value\n0,1e-6\n1,2e-6\n0.5,3e-6\n");
    let one = write("one.csv", "time_s,value\n0,1e-6\n");
    fails_with(&[&art, "--input", &format!("artery.Q_u={good}")], &["--input artery.Q_u=", "is not a Real input"]);
    fails_with(&[&art, "--input", &format!("artery.nothing={good}")], &["nothing"]);
    fails_with(&[&art, "--input", &format!("artery.Q_in={bad_num}")], &["line 3: expected two finite numbers"]);
    fails_with(&[&art, "--input", &format!("artery.Q_in={back}")], &["line 4: times must increase"]);
    fails_with(&[&art, "--input", &format!("artery.Q_in={one}")], &["at least two rows"]);
    fails_with(&[&art, "--input", "artery.Q_in=/no/such/file.csv"], &["--input artery.Q_in=/no/such/file.csv"]);
    fails_with(&[&art, "--input", &format!("artery.Q_in={good}"), "--input-period", "0.5"], &["--input-period 0.5: must not be shorter"]);
}
