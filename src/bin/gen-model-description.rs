//! Writes `modelDescription/<modelIdentifier>.xml` for every FMU from the Rust variable tables.
//! Usage: `cargo run --bin gen-model-description [OUTDIR]` (default `modelDescription`).

fn main() -> std::io::Result<()> {
    let dir = std::env::args().nth(1).unwrap_or_else(|| "modelDescription".into());
    std::fs::create_dir_all(&dir)?;
    for info in artery_cosim::fmus::all_model_infos() {
        let path = std::path::Path::new(&dir).join(format!("{}.xml", info.model_identifier));
        std::fs::write(&path, artery_cosim::fmi2::xml::model_description(&info))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
