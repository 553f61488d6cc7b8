//! Shared helper of the in-process FMI-layer tests (`tests/fmi_layer.rs`, `tests/fmu_derivatives.rs`):
//! the messages that fmi-sys's C logger (`callback_logger_handler`, which formats the variadic
//! arguments with vsnprintf as importers do) forwards to the `log` crate, collected for assertions.
#![allow(dead_code)]

use std::sync::Mutex;

static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());

struct Collect;
impl log::Log for Collect {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, r: &log::Record) {
        LOG.lock().unwrap().push(r.args().to_string());
    }
    fn flush(&self) {}
}
static COLLECT: Collect = Collect;

/// Installs the collector (once per test binary) with every level on.
pub fn collect_log() {
    let _ = log::set_logger(&COLLECT);
    log::set_max_level(log::LevelFilter::Trace);
}

/// Has any collected message `s` in it? (Prints the log when not.)
pub fn log_contains(s: &str) -> bool {
    let log = LOG.lock().unwrap();
    let found = log.iter().any(|m| m.contains(s));
    if !found {
        eprintln!("not in the log: {s:?}; log: {log:#?}");
    }
    found
}
