//! The one error type of the master: every way loading, connecting or running FMUs can fail,
//! each with a message that names the file, the FMU, the variable or the time.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum CosimError {
    /// A file named on the command line (or in an .ssd) does not exist.
    #[error("{}: no such file", path.display())]
    MissingFile { path: PathBuf },
    /// Reading or writing a file failed.
    #[error("{}: {message}", path.display())]
    Io { path: PathBuf, message: String },
    /// The file is not a usable FMU archive (not a zip, no modelDescription.xml, ...).
    #[error("{}: not a valid FMU: {message}", path.display())]
    NotAnFmu { path: PathBuf, message: String },
    /// The file is not a usable SSP archive (not a zip, an entry that escapes, no SystemStructure.ssd).
    #[error("{}: not a valid SSP archive: {message}", path.display())]
    NotAnSsp { path: PathBuf, message: String },
    /// A malformed XML file or a required element/attribute missing, with its line.
    #[error("{file}:{line}: {message}")]
    Xml { file: String, line: usize, message: String },
    /// The archive has no binary for this platform.
    #[error("{}: no binary for linux64: the archive has no {expected}{}", path.display(), found_hint(.found))]
    NoBinary { path: PathBuf, expected: String, found: Vec<String> },
    /// The shared library could not be loaded or lacks an FMI function.
    #[error("{}: cannot load the FMU's shared library: {message}", path.display())]
    Load { path: PathBuf, message: String },
    /// fmi2Instantiate returned NULL.
    #[error("{instance}: fmi2Instantiate failed (GUID {guid} from modelDescription.xml): {message}")]
    Instantiate { instance: String, guid: String, message: String },
    /// An FMI call returned Discard, Error or Fatal.
    #[error("{instance}: {function} returned {status} at t = {time} s: {message}")]
    Call { instance: String, function: String, status: String, time: f64, message: String },
    /// The system as described cannot be built: unknown FMU or variable, bad connection, unit
    /// mismatch, bad option value.
    #[error("{0}")]
    Config(String),
    /// A step's coupling-error estimate passed the bound (`--max-coupling-error`).
    #[error("{0}")]
    Coupling(String),
}

fn found_hint(found: &[String]) -> String {
    if found.is_empty() { " (it has no binaries/ folder at all)".into() } else { format!(" (binaries found: {})", found.join(", ")) }
}

pub type Result<T, E = CosimError> = std::result::Result<T, E>;
