//! The `log` backend of the master. FMU messages arrive through fmi-sys's C variadic logger
//! (`callback_logger_handler`, which formats them with vsnprintf and forwards them to the `log`
//! crate with the instance name as target). This backend prints warnings (and, when verbose,
//! everything) to stderr as `[instance] level: message`, and keeps the last messages of
//! each instance so that a failed call can be reported with the FMU's own words.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, OnceLock};

const KEEP: usize = 32;

struct Backend {
    verbose: AtomicBool,
    quiet: AtomicBool,
    recent: Mutex<HashMap<String, Vec<String>>>,
}

static BACKEND: OnceLock<Backend> = OnceLock::new();

fn backend() -> &'static Backend {
    BACKEND.get_or_init(|| Backend { verbose: AtomicBool::new(false), quiet: AtomicBool::new(false), recent: Mutex::new(HashMap::new()) })
}

impl log::Log for Backend {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }

    fn log(&self, record: &log::Record) {
        let target = record.target().to_string();
        let message = record.args().to_string();
        // Errors come with a failed call, whose error message repeats them: printed at once only
        // when verbose. Warnings do not stop the run: always printed (unless quiet).
        let show = match record.level() {
            log::Level::Warn => !self.quiet.load(Ordering::Relaxed),
            _ => self.verbose.load(Ordering::Relaxed),
        };
        if show {
            let level = match record.level() {
                // fmi-sys maps fmi2Discard to Trace
                log::Level::Trace => "discard".to_string(),
                l => l.to_string().to_lowercase(),
            };
            eprintln!("[{target}] {level}: {message}");
        }
        if let Ok(mut m) = self.recent.lock() {
            let v = m.entry(target).or_default();
            if v.len() == KEEP {
                v.remove(0);
            }
            v.push(message);
        }
    }

    fn flush(&self) {}
}

/// Installs the backend (once per process; later calls only change the verbosity).
pub fn init(verbose: bool, quiet: bool) {
    let b = backend();
    b.verbose.store(verbose, Ordering::Relaxed);
    b.quiet.store(quiet, Ordering::Relaxed);
    if log::set_logger(b).is_ok() {
        log::set_max_level(log::LevelFilter::Trace);
    }
}

/// Removes and returns the messages the instance `name` logged since the last call.
pub fn take_messages(name: &str) -> Vec<String> {
    backend().recent.lock().map(|mut m| m.remove(name).unwrap_or_default()).unwrap_or_default()
}

/// Forgets the messages of `name` (before a call whose failure should report only its own).
pub fn clear_messages(name: &str) {
    if let Ok(mut m) = backend().recent.lock() {
        m.remove(name);
    }
}
