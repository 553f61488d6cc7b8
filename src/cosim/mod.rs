//! The co-simulation master behind the `cosim` binary: imports FMI 2.0 co-simulation FMUs (any
//! FMU, not only this project's), connects them and runs them.
//!
//! - [`fmu`]: unzip, read the model description, load the binary (fmi-sys/libloading), and a safe
//!   [`fmu::Instance`] over the C API;
//! - [`md`] and [`xmltree`]: the tolerant modelDescription.xml reader; [`ssd`]: SSP 1.0 `.ssd` files
//!   and `.ssp` archives (read and written);
//! - [`python`]: libpython loaded with global visibility for FMUs that embed Python (pythonfmu);
//! - [`system`]: FMUs, connections (by name, explicit, or from an .ssd), values to set, stepping
//!   order, with every name and unit checked;
//! - [`master`]: initialisation and the coupling algorithms, CSV output and the run summary;
//!   [`coupling`]: slopes of exchanged signals, error scales, the iterative algorithm's accelerators;
//! - [`periodic`]: the periodic steady state as the fixed point of the beat map (Anderson acceleration);
//! - [`logging`]: the `log` backend that prints the FMUs' messages with their instance names.
//!
//! Built with the cargo feature `master` (default on); the FMU cdylibs build the library without it,
//! so they do not link the master's crates (clap, indicatif, zip, libloading, tempfile, log).

pub mod accuracy;
pub mod coupling;
pub mod error;
pub mod fmu;
pub mod logging;
pub mod master;
pub mod md;
pub mod periodic;
pub mod python;
pub mod ssd;
pub mod statevec;
pub mod system;
pub mod xmltree;

pub use coupling::Acceleration;
pub use error::{CosimError, Result};
pub use master::{Algorithm, DEFAULT_MAX_COUPLING_ERROR, Master, RunOptions, Summary};
pub use periodic::{PeriodicOptions, PeriodicReport, find_periodic};
pub use system::{System, SystemSpec};
