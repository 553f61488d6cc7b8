//! The FMI glue of each FMU: variable tables, units, and the mapping onto the models.
//! The cdylib crates under `fmu/` only call [`crate::export_fmi2!`] on these types.

pub mod artery1d;
pub mod circulation0d;

pub use artery1d::Artery1D;
pub use circulation0d::Circulation0D;

/// Model description of every FMU of the project, by model identifier.
pub fn all_model_infos() -> Vec<crate::fmi2::ModelInfo> {
    use crate::fmi2::CoSimModel;
    vec![Circulation0D::info(), Artery1D::info()]
}
