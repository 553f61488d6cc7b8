//! Shared helpers of the `cosim` integration tests: run the built binary, find the packaged FMUs,
//! derive test FMUs from them (renamed variables, wrong GUID, missing binary), read CSV output.
#![allow(dead_code)]

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

pub const ROOT: &str = env!("CARGO_MANIFEST_DIR");

pub fn fmu_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| Path::new(ROOT).join("target")).join("fmu")
}

/// A packaged FMU of the project; panics (test failure) with the fix when it was not built.
pub fn fmu(id: &str) -> String {
    let p = fmu_dir().join(format!("{id}.fmu"));
    assert!(p.exists(), "{} is missing: run scripts/build-fmus.sh first (scripts/test.sh does)", p.display());
    p.display().to_string()
}

pub struct Output {
    pub ok: bool,
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

/// `cosim run ARGS...`
pub fn cosim(args: &[&str]) -> Output {
    let mut all = vec!["run"];
    all.extend_from_slice(args);
    cosim_raw(&all)
}

/// `cosim ARGS...`
pub fn cosim_raw(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_cosim")).args(args).current_dir(ROOT).output().expect("cannot start the cosim binary");
    let o = Output {
        ok: out.status.success(),
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    };
    eprintln!("$ cosim {}\n{}{}", args.join(" "), o.stdout.lines().take(20).collect::<Vec<_>>().join("\n"), o.stderr);
    o
}

/// The Circulation0D + Windkessel test system: the Windkessel's outlet hangs on the circulation's
/// thoracic aorta (circ.p_u -> wk.p_d, wk.Q_d -> circ.Q_u), its prescribed pressure drives the
/// circulation's L2 branch (wk.p_u -> circ.p_d), and circ.Q_d is reported to wk.Q_u.
pub fn circ_wk_args() -> Vec<String> {
    circ_wk_args_with(&fmu("Circulation0D"), &fmu("Windkessel"))
}

/// [`circ_wk_args`] with other FMU files as `circ` and `wk` (edited copies).
pub fn circ_wk_args_with(circ: &str, wk: &str) -> Vec<String> {
    vec![
        format!("circ={circ}"),
        format!("wk={wk}"),
        "--connect".into(),
        "circ.p_u=wk.p_d".into(),
        "--connect".into(),
        "wk.Q_d=circ.Q_u".into(),
        "--connect".into(),
        "wk.p_u=circ.p_d".into(),
        "--connect".into(),
        "circ.Q_d=wk.Q_u".into(),
    ]
}

pub fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// Reads a cosim CSV: header and rows.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().expect("empty CSV").split(',').map(str::to_string).collect();
    let rows =
        lines.map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap_or_else(|_| panic!("bad number {x:?} in {l}"))).collect()).collect();
    (header, rows)
}

pub fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let j = header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    rows.iter().map(|r| r[j]).collect()
}

/// Copies the FMU archive `src` to `dst`, passing each entry through `edit` (name, bytes) ->
/// Some((new name, new bytes)) or None to drop it.
pub fn repackage(src: &str, dst: &Path, mut edit: impl FnMut(&str, Vec<u8>) -> Option<(String, Vec<u8>)>) {
    let mut zin = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    let mut zout = zip::ZipWriter::new(std::fs::File::create(dst).unwrap());
    for i in 0..zin.len() {
        let mut f = zin.by_index(i).unwrap();
        let name = f.name().unwrap().to_string();
        let mut bytes = Vec::new();
        f.read_to_end(&mut bytes).unwrap();
        if let Some((n, b)) = edit(&name, bytes) {
            zout.start_file(n, zip::write::SimpleFileOptions::default()).unwrap();
            zout.write_all(&b).unwrap();
        }
    }
    zout.finish().unwrap();
}

/// Edits modelDescription.xml of `src` with `f` and writes the archive to `dst`.
pub fn with_model_description(src: &str, dst: &Path, f: impl Fn(String) -> String) {
    repackage(src, dst, |name, bytes| {
        if name == "modelDescription.xml" {
            Some((name.to_string(), f(String::from_utf8(bytes).unwrap()).into_bytes()))
        } else {
            Some((name.to_string(), bytes))
        }
    });
}

/// An FMU with the Artery1D interface (inputs p_u, Q_d; outputs Q_u, p_d), made from the
/// Windkessel binary by renaming its variables in the model description: the Windkessel's
/// pressure input p_d becomes `p_u`, its flow input Q_u becomes `Q_d`, its flow output Q_d becomes
/// `Q_u` and its pressure output p_u becomes `p_d`. Stands in for Artery1D until that FMU exists.
pub fn artery_mock(dir: &Path) -> String {
    let dst = dir.join("ArteryMock.fmu");
    with_model_description(&fmu("Windkessel"), &dst, |xml| {
        xml.replace(r#"name="Q_u""#, r#"name="@Q_d""#)
            .replace(r#"name="p_d""#, r#"name="@p_u""#)
            .replace(r#"name="Q_d""#, r#"name="@Q_u""#)
            .replace(r#"name="p_u""#, r#"name="@p_d""#)
            .replace(r#"name="@"#, r#"name=""#)
    });
    dst.display().to_string()
}

pub fn max_rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let scale = a.iter().chain(b).fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale.max(f64::MIN_POSITIVE)
}

/// Model description text with the `unit` of variable `var` replaced by `unit`, and a `kPa` unit
/// (factor 1000 to Pa) defined.
pub fn set_unit(xml: &str, var: &str, unit: &str) -> String {
    let mut xml = xml.replacen(
        r#"<Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/>"#,
        r#"<Unit name="kPa"><BaseUnit kg="1" m="-1" s="-2" factor="1000.0"/></Unit><Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/>"#,
        1,
    );
    let start = xml.find(&format!(r#"name="{var}""#)).unwrap_or_else(|| panic!("no variable {var}"));
    let rel = xml[start..].find("unit=\"").unwrap() + start + 6;
    let end = rel + xml[rel..].find('"').unwrap();
    xml.replace_range(rel..end, unit);
    xml
}
