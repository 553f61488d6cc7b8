//! The network the `Network1D` FMU holds (src/fmus/network1d.rs): the JSON file `NETWORK1D_FILE`
//! (a path relative to this directory, or absolute), by default the Boileau aortic bifurcation.
fn main() {
    println!("cargo:rerun-if-env-changed=NETWORK1D_FILE");
    let src = std::env::var("NETWORK1D_FILE").unwrap_or_else(|_| "scripts/benchmark/networks/aortic_bifurcation.json".into());
    println!("cargo:rerun-if-changed={src}");
    let text = std::fs::read_to_string(&src).unwrap_or_else(|e| panic!("NETWORK1D_FILE = {src}: {e}"));
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR")).join("network1d.json");
    std::fs::write(&out, text).unwrap_or_else(|e| panic!("{}: {e}", out.display()));
}
