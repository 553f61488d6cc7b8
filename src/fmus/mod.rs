//! The FMI glue of each FMU: variable tables, units, and the mapping onto the models.
//! The cdylib crates under `fmu/` only call [`crate::export_fmi2!`] on these types.

pub mod artery1d;
pub mod circulation0d;
pub mod docs;
pub mod windkessel;

pub use artery1d::Artery1D;
pub use circulation0d::Circulation0D;
pub use windkessel::Windkessel;

/// Model description of every FMU of the project, by model identifier.
pub fn all_model_infos() -> Vec<crate::fmi2::ModelInfo> {
    use crate::fmi2::CoSimModel;
    vec![Circulation0D::info(), Artery1D::info(), Windkessel::info()]
}

/// A fresh in-process instance of the project's model with this model identifier, behind the
/// object-safe [`crate::fmi2::direct::DirectModel`] (the same Rust code an FMU runs, without the C
/// boundary). Used by the benchmark `benches/cosim_overhead.rs`; add each new FMU here.
pub fn direct_model(model_identifier: &str) -> Option<Box<dyn crate::fmi2::direct::DirectModel>> {
    use crate::fmi2::CoSimModel;
    match model_identifier {
        "Circulation0D" => Some(Box::new(Circulation0D::new())),
        "Windkessel" => Some(Box::new(Windkessel::new())),
        "Artery1D" => Some(Box::new(Artery1D::new())),
        _ => None,
    }
}
