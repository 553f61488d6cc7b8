//! The `Network1D` FMU (FMI 2.0 co-simulation): a thin cdylib over the root crate.
artery_cosim::export_fmi2!(artery_cosim::fmus::Network1D);
