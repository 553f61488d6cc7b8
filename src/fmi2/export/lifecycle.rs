//! The lifecycle entry points: instantiate, free, debug logging, setup, initialisation mode,
//! terminate, reset.

use std::ffi::{CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use fmi_sys::fmi2::*;

use super::super::model::{CoSimModel, Phase};
use super::super::xml::LOG_CATEGORIES;
use super::{ALL_PHASES, Core, Instance, c_str, entry, index_variables, instance, slice};

/// Logs through a callback set when there is no instance yet (instantiation errors).
fn log_without_instance(functions: &fmi2CallbackFunctions, name: *const c_char, message: &str) {
    if let Some(logger) = functions.logger {
        let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
        let fallback = c"?";
        let name = if name.is_null() { fallback.as_ptr() } else { name };
        // SAFETY: the logger was supplied by the importer; `name` is the importer's NUL-terminated
        // instance name (alive during the call) or a literal, the other strings are literals or owned
        // here, and all outlive the call.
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
    // SAFETY: by the FMI contract `functions` is NULL or points to the importer's callback struct,
    // and the strings are NULL or NUL-terminated, all alive during the call.
    let (functions, name, guid) = unsafe { (functions.as_ref().copied(), c_str(instance_name), c_str(guid)) };
    let Some(functions) = functions else { return std::ptr::null_mut() };
    if functions.logger.is_none() {
        return std::ptr::null_mut();
    }
    let result = catch_unwind(AssertUnwindSafe(|| {
        let info = M::info();
        let name = match name {
            Some(n) if !n.is_empty() => n.to_string(),
            _ => return Err("fmi2Instantiate: missing instance name.".to_string()),
        };
        if fmu_type != fmi2Type_fmi2CoSimulation {
            return Err(format!(
                "fmi2Instantiate: {} supports only co-simulation (fmi2CoSimulation), not model exchange.",
                info.model_identifier
            ));
        }
        match guid {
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
            function: "fmi2Instantiate",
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
        // SAFETY: not NULL, so by the caller's promise a box made by `Box::into_raw` in `instantiate`
        // and not freed yet; the importer does not use `c` after this call.
        let b = unsafe { Box::from_raw(c as *mut Instance<M>) };
        let _ = catch_unwind(AssertUnwindSafe(move || drop(b)));
    }
}

/// fmi2SetDebugLogging.
///
/// # Safety
/// FMI 2.0 contract: `categories` points to `n` NULL or NUL-terminated strings.
pub unsafe fn set_debug_logging<M: CoSimModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: by the FMI contract `c` is NULL or a live instance of this FMU, and `categories` holds
    // `n` strings, each NULL or NUL-terminated, all alive during the call.
    let (inst, names) = unsafe { (instance::<M>(c), slice(categories, n).map(|cs| cs.iter().map(|&p| c_str(p)).collect::<Vec<_>>())) };
    entry(inst, "fmi2SetDebugLogging", ALL_PHASES, |inst| {
        let on = logging_on != 0;
        if n == 0 {
            inst.logging_on = on;
            for cat in inst.categories.iter_mut() {
                cat.1 = on;
            }
            return Ok(fmi2Status_fmi2OK);
        }
        let Some(names) = names else {
            return Err(inst.error("categories is NULL but nCategories > 0."));
        };
        for name in &names {
            match name {
                Some(nm) if inst.categories.iter().any(|(c, _)| c == nm) => {}
                other => {
                    let known: Vec<&str> = inst.categories.iter().map(|(c, _)| *c).collect();
                    return Err(inst.error(&format!("unknown log category {:?}; known: {}.", other.unwrap_or("NULL"), known.join(", "))));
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

/// fmi2SetupExperiment.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn setup_experiment<M: CoSimModel>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` as the caller promises (FMI contract).
    let inst = unsafe { instance::<M>(c) };
    entry(inst, "fmi2SetupExperiment", &[Phase::Instantiated], |inst| {
        if !start_time.is_finite() {
            return Err(inst.error(&format!("startTime must be finite, was {start_time}.")));
        }
        let stop = if stop_time_defined != 0 {
            if !(stop_time >= start_time) {
                return Err(inst.error(&format!("stopTime ({stop_time}) must not be before startTime ({start_time}).")));
            }
            Some(stop_time)
        } else {
            None
        };
        // a defined tolerance that is not a tolerance is ignored with a warning (some importers
        // always define one), a valid one goes to the model
        let mut status = fmi2Status_fmi2OK;
        let tolerance = match (tolerance_defined != 0, tolerance) {
            (true, t) if t.is_finite() && t > 0.0 => Some(t),
            (true, t) => {
                let msg = format!("{}: toleranceDefined with tolerance {t}, which is not > 0: ignored", inst.function);
                inst.log(fmi2Status_fmi2Warning, "logStatusWarning", &msg);
                status = fmi2Status_fmi2Warning;
                None
            }
            (false, _) => None,
        };
        inst.core.model.set_experiment_tolerance(tolerance);
        inst.core.start_time = start_time;
        inst.core.stop_time = stop;
        inst.core.time = start_time;
        inst.core.last_successful_time = start_time;
        Ok(status)
    })
}

/// fmi2EnterInitializationMode.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn enter_initialization_mode<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` as the caller promises (FMI contract).
    let inst = unsafe { instance::<M>(c) };
    entry(inst, "fmi2EnterInitializationMode", &[Phase::Instantiated], |inst| {
        inst.core.phase = Phase::InitializationMode;
        inst.core.dirty = true;
        Ok(fmi2Status_fmi2OK)
    })
}

/// fmi2ExitInitializationMode: validates the parameters and builds the initial state.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn exit_initialization_mode<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` as the caller promises (FMI contract).
    let inst = unsafe { instance::<M>(c) };
    entry(inst, "fmi2ExitInitializationMode", &[Phase::InitializationMode], |inst| {
        if let Err(s) = inst.ensure_initialized() {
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

/// fmi2Terminate.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn terminate<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` as the caller promises (FMI contract).
    let inst = unsafe { instance::<M>(c) };
    entry(inst, "fmi2Terminate", &[Phase::StepComplete, Phase::StepFailed], |inst| {
        inst.core.model.terminate();
        inst.flush_model_log();
        inst.core.phase = Phase::Terminated;
        Ok(fmi2Status_fmi2OK)
    })
}

/// fmi2Reset: back to Instantiated with the start values.
///
/// # Safety
/// FMI 2.0 contract.
pub unsafe fn reset<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` as the caller promises (FMI contract).
    let inst = unsafe { instance::<M>(c) };
    entry(inst, "fmi2Reset", ALL_PHASES, |inst| {
        inst.core = Core::new();
        Ok(fmi2Status_fmi2OK)
    })
}
