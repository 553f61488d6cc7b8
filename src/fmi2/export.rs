//! The generic FMI 2.0 co-simulation layer behind [`crate::export_fmi2!`].
//!
//! Every `fmi2*` function of the C API is implemented once here, generic over the model type; the
//! macro only emits the `#[unsafe(no_mangle)] extern "C"` shims. The contract follows the
//! Reference-FMUs' `fmi2Functions.c` (state machine with "Illegal call sequence" errors, GUID check,
//! status handling) with these choices:
//! - a call in the wrong state, a bad argument or a refused value is an fmi2Error that changes
//!   nothing (the instance stays where it was);
//! - a model error (initialisation refused, solver broken) is an fmi2Error that puts the instance in
//!   the `Error` state, from which only fmi2SetFMUstate, fmi2Reset, getters and fmi2FreeInstance help;
//! - a step the solver cannot complete is an fmi2Discard: the state stays at the last good internal
//!   time, `fmi2LastSuccessfulTime` answers it, and `fmi2Terminated` is true;
//! - no panic crosses the C boundary: each entry point runs under `catch_unwind`; a panic is logged
//!   and returned as fmi2Error with the instance put in `Error`;
//! - FMU states are owned boxes of the serialisable core; serialised states are a versioned,
//!   pointer-free byte buffer (magic, format version, GUID, postcard payload) that another process
//!   can restore.

use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use fmi_sys::fmi2::*;
use serde::{Deserialize, Serialize};

use super::model::{CoSimModel, ModelInfo, Phase, StepFailure, VarType, Variable};
use super::xml::LOG_CATEGORIES;

/// Magic bytes at the start of a serialised FMU state.
pub const STATE_MAGIC: &[u8; 8] = b"ACFMUST\0";
/// Version of the serialised FMU state layout; bump when [`Core`] or a model's state changes shape.
pub const STATE_FORMAT_VERSION: u32 = 1;
/// Marker at the start of every FMU-state box this layer hands out.
const STATE_BOX_MAGIC: u64 = 0x4143_464d_5553_5431;

/// Relative tolerance on `currentCommunicationPoint` (against the instance's own clock).
const TIME_TOLERANCE: f64 = 1e-9;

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

#[repr(C)]
struct StateBox<M: CoSimModel> {
    magic: u64,
    core: Core<M>,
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
        if !always && !(self.logging_on && self.category_enabled(category)) {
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

    fn error(&self, message: &str) -> Fail {
        self.log(fmi2Status_fmi2Error, "logStatusError", message);
        fmi2Status_fmi2Error
    }

    /// The "Illegal call sequence" check of every entry point.
    fn require(&self, function: &str, allowed: &[Phase]) -> Result<(), Fail> {
        if allowed.contains(&self.core.phase) {
            return Ok(());
        }
        let names: Vec<&str> = allowed.iter().map(|p| p.name()).collect();
        Err(self.error(&format!(
            "{function}: Illegal call sequence: the instance is in state {} but this function is allowed only in {}.",
            self.core.phase.name(),
            names.join(", ")
        )))
    }

    fn variable(&self, function: &str, ty: VarType, vr: u32) -> Result<&Variable, Fail> {
        self.by_vr[type_slot(ty)]
            .get(vr as usize)
            .copied()
            .flatten()
            .map(|i| &self.info.variables[i])
            .ok_or_else(|| self.error(&format!("{function}: unknown {ty:?} value reference {vr}.")))
    }

    /// (Re)initialise the model from its start values, if anything changed since the last time.
    fn ensure_initialized(&mut self, function: &str) -> Result<(), Fail> {
        if self.core.phase == Phase::InitializationMode && self.core.dirty {
            let t0 = self.core.start_time;
            self.core.model.initialize(t0).map_err(|m| self.error(&format!("{function}: initialisation failed: {m}")))?;
            self.core.dirty = false;
        }
        Ok(())
    }
}

/// Runs one entry point with the null check and the panic guard.
///
/// # Safety
/// `c` must be null or a pointer returned by [`instantiate`] for the same `M` and not yet freed.
unsafe fn guard<M: CoSimModel>(
    c: fmi2Component,
    function: &str,
    body: impl FnOnce(&mut Instance<M>) -> Result<fmi2Status, Fail>,
) -> fmi2Status {
    if c.is_null() {
        return fmi2Status_fmi2Error;
    }
    // SAFETY: guaranteed by the caller (the FMI contract).
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    match catch_unwind(AssertUnwindSafe(|| body(&mut *inst))) {
        Ok(Ok(s)) | Ok(Err(s)) => s,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            inst.core.phase = Phase::Error;
            inst.error(&format!("{function}: internal error (panic caught at the FMI boundary): {what}"))
        }
    }
}

fn c_str<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: FMI strings are NUL-terminated; the caller keeps them alive during the call.
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

/// Logs through a callback set when there is no instance yet (instantiation errors).
fn log_without_instance(functions: &fmi2CallbackFunctions, name: *const c_char, message: &str) {
    if let Some(logger) = functions.logger {
        let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
        let fallback = c"?";
        let name = if name.is_null() { fallback.as_ptr() } else { name };
        // SAFETY: as in `Instance::log`.
        unsafe {
            logger(functions.componentEnvironment, name, fmi2Status_fmi2Error, c"logStatusError".as_ptr(), c"%s".as_ptr(), msg.as_ptr())
        };
    }
}

/// fmi2Instantiate.
///
/// # Safety
/// Pointer arguments follow the FMI 2.0 contract (NUL-terminated strings, valid callbacks).
pub unsafe fn instantiate<M: CoSimModel>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    _resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: checked non-null; the struct is owned by the importer.
    let functions = unsafe { *functions };
    if functions.logger.is_none() {
        return std::ptr::null_mut();
    }
    let result = catch_unwind(AssertUnwindSafe(|| {
        let info = M::info();
        let name = match c_str(instance_name) {
            Some(n) if !n.is_empty() => n.to_string(),
            _ => return Err("fmi2Instantiate: missing instance name.".to_string()),
        };
        if fmu_type != fmi2Type_fmi2CoSimulation {
            return Err(format!(
                "fmi2Instantiate: {} supports only co-simulation (fmi2CoSimulation), not model exchange.",
                info.model_identifier
            ));
        }
        match c_str(guid) {
            None => return Err("fmi2Instantiate: missing GUID.".to_string()),
            Some(g) if g != info.guid => {
                return Err(format!(
                    "fmi2Instantiate: wrong GUID: this binary is {} but the importer passed {g}; the modelDescription.xml and the binary do not belong together.",
                    info.guid
                ));
            }
            _ => {}
        }
        let inst = Instance::<M> {
            name: CString::new(name).unwrap_or_default(),
            logger: functions.logger,
            environment: functions.componentEnvironment,
            logging_on: logging_on != 0,
            categories: LOG_CATEGORIES.iter().map(|(c, _)| (*c, true)).collect(),
            by_vr: index_variables(&info),
            info,
            core: Core::new(),
        };
        Ok(Box::new(inst))
    }));
    match result {
        Ok(Ok(b)) => Box::into_raw(b) as fmi2Component,
        Ok(Err(msg)) => {
            log_without_instance(&functions, instance_name, &msg);
            std::ptr::null_mut()
        }
        Err(_) => {
            log_without_instance(&functions, instance_name, "fmi2Instantiate: internal error (panic caught).");
            std::ptr::null_mut()
        }
    }
}

/// fmi2FreeInstance.
///
/// # Safety
/// `c` is null or an instance of `M` not yet freed.
pub unsafe fn free_instance<M: CoSimModel>(c: fmi2Component) {
    if !c.is_null() {
        // SAFETY: created by `Box::into_raw` in `instantiate`.
        let b = unsafe { Box::from_raw(c as *mut Instance<M>) };
        let _ = catch_unwind(AssertUnwindSafe(move || drop(b)));
    }
}

const ALL_PHASES: &[Phase] =
    &[Phase::Instantiated, Phase::InitializationMode, Phase::StepComplete, Phase::StepFailed, Phase::Terminated, Phase::Error];
const GET_PHASES: &[Phase] = &[Phase::InitializationMode, Phase::StepComplete, Phase::StepFailed, Phase::Terminated, Phase::Error];
const SET_PHASES: &[Phase] = &[Phase::Instantiated, Phase::InitializationMode, Phase::StepComplete];
const STATUS_PHASES: &[Phase] = &[Phase::StepComplete, Phase::StepFailed, Phase::Terminated, Phase::Error];

/// fmi2SetDebugLogging.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_debug_logging<M: CoSimModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SetDebugLogging", |inst| {
            inst.require("fmi2SetDebugLogging", ALL_PHASES)?;
            let on = logging_on != 0;
            if n == 0 {
                inst.logging_on = on;
                for cat in inst.categories.iter_mut() {
                    cat.1 = on;
                }
                return Ok(fmi2Status_fmi2OK);
            }
            if categories.is_null() {
                return Err(inst.error("fmi2SetDebugLogging: categories is NULL but nCategories > 0."));
            }
            let names: Vec<Option<&str>> = (0..n).map(|i| c_str(*categories.add(i))).collect();
            for name in &names {
                match name {
                    Some(nm) if inst.categories.iter().any(|(c, _)| c == nm) => {}
                    other => {
                        let known: Vec<&str> = inst.categories.iter().map(|(c, _)| *c).collect();
                        return Err(inst.error(&format!(
                            "fmi2SetDebugLogging: unknown log category {:?}; known: {}.",
                            other.unwrap_or("NULL"),
                            known.join(", ")
                        )));
                    }
                }
            }
            // the listed categories are switched on or off; the others keep their setting
            inst.logging_on |= on;
            for name in names.into_iter().flatten() {
                for cat in inst.categories.iter_mut() {
                    if cat.0 == name {
                        cat.1 = on;
                    }
                }
            }
            Ok(fmi2Status_fmi2OK)
        })
    }
}

/// fmi2SetupExperiment.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn setup_experiment<M: CoSimModel>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SetupExperiment", |inst| {
            inst.require("fmi2SetupExperiment", &[Phase::Instantiated])?;
            if !start_time.is_finite() {
                return Err(inst.error(&format!("fmi2SetupExperiment: startTime must be finite, was {start_time}.")));
            }
            let stop = if stop_time_defined != 0 {
                if !(stop_time >= start_time) {
                    return Err(
                        inst.error(&format!("fmi2SetupExperiment: stopTime ({stop_time}) must not be before startTime ({start_time})."))
                    );
                }
                Some(stop_time)
            } else {
                None
            };
            inst.core.start_time = start_time;
            inst.core.stop_time = stop;
            inst.core.time = start_time;
            inst.core.last_successful_time = start_time;
            Ok(fmi2Status_fmi2OK)
        })
    }
}

/// fmi2EnterInitializationMode.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn enter_initialization_mode<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2EnterInitializationMode", |inst| {
            inst.require("fmi2EnterInitializationMode", &[Phase::Instantiated])?;
            inst.core.phase = Phase::InitializationMode;
            inst.core.dirty = true;
            Ok(fmi2Status_fmi2OK)
        })
    }
}

/// fmi2ExitInitializationMode: validates the parameters and builds the initial state.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn exit_initialization_mode<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2ExitInitializationMode", |inst| {
            inst.require("fmi2ExitInitializationMode", &[Phase::InitializationMode])?;
            if let Err(s) = inst.ensure_initialized("fmi2ExitInitializationMode") {
                inst.core.phase = Phase::Error;
                return Err(s);
            }
            inst.core.phase = Phase::StepComplete;
            inst.core.time = inst.core.start_time;
            inst.core.last_successful_time = inst.core.start_time;
            inst.core.terminated = false;
            Ok(fmi2Status_fmi2OK)
        })
    }
}

/// fmi2Terminate.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn terminate<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2Terminate", |inst| {
            inst.require("fmi2Terminate", &[Phase::StepComplete, Phase::StepFailed])?;
            inst.core.phase = Phase::Terminated;
            Ok(fmi2Status_fmi2OK)
        })
    }
}

/// fmi2Reset: back to Instantiated with the start values.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn reset<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2Reset", |inst| {
            inst.core = Core::new();
            Ok(fmi2Status_fmi2OK)
        })
    }
}

macro_rules! getter {
    ($fn_name:ident, $c_name:literal, $cty:ty, $vt:expr, $get:ident, $conv:expr) => {
        /// Getter of the C API.
        ///
        /// # Safety
        /// FMI 2.0 contract: `vr` and `value` point to `nvr` elements.
        pub unsafe fn $fn_name<M: CoSimModel>(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut $cty) -> fmi2Status {
            unsafe {
                guard::<M>(c, $c_name, |inst| {
                    inst.require($c_name, GET_PHASES)?;
                    if nvr == 0 {
                        return Ok(fmi2Status_fmi2OK);
                    }
                    if vr.is_null() || value.is_null() {
                        return Err(inst.error(concat!($c_name, ": NULL value reference or value array.")));
                    }
                    inst.ensure_initialized($c_name)?;
                    for i in 0..nvr {
                        let r = *vr.add(i);
                        inst.variable($c_name, $vt, r)?;
                        let v = inst.core.model.$get(r).map_err(|m| inst.error(&format!("{}: {m}", $c_name)))?;
                        *value.add(i) = $conv(v);
                    }
                    Ok(fmi2Status_fmi2OK)
                })
            }
        }
    };
}

getter!(get_real, "fmi2GetReal", fmi2Real, VarType::Real, get_real, |v: f64| v);
getter!(get_integer, "fmi2GetInteger", fmi2Integer, VarType::Integer, get_integer, |v: i32| v);
getter!(get_boolean, "fmi2GetBoolean", fmi2Boolean, VarType::Boolean, get_boolean, |v: bool| v as fmi2Boolean);

/// Checks every value of a set call before applying any, so a refused call changes nothing.
fn check_settable<M: CoSimModel>(inst: &Instance<M>, function: &str, ty: VarType, vr: u32) -> Result<(), Fail> {
    let var = inst.variable(function, ty, vr)?;
    if !var.settable_in(inst.core.phase) {
        return Err(inst.error(&format!(
            "{function}: variable {} ({} {}) cannot be set in state {}.",
            var.name,
            var.variability.as_str(),
            var.causality.as_str(),
            inst.core.phase.name()
        )));
    }
    Ok(())
}

macro_rules! setter {
    ($fn_name:ident, $c_name:literal, $cty:ty, $vt:expr, $set:ident, $check:expr, $conv:expr) => {
        /// Setter of the C API.
        ///
        /// # Safety
        /// FMI 2.0 contract: `vr` and `value` point to `nvr` elements.
        pub unsafe fn $fn_name<M: CoSimModel>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $cty,
        ) -> fmi2Status {
            unsafe {
                guard::<M>(c, $c_name, |inst| {
                    inst.require($c_name, SET_PHASES)?;
                    if nvr == 0 {
                        return Ok(fmi2Status_fmi2OK);
                    }
                    if vr.is_null() || value.is_null() {
                        return Err(inst.error(concat!($c_name, ": NULL value reference or value array.")));
                    }
                    for i in 0..nvr {
                        let r = *vr.add(i);
                        check_settable(inst, $c_name, $vt, r)?;
                        let check: fn(&$cty) -> Option<String> = $check;
                        if let Some(problem) = check(&*value.add(i)) {
                            let name = inst.variable($c_name, $vt, r)?.name;
                            return Err(inst.error(&format!("{}: value of {name} {problem}; refused.", $c_name)));
                        }
                    }
                    for i in 0..nvr {
                        let r = *vr.add(i);
                        let v = *value.add(i);
                        let name = inst.variable($c_name, $vt, r)?.name;
                        inst.core.model.$set(r, $conv(v)).map_err(|m| inst.error(&format!("{}: {name}: {m}", $c_name)))?;
                    }
                    if inst.core.phase != Phase::StepComplete {
                        inst.core.dirty = true;
                    }
                    Ok(fmi2Status_fmi2OK)
                })
            }
        }
    };
}

setter!(
    set_real,
    "fmi2SetReal",
    fmi2Real,
    VarType::Real,
    set_real,
    |v: &f64| if v.is_nan() {
        Some("is NaN".to_string())
    } else if v.is_infinite() {
        Some(format!("is {v}"))
    } else {
        None
    },
    |v: f64| v
);
setter!(set_integer, "fmi2SetInteger", fmi2Integer, VarType::Integer, set_integer, |_: &i32| None, |v: i32| v);
setter!(set_boolean, "fmi2SetBoolean", fmi2Boolean, VarType::Boolean, set_boolean, |_: &fmi2Boolean| None, |v: fmi2Boolean| v != 0);

/// fmi2GetString / fmi2SetString: these models have no String variables.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn no_strings<M: CoSimModel>(c: fmi2Component, function: &str, nvr: usize) -> fmi2Status {
    unsafe {
        guard::<M>(c, function, |inst| {
            if nvr == 0 {
                return Ok(fmi2Status_fmi2OK);
            }
            Err(inst.error(&format!("{function}: this model has no String variables.")))
        })
    }
}

/// fmi2DoStep.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn do_step<M: CoSimModel>(c: fmi2Component, t: fmi2Real, h: fmi2Real) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2DoStep", |inst| {
            inst.require("fmi2DoStep", &[Phase::StepComplete])?;
            let now = inst.core.time;
            if !(h > 0.0) || !h.is_finite() {
                return Err(inst.error(&format!("fmi2DoStep: communicationStepSize must be positive and finite, was {h}.")));
            }
            if !t.is_finite() || (t - now).abs() > TIME_TOLERANCE * now.abs().max(1.0) {
                return Err(inst.error(&format!("fmi2DoStep: expected currentCommunicationPoint = {now} but was {t}.")));
            }
            if let Some(stop) = inst.core.stop_time {
                if t + h > stop + TIME_TOLERANCE * stop.abs().max(1.0) {
                    return Err(inst.error(&format!(
                        "fmi2DoStep: the step from {t} by {h} would pass the stopTime {stop} given in fmi2SetupExperiment."
                    )));
                }
            }
            match inst.core.model.do_step(t, h) {
                Ok(()) => {
                    inst.core.time = t + h;
                    inst.core.last_successful_time = t + h;
                    Ok(fmi2Status_fmi2OK)
                }
                Err(StepFailure::Discard { last_good_time, message }) => {
                    inst.core.phase = Phase::StepFailed;
                    inst.core.time = last_good_time;
                    inst.core.last_successful_time = last_good_time;
                    inst.core.terminated = true;
                    inst.log(
                        fmi2Status_fmi2Discard,
                        "logStatusDiscard",
                        &format!("fmi2DoStep: step from t = {t} s by {h} s discarded; state kept at t = {last_good_time} s: {message}"),
                    );
                    Ok(fmi2Status_fmi2Discard)
                }
                Err(StepFailure::Error(message)) => {
                    inst.core.phase = Phase::Error;
                    Err(inst.error(&format!("fmi2DoStep: step from t = {t} s by {h} s failed: {message}")))
                }
            }
        })
    }
}

/// fmi2GetStatus, fmi2GetRealStatus, fmi2GetIntegerStatus, fmi2GetBooleanStatus, fmi2GetStringStatus.
pub enum StatusValue {
    Status(*mut fmi2Status),
    Real(*mut fmi2Real),
    Integer(*mut fmi2Integer),
    Boolean(*mut fmi2Boolean),
    String(*mut fmi2String),
}

/// The status queries of the C API.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_status<M: CoSimModel>(c: fmi2Component, function: &'static str, kind: fmi2StatusKind, value: StatusValue) -> fmi2Status {
    unsafe {
        guard::<M>(c, function, |inst| {
            inst.require(function, STATUS_PHASES)?;
            match (kind, value) {
                (k, StatusValue::Real(p)) if k == fmi2StatusKind_fmi2LastSuccessfulTime && !p.is_null() => {
                    *p = inst.core.last_successful_time;
                    Ok(fmi2Status_fmi2OK)
                }
                (k, StatusValue::Boolean(p)) if k == fmi2StatusKind_fmi2Terminated && !p.is_null() => {
                    *p = inst.core.terminated as fmi2Boolean;
                    Ok(fmi2Status_fmi2OK)
                }
                (k, StatusValue::Status(p)) if k == fmi2StatusKind_fmi2DoStepStatus && !p.is_null() => {
                    // fmi2DoStep never returns fmi2Pending here (no asynchronous steps).
                    inst.log(
                        fmi2Status_fmi2Discard,
                        "logStatusDiscard",
                        &format!("{function}: fmi2DoStepStatus is only defined after fmi2Pending, which this FMU never returns."),
                    );
                    Ok(fmi2Status_fmi2Discard)
                }
                _ => {
                    inst.log(
                        fmi2Status_fmi2Discard,
                        "logStatusDiscard",
                        &format!("{function}: status kind {kind} is not provided by this FMU (it answers fmi2LastSuccessfulTime with fmi2GetRealStatus and fmi2Terminated with fmi2GetBooleanStatus)."),
                    );
                    Ok(fmi2Status_fmi2Discard)
                }
            }
        })
    }
}

/// Optional functions this FMU does not provide (and declares so in its model description).
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn unsupported<M: CoSimModel>(c: fmi2Component, function: &str, why: &str) -> fmi2Status {
    unsafe { guard::<M>(c, function, |inst| Err(inst.error(&format!("{function}: not supported: {why}")))) }
}

/// fmi2GetFMUstate.
///
/// # Safety
/// FMI 2.0 contract; `*state` is null or a state of this FMU.
pub unsafe fn get_fmu_state<M: CoSimModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2GetFMUstate", |inst| {
            inst.require("fmi2GetFMUstate", ALL_PHASES)?;
            if state.is_null() {
                return Err(inst.error("fmi2GetFMUstate: FMUstate pointer is NULL."));
            }
            let existing = *state as *mut StateBox<M>;
            if !existing.is_null() {
                if (*existing).magic != STATE_BOX_MAGIC {
                    return Err(inst.error("fmi2GetFMUstate: *FMUstate is not NULL and not a state of this FMU."));
                }
                (*existing).core = inst.core.clone();
            } else {
                let b = Box::new(StateBox { magic: STATE_BOX_MAGIC, core: inst.core.clone() });
                *state = Box::into_raw(b) as fmi2FMUstate;
            }
            Ok(fmi2Status_fmi2OK)
        })
    }
}

unsafe fn state_ref<'a, M: CoSimModel>(inst: &Instance<M>, function: &str, state: fmi2FMUstate) -> Result<&'a StateBox<M>, Fail> {
    let b = state as *const StateBox<M>;
    // SAFETY: non-null pointers handed to us must come from `get_fmu_state`/`deserialize` of this FMU;
    // the magic guards against the commonest misuse (a state of another FMU type).
    if b.is_null() || unsafe { (*b).magic } != STATE_BOX_MAGIC {
        return Err(inst.error(&format!("{function}: FMUstate is NULL or not a state of this FMU.")));
    }
    Ok(unsafe { &*b })
}

/// fmi2SetFMUstate: restores everything, including the lifecycle state it was taken in.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_fmu_state<M: CoSimModel>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SetFMUstate", |inst| {
            inst.require("fmi2SetFMUstate", ALL_PHASES)?;
            let b = state_ref(inst, "fmi2SetFMUstate", state)?;
            inst.core = b.core.clone();
            Ok(fmi2Status_fmi2OK)
        })
    }
}

/// fmi2FreeFMUstate.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn free_fmu_state<M: CoSimModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2FreeFMUstate", |inst| {
            if state.is_null() || (*state).is_null() {
                return Ok(fmi2Status_fmi2OK);
            }
            state_ref(inst, "fmi2FreeFMUstate", *state)?;
            drop(Box::from_raw(*state as *mut StateBox<M>));
            *state = std::ptr::null_mut();
            Ok(fmi2Status_fmi2OK)
        })
    }
}

/// The serialised form of an FMU state: magic, format version, GUID, postcard payload.
pub fn serialize_core<M: CoSimModel>(guid: &str, core: &Core<M>) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    out.extend_from_slice(STATE_MAGIC);
    out.extend_from_slice(&STATE_FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(guid.len() as u32).to_le_bytes());
    out.extend_from_slice(guid.as_bytes());
    let payload = postcard::to_stdvec(core).map_err(|e| format!("cannot serialise the FMU state: {e}"))?;
    out.extend_from_slice(&payload);
    Ok(out)
}

/// Reads a buffer written by [`serialize_core`], checking every header field.
pub fn deserialize_core<M: CoSimModel>(guid: &str, bytes: &[u8]) -> Result<Core<M>, String> {
    let head = STATE_MAGIC.len();
    if bytes.len() < head + 8 || &bytes[..head] != STATE_MAGIC {
        return Err("the buffer is not a serialised FMU state of artery-cosim (bad magic)".into());
    }
    let version = u32::from_le_bytes(bytes[head..head + 4].try_into().unwrap());
    if version != STATE_FORMAT_VERSION {
        return Err(format!("serialised FMU state has format version {version}, this binary reads {STATE_FORMAT_VERSION}"));
    }
    let glen = u32::from_le_bytes(bytes[head + 4..head + 8].try_into().unwrap()) as usize;
    let gstart = head + 8;
    let Some(g) = bytes.get(gstart..gstart + glen) else {
        return Err("serialised FMU state is truncated (GUID)".into());
    };
    if g != guid.as_bytes() {
        return Err(format!("serialised FMU state belongs to GUID {} but this FMU is {guid}", String::from_utf8_lossy(g)));
    }
    postcard::from_bytes(&bytes[gstart + glen..]).map_err(|e| format!("serialised FMU state is corrupt: {e}"))
}

/// fmi2SerializedFMUstateSize.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn serialized_fmu_state_size<M: CoSimModel>(c: fmi2Component, state: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SerializedFMUstateSize", |inst| {
            let b = state_ref(inst, "fmi2SerializedFMUstateSize", state)?;
            if size.is_null() {
                return Err(inst.error("fmi2SerializedFMUstateSize: size pointer is NULL."));
            }
            let bytes = serialize_core(inst.info.guid, &b.core).map_err(|m| inst.error(&format!("fmi2SerializedFMUstateSize: {m}")))?;
            *size = bytes.len();
            Ok(fmi2Status_fmi2OK)
        })
    }
}

/// fmi2SerializeFMUstate.
///
/// # Safety
/// FMI 2.0 contract: `buffer` holds `size` bytes.
pub unsafe fn serialize_fmu_state<M: CoSimModel>(c: fmi2Component, state: fmi2FMUstate, buffer: *mut fmi2Byte, size: usize) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2SerializeFMUstate", |inst| {
            let b = state_ref(inst, "fmi2SerializeFMUstate", state)?;
            let bytes = serialize_core(inst.info.guid, &b.core).map_err(|m| inst.error(&format!("fmi2SerializeFMUstate: {m}")))?;
            if buffer.is_null() || size < bytes.len() {
                return Err(inst.error(&format!(
                    "fmi2SerializeFMUstate: buffer of {size} bytes is too small (or NULL); {} bytes are needed (see fmi2SerializedFMUstateSize).",
                    bytes.len()
                )));
            }
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), buffer as *mut u8, bytes.len());
            Ok(fmi2Status_fmi2OK)
        })
    }
}

/// fmi2DeSerializeFMUstate.
///
/// # Safety
/// FMI 2.0 contract: `buffer` holds `size` bytes; `*state` is null or a state of this FMU.
pub unsafe fn deserialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    buffer: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, "fmi2DeSerializeFMUstate", |inst| {
            if state.is_null() || (buffer.is_null() && size > 0) {
                return Err(inst.error("fmi2DeSerializeFMUstate: NULL buffer or FMUstate pointer."));
            }
            let bytes = if size == 0 { &[][..] } else { std::slice::from_raw_parts(buffer as *const u8, size) };
            let core = deserialize_core::<M>(inst.info.guid, bytes).map_err(|m| inst.error(&format!("fmi2DeSerializeFMUstate: {m}")))?;
            let existing = *state as *mut StateBox<M>;
            if !existing.is_null() {
                state_ref(inst, "fmi2DeSerializeFMUstate", *state)?;
                (*existing).core = core;
            } else {
                *state = Box::into_raw(Box::new(StateBox { magic: STATE_BOX_MAGIC, core })) as fmi2FMUstate;
            }
            Ok(fmi2Status_fmi2OK)
        })
    }
}
