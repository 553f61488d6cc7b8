//! The generic FMI 2.0 co-simulation layer behind [`crate::export_fmi2!`].
//!
//! Every `fmi2*` function of the C API is implemented once here, generic over the model type; the
//! macro only emits the `#[unsafe(no_mangle)] extern "C"` shims. The contract follows the
//! Reference-FMUs' `fmi2Functions.c` (state machine with "Illegal call sequence" errors, GUID check,
//! status handling) with these choices:
//! - every fmi2Error puts the instance in the `Error` state (FMI 2.0, section 2.1.3: "the simulation
//!   cannot be continued with this FMU instance"): a call in the wrong state, a bad argument or a
//!   refused value changes no value but does that too, as does a model error (initialisation
//!   refused, solver broken). In `Error` the standard's state table allows only
//!   fmi2FreeInstance, fmi2Reset, fmi2SetFMUstate with a state saved before (and the other
//!   FMU-state functions), fmi2SetDebugLogging, the getters and the status queries (for diagnosis);
//!   anything else is refused with a message naming the function and the state;
//! - a step the solver cannot complete is an fmi2Discard: the state stays at the last good internal
//!   time, `fmi2LastSuccessfulTime` answers it, and `fmi2Terminated` is true;
//! - no panic crosses the C boundary: each entry point runs under `catch_unwind`; a panic is logged
//!   and returned as fmi2Error with the instance put in `Error`;
//! - FMU states are owned boxes of the serialisable core; serialised states are a versioned,
//!   pointer-free byte buffer (magic, format version, GUID, postcard payload, CRC-32) that another process
//!   can restore.
//!
//! Every entry point that takes an instance starts the same way: it turns its raw arguments into
//! references once, under one SAFETY comment (the instance with `instance`, arrays with `slice` and
//! `slice_mut`), then runs its body through one prologue, `entry` (the Reference-FMUs'
//! `BEGIN_FUNCTION`), which names the function once, checks for a NULL instance, checks that the call
//! is allowed in the instance's state and catches panics.
//!
//! The entry points, by topic:
//! - [`lifecycle`]: instantiate, free, debug logging, setup, initialisation mode, terminate, reset;
//! - [`values`]: get and set Real, Integer, Boolean, String; the input and output derivative functions;
//! - [`step`]: do step, cancel step, the status queries;
//! - [`state`]: get, set, free, serialise and deserialise FMU states.

use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use fmi_sys::fmi2::*;
use serde::{Deserialize, Serialize};

use super::model::{CoSimModel, ModelInfo, Phase, VarType, Variable};

pub mod lifecycle;
pub mod state;
pub mod step;
pub mod values;

pub use lifecycle::*;
pub use state::*;
pub use step::*;
pub use values::*;

/// The part of an instance that an FMU state captures.
#[derive(Clone, Serialize, Deserialize)]
#[serde(bound = "M: CoSimModel")]
pub struct Core<M: CoSimModel> {
    pub phase: Phase,
    pub model: M,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub time: f64,
    pub last_successful_time: f64,
    /// Values changed since the model last (re)initialised, during initialisation mode.
    pub dirty: bool,
    pub terminated: bool,
}

impl<M: CoSimModel> Core<M> {
    fn new() -> Self {
        Core {
            phase: Phase::Instantiated,
            model: M::new(),
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            last_successful_time: 0.0,
            dirty: true,
            terminated: false,
        }
    }
}

/// One FMU instance, behind the `fmi2Component` pointer.
pub struct Instance<M: CoSimModel> {
    name: CString,
    logger: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    logging_on: bool,
    categories: Vec<(&'static str, bool)>,
    info: ModelInfo,
    /// Value reference -> index into `info.variables`, per type (Real, Integer, Boolean).
    by_vr: [Vec<Option<usize>>; 3],
    /// The C function running now (set by [`entry`]); every message of the call starts with it.
    function: &'static str,
    pub core: Core<M>,
}

fn type_slot(ty: VarType) -> usize {
    match ty {
        VarType::Real => 0,
        VarType::Integer => 1,
        VarType::Boolean => 2,
    }
}

/// Dense lookup tables from value reference to variable (value references are small and dense).
fn index_variables(info: &ModelInfo) -> [Vec<Option<usize>>; 3] {
    let mut idx: [Vec<Option<usize>>; 3] = Default::default();
    for (i, v) in info.variables.iter().enumerate() {
        let t = &mut idx[type_slot(v.var_type())];
        let vr = v.value_reference as usize;
        if t.len() <= vr {
            t.resize(vr + 1, None);
        }
        t[vr] = Some(i);
    }
    idx
}

/// Error of an entry point: the status to return (the message was logged already).
type Fail = fmi2Status;

impl<M: CoSimModel> Instance<M> {
    fn category_enabled(&self, category: &str) -> bool {
        self.categories.iter().any(|(c, on)| *c == category && *on)
    }

    /// Sends `message` to the importer's logger as `"%s"` plus text, so `%` in it is harmless.
    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        let always = category == "logStatusError" || category == "logStatusDiscard";
        if !(always || (self.logging_on && self.category_enabled(category))) {
            return;
        }
        let Some(logger) = self.logger else { return };
        let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
        let cat = CString::new(category).unwrap_or_default();
        // SAFETY: the logger was supplied by the importer at instantiation and all strings are
        // NUL-terminated and live for the duration of the call.
        unsafe {
            logger(self.environment, self.name.as_ptr(), status, cat.as_ptr(), c"%s".as_ptr(), msg.as_ptr());
        }
    }

    /// Passes the model's pending messages to the logger (each dropped unless its category is on).
    fn flush_model_log(&mut self) {
        for ev in self.core.model.take_log() {
            self.log(fmi2Status_fmi2OK, ev.category, &ev.message);
        }
    }

    /// Logs `"<function>: <detail>"` as an error and returns fmi2Error.
    fn error(&self, detail: &str) -> Fail {
        self.log(fmi2Status_fmi2Error, "logStatusError", &format!("{}: {detail}", self.function));
        fmi2Status_fmi2Error
    }

    /// Logs `"<function>: <detail>"` as a discard and returns fmi2Discard.
    fn discard(&self, detail: &str) -> fmi2Status {
        self.log(fmi2Status_fmi2Discard, "logStatusDiscard", &format!("{}: {detail}", self.function));
        fmi2Status_fmi2Discard
    }

    /// The "Illegal call sequence" check of every entry point.
    fn require(&self, allowed: &[Phase]) -> Result<(), Fail> {
        if allowed.contains(&self.core.phase) {
            return Ok(());
        }
        if self.core.phase == Phase::Error {
            return Err(self.error(
                "Illegal call sequence: the instance is in state Error (an earlier call returned fmi2Error), where FMI 2.0 allows only fmi2FreeInstance, fmi2Reset, fmi2SetFMUstate (and the other FMU-state functions), fmi2SetDebugLogging, the getters and the status queries.",
            ));
        }
        let names: Vec<&str> = allowed.iter().map(|p| p.name()).collect();
        Err(self.error(&format!(
            "Illegal call sequence: the instance is in state {} but this function is allowed only in {}.",
            self.core.phase.name(),
            names.join(", ")
        )))
    }

    fn variable(&self, ty: VarType, vr: u32) -> Result<&Variable, Fail> {
        self.by_vr[type_slot(ty)]
            .get(vr as usize)
            .copied()
            .flatten()
            .map(|i| &self.info.variables[i])
            .ok_or_else(|| self.error(&format!("unknown {ty:?} value reference {vr}.")))
    }

    /// (Re)initialise the model from its start values, if anything changed since the last time.
    fn ensure_initialized(&mut self) -> Result<(), Fail> {
        if self.core.phase == Phase::InitializationMode && self.core.dirty {
            let t0 = self.core.start_time;
            let r = self.core.model.initialize(t0);
            self.flush_model_log();
            r.map_err(|m| self.error(&format!("initialisation failed: {m}")))?;
            self.core.dirty = false;
        }
        Ok(())
    }
}

/// Every lifecycle state: for the functions allowed at any time.
const ALL_PHASES: &[Phase] =
    &[Phase::Instantiated, Phase::InitializationMode, Phase::StepComplete, Phase::StepFailed, Phase::Terminated, Phase::Error];

/// The instance behind an `fmi2Component`: `None` if `c` is NULL.
///
/// # Safety
/// `c` must be NULL or a pointer returned by [`instantiate`] for the same `M` and not yet freed, and
/// no other reference to that instance may be alive for `'a` (FMI forbids concurrent calls on one
/// instance).
unsafe fn instance<'a, M: CoSimModel>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    // SAFETY: the caller's promise.
    unsafe { (c as *mut Instance<M>).as_mut() }
}

/// The prologue of every entry point that takes an instance (the Reference-FMUs' `BEGIN_FUNCTION`):
/// names the C function once for every message of the call, returns fmi2Error for a NULL instance,
/// refuses the call with "Illegal call sequence" unless the instance is in one of the `allowed`
/// states, and runs `body` under `catch_unwind`, so that a panic is logged and returned as fmi2Error
/// with the instance put in `Error`.
///
/// Each entry point first turns its raw arguments into references (the instance with [`instance`],
/// arrays with [`slice`] and [`slice_mut`]) under one SAFETY comment, then calls this.
fn entry<M: CoSimModel>(
    inst: Option<&mut Instance<M>>,
    function: &'static str,
    allowed: &[Phase],
    body: impl FnOnce(&mut Instance<M>) -> Result<fmi2Status, Fail>,
) -> fmi2Status {
    let Some(inst) = inst else { return fmi2Status_fmi2Error };
    inst.function = function;
    match catch_unwind(AssertUnwindSafe(|| {
        inst.require(allowed)?;
        body(&mut *inst)
    })) {
        Ok(Ok(s)) | Ok(Err(s)) => {
            // FMI 2.0: after fmi2Error the instance cannot go on (fmi2Reset or a saved state can)
            if s == fmi2Status_fmi2Error {
                inst.core.phase = Phase::Error;
            }
            s
        }
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            inst.core.phase = Phase::Error;
            inst.error(&format!("internal error (panic caught at the FMI boundary): {what}"))
        }
    }
}

/// The `n` elements at `p` as a slice, by the FMI rule for array arguments: `Some(&[])` when `n` is
/// 0 (whatever `p` is: an importer may pass NULL for an empty array), `None` when `p` is NULL and
/// `n > 0` (the caller reports it), else the `n` elements.
///
/// # Safety
/// If `p` is not NULL and `n > 0`, `p` must point to `n` initialised, aligned elements that stay
/// valid and unchanged for `'a` (the FMI contract: for the duration of the call).
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: `p` is not NULL and `n > 0`; the rest is the caller's promise.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// [`slice`] for an output array: the same NULL and zero-length rule.
///
/// # Safety
/// If `p` is not NULL and `n > 0`, `p` must point to `n` aligned elements that are writable and not
/// accessed through any other pointer for `'a` (the FMI contract: for the duration of the call).
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(Default::default())
    } else if p.is_null() {
        None
    } else {
        // SAFETY: `p` is not NULL and `n > 0`; the rest is the caller's promise.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// A C string argument as UTF-8: `None` if `p` is NULL or not UTF-8.
///
/// # Safety
/// `p` must be NULL or point to a NUL-terminated string that stays valid and unchanged for `'a` (the
/// FMI contract: for the duration of the call).
unsafe fn c_str<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: not NULL; NUL-terminated and alive by the caller's promise.
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

/// Optional functions this FMU does not provide (and declares so in its model description).
///
/// # Safety
/// FMI 2.0 contract: `c` is null or an instance of this FMU.
pub unsafe fn unsupported<M: CoSimModel>(c: fmi2Component, function: &'static str, why: &str) -> fmi2Status {
    // SAFETY: `c` as the caller promises.
    let inst = unsafe { instance::<M>(c) };
    entry(inst, function, ALL_PHASES, |inst| Err(inst.error(&format!("not supported: {why}"))))
}
