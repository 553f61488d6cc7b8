//! The value entry points: get and set Real, Integer and Boolean (String: none in these models), and
//! the derivative functions, which these FMUs do not provide.

use fmi_sys::fmi2::*;

use super::super::model::{CoSimModel, Phase, VarType};
use super::{Fail, Instance, entry, instance, slice, slice_mut, unsupported};

/// The states in which values may be read.
const GET_PHASES: &[Phase] = &[Phase::InitializationMode, Phase::StepComplete, Phase::StepFailed, Phase::Terminated, Phase::Error];
/// The states in which values may be set (which variable may be set when: [`super::super::Variable::settable_in`]).
const SET_PHASES: &[Phase] = &[Phase::Instantiated, Phase::InitializationMode, Phase::StepComplete];

/// The body of fmi2GetReal, fmi2GetInteger and fmi2GetBoolean: `read` gives the value of one value
/// reference of type `ty`, written to the matching element of `values`.
fn get_values<M: CoSimModel, T>(
    inst: Option<&mut Instance<M>>,
    function: &'static str,
    ty: VarType,
    vrs: Option<&[fmi2ValueReference]>,
    values: Option<&mut [T]>,
    read: impl Fn(&mut M, u32) -> Result<T, String>,
) -> fmi2Status {
    entry(inst, function, GET_PHASES, |inst| {
        // (`slice` gives empty slices, never None, when nvr is 0)
        let (Some(vrs), Some(values)) = (vrs, values) else {
            return Err(inst.error("NULL value reference or value array."));
        };
        if vrs.is_empty() {
            return Ok(fmi2Status_fmi2OK);
        }
        inst.ensure_initialized()?;
        for (&r, out) in vrs.iter().zip(values) {
            inst.variable(ty, r)?;
            *out = read(&mut inst.core.model, r).map_err(|m| inst.error(&m))?;
        }
        Ok(fmi2Status_fmi2OK)
    })
}

/// fmi2GetReal.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` point to `nvr` elements.
pub unsafe fn get_real<M: CoSimModel>(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Real) -> fmi2Status {
    // SAFETY: by the FMI contract `c` is NULL or a live instance of this FMU, and `vr` and `value`
    // hold `nvr` elements, alive and not aliased during the call.
    let (inst, vrs, values) = unsafe { (instance::<M>(c), slice(vr, nvr), slice_mut(value, nvr)) };
    get_values(inst, "fmi2GetReal", VarType::Real, vrs, values, M::get_real)
}

/// fmi2GetInteger.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` point to `nvr` elements.
pub unsafe fn get_integer<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: as in `get_real`.
    let (inst, vrs, values) = unsafe { (instance::<M>(c), slice(vr, nvr), slice_mut(value, nvr)) };
    get_values(inst, "fmi2GetInteger", VarType::Integer, vrs, values, M::get_integer)
}

/// fmi2GetBoolean.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` point to `nvr` elements.
pub unsafe fn get_boolean<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: as in `get_real`.
    let (inst, vrs, values) = unsafe { (instance::<M>(c), slice(vr, nvr), slice_mut(value, nvr)) };
    get_values(inst, "fmi2GetBoolean", VarType::Boolean, vrs, values, |m: &mut M, r| m.get_boolean(r).map(|b| b as fmi2Boolean))
}

/// May the variable `vr` of type `ty` be set in the instance's state? (The error names it.)
fn check_settable<M: CoSimModel>(inst: &Instance<M>, ty: VarType, vr: u32) -> Result<(), Fail> {
    let var = inst.variable(ty, vr)?;
    if !var.settable_in(inst.core.phase) {
        return Err(inst.error(&format!(
            "variable {} ({} {}) cannot be set in state {}.",
            var.name,
            var.variability.as_str(),
            var.causality.as_str(),
            inst.core.phase.name()
        )));
    }
    Ok(())
}

/// The body of fmi2SetReal, fmi2SetInteger and fmi2SetBoolean. Every value is checked first (may
/// the variable be set now, does `check` refuse the value) before any is applied with `write`, so a
/// refused call changes nothing.
fn set_values<M: CoSimModel, T: Copy>(
    inst: Option<&mut Instance<M>>,
    function: &'static str,
    ty: VarType,
    vrs: Option<&[fmi2ValueReference]>,
    values: Option<&[T]>,
    check: impl Fn(T) -> Option<String>,
    write: impl Fn(&mut M, u32, T) -> Result<(), String>,
) -> fmi2Status {
    entry(inst, function, SET_PHASES, |inst| {
        // (`slice` gives empty slices, never None, when nvr is 0)
        let (Some(vrs), Some(values)) = (vrs, values) else {
            return Err(inst.error("NULL value reference or value array."));
        };
        if vrs.is_empty() {
            return Ok(fmi2Status_fmi2OK);
        }
        for (&r, &v) in vrs.iter().zip(values) {
            check_settable(inst, ty, r)?;
            if let Some(problem) = check(v) {
                let name = inst.variable(ty, r)?.name;
                return Err(inst.error(&format!("value of {name} {problem}; refused.")));
            }
        }
        for (&r, &v) in vrs.iter().zip(values) {
            let name = inst.variable(ty, r)?.name;
            write(&mut inst.core.model, r, v).map_err(|m| inst.error(&format!("{name}: {m}")))?;
        }
        if inst.core.phase != Phase::StepComplete {
            inst.core.dirty = true;
        }
        Ok(fmi2Status_fmi2OK)
    })
}

/// fmi2SetReal: NaN and infinities are refused here, before the model sees them.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` point to `nvr` elements.
pub unsafe fn set_real<M: CoSimModel>(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Real) -> fmi2Status {
    // SAFETY: by the FMI contract `c` is NULL or a live instance of this FMU, and `vr` and `value`
    // hold `nvr` elements, alive during the call.
    let (inst, vrs, values) = unsafe { (instance::<M>(c), slice(vr, nvr), slice(value, nvr)) };
    let check = |v: f64| {
        if v.is_nan() {
            Some("is NaN".to_string())
        } else if v.is_infinite() {
            Some(format!("is {v}"))
        } else {
            None
        }
    };
    set_values(inst, "fmi2SetReal", VarType::Real, vrs, values, check, M::set_real)
}

/// fmi2SetInteger.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` point to `nvr` elements.
pub unsafe fn set_integer<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    // SAFETY: as in `set_real`.
    let (inst, vrs, values) = unsafe { (instance::<M>(c), slice(vr, nvr), slice(value, nvr)) };
    set_values(inst, "fmi2SetInteger", VarType::Integer, vrs, values, |_| None, M::set_integer)
}

/// fmi2SetBoolean.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` point to `nvr` elements.
pub unsafe fn set_boolean<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    // SAFETY: as in `set_real`.
    let (inst, vrs, values) = unsafe { (instance::<M>(c), slice(vr, nvr), slice(value, nvr)) };
    set_values(inst, "fmi2SetBoolean", VarType::Boolean, vrs, values, |_| None, |m: &mut M, r, v: fmi2Boolean| m.set_boolean(r, v != 0))
}

/// fmi2GetString / fmi2SetString: these models have no String variables.
///
/// # Safety
/// FMI 2.0 contract: `c` is NULL or an instance of this FMU.
pub unsafe fn no_strings<M: CoSimModel>(c: fmi2Component, function: &'static str, nvr: usize) -> fmi2Status {
    // SAFETY: `c` as the caller promises.
    let inst = unsafe { instance::<M>(c) };
    let phases = if function == "fmi2SetString" { SET_PHASES } else { GET_PHASES };
    entry(inst, function, phases, |inst| {
        if nvr == 0 {
            return Ok(fmi2Status_fmi2OK);
        }
        Err(inst.error("this model has no String variables."))
    })
}

/// fmi2GetDirectionalDerivative: not provided.
///
/// # Safety
/// FMI 2.0 contract: `c` is NULL or an instance of this FMU.
pub unsafe fn get_directional_derivative<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` as the caller promises.
    unsafe { unsupported::<M>(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false") }
}

/// fmi2SetRealInputDerivatives: not provided.
///
/// # Safety
/// FMI 2.0 contract: `c` is NULL or an instance of this FMU.
pub unsafe fn set_real_input_derivatives<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` as the caller promises.
    unsafe { unsupported::<M>(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false") }
}

/// fmi2GetRealOutputDerivatives: not provided.
///
/// # Safety
/// FMI 2.0 contract: `c` is NULL or an instance of this FMU.
pub unsafe fn get_real_output_derivatives<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` as the caller promises.
    unsafe { unsupported::<M>(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0") }
}
