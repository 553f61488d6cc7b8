//! Multiscale arterial wave propagation as FMI 2.0 co-simulation units.
//!
//! Three layers, each readable alone:
//! - physics and numerics of the models: [`circulation`] (closed-loop 0D circulation with a beating
//!   heart) and [`artery`] (quasi-1D Zhou-Fung membrane segment);
//! - [`fmi2`]: the FMI 2.0 co-simulation export layer shared by every FMU (state machine, C ABI,
//!   FMU state serialisation), and the variable tables that generate `modelDescription/*.xml`;
//! - `cosim`: the co-simulation master (binary `cosim`) that imports and runs FMI 2.0 FMUs; cargo
//!   feature `master`, on by default and off in the FMU cdylibs.

pub mod artery;
pub mod circulation;
#[cfg(feature = "master")]
pub mod cosim;
pub mod fmi2;
pub mod fmus;
pub mod network;
pub mod units;
pub mod windkessel;

/// Re-export of the FMI C bindings so FMU crates and the macro use the same version.
pub use fmi_sys;
