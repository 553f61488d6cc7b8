//! Shared helper of the in-process FMI-layer tests (`tests/fmi_layer.rs`, `tests/fmu_derivatives.rs`):
//! the messages that fmi-sys's C logger (`callback_logger_handler`, which formats the variadic
//! arguments with vsnprintf as importers do) forwards to the `log` crate, collected for assertions.
#![allow(dead_code)]

use std::ffi::CStr;
use std::sync::Mutex;

use artery_cosim::fmi_sys::fmi2::*;
use artery_cosim::fmi2::CoSimModel;
use artery_cosim::fmi2::export as e;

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

/// fmi2Instantiate of model `M` through the export layer, as a co-simulation slave named `name`
/// with `guid`, fmi-sys's C logger (collected, see [`collect_log`]) and `logging_on`; asserts that
/// it gave an instance.
pub fn instantiate<M: CoSimModel>(name: &CStr, guid: &CStr, logging_on: bool) -> fmi2Component {
    collect_log();
    let cb = fmi2CallbackFunctions {
        logger: Some(artery_cosim::fmi_sys::fmi2::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    // SAFETY: valid C strings and callbacks for the duration of the call (the layer copies them)
    let c = unsafe {
        e::instantiate::<M>(name.as_ptr(), fmi2Type_fmi2CoSimulation, guid.as_ptr(), c"".as_ptr(), &cb, 0, logging_on as fmi2Boolean)
    };
    assert!(!c.is_null());
    c
}
