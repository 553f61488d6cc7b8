//! Writes `OUTDIR/<modelIdentifier>/index.html`, the documentation page inside each FMU archive,
//! from the Rust variable tables and `src/fmus/docs.rs`.
//! Usage: `cargo run --bin gen-fmu-docs OUTDIR` (scripts/build-fmus.sh calls it).

fn main() -> Result<(), String> {
    let dir = std::env::args().nth(1).ok_or("usage: gen-fmu-docs OUTDIR")?;
    for info in artery_cosim::fmus::all_model_infos() {
        let doc = artery_cosim::fmus::docs::model_doc(info.model_identifier)
            .ok_or_else(|| format!("no documentation for {} in src/fmus/docs.rs", info.model_identifier))?;
        let out = std::path::Path::new(&dir).join(info.model_identifier);
        std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
        let path = out.join("index.html");
        std::fs::write(&path, artery_cosim::fmi2::doc::index_html(&info, &doc))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
