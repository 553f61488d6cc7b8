//! The value entry points: get and set Real, Integer and Boolean (String: none in these models), and
//! the input and output derivative functions (for models that declare them).

use fmi_sys::fmi2::*;

use super::super::model::{Causality, CoSimModel, Phase, VarType};
use super::{ALL_PHASES, Fail, Instance, entry, instance, slice, slice_mut, unsupported};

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

/// fmi2SetRealInputDerivatives, for a model that declares `canInterpolateInputs` (else refused as
/// not supported). FMI 2.0 section 4.2.1: the restrictions are those of fmi2SetReal, so it is allowed
/// in Instantiated, InitializationMode and StepComplete, for Real inputs only; order 0 is not
/// allowed. Every element is checked before any is applied (a refused call changes nothing): a
/// variable that is not a Real input, an order below 1 and a NaN or infinite derivative are
/// fmi2Error naming the variable. Orders of 2 and more are ignored with fmi2Warning (logged under
/// logStatusWarning): only the first derivative is used, the input is extrapolated linearly.
///
/// # Safety
/// FMI 2.0 contract: `vr`, `order` and `value` point to `nvr` elements.
pub unsafe fn set_real_input_derivatives<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2SetRealInputDerivatives";
    // SAFETY: by the FMI contract `c` is NULL or a live instance of this FMU, and `vr`, `order` and
    // `value` hold `nvr` elements, alive during the call.
    let (inst, vrs, orders, values) = unsafe { (instance::<M>(c), slice(vr, nvr), slice(order, nvr), slice(value, nvr)) };
    // a model without the capability refuses the call in every state, as the other optional functions
    let supported = inst.as_ref().is_some_and(|i| i.info.capabilities.can_interpolate_inputs);
    entry(inst, F, if supported { SET_PHASES } else { ALL_PHASES }, |inst| {
        if !supported {
            return Err(inst.error("not supported: canInterpolateInputs is false"));
        }
        let (Some(vrs), Some(orders), Some(values)) = (vrs, orders, values) else {
            return Err(inst.error("NULL value reference, order or value array."));
        };
        let mut ignored = Vec::new();
        for ((&r, &o), &v) in vrs.iter().zip(orders).zip(values) {
            let var = inst.variable(VarType::Real, r)?;
            let name = var.name;
            if var.causality != Causality::Input {
                return Err(inst.error(&format!(
                    "variable {name} is a {} {}; only Real inputs take derivatives (refused).",
                    var.variability.as_str(),
                    var.causality.as_str()
                )));
            }
            check_settable(inst, VarType::Real, r)?;
            if o < 1 {
                return Err(inst.error(&format!("order {o} of the derivative of {name}: the order must be at least 1 (refused).")));
            }
            if !v.is_finite() {
                let what = if v.is_nan() { "NaN".to_string() } else { v.to_string() };
                return Err(inst.error(&format!("derivative of {name} is {what}; refused.")));
            }
            if o >= 2 {
                ignored.push(format!("{name} (order {o})"));
            }
        }
        for ((&r, &o), &v) in vrs.iter().zip(orders).zip(values) {
            if o == 1 {
                let name = inst.variable(VarType::Real, r)?.name;
                inst.core.model.set_input_derivative(r, v).map_err(|m| inst.error(&format!("{name}: {m}")))?;
            }
        }
        if ignored.is_empty() {
            return Ok(fmi2Status_fmi2OK);
        }
        let msg = format!(
            "{F}: ignored the derivative of {}: only first-order input derivatives are used (the input is extrapolated linearly over the step).",
            ignored.join(", ")
        );
        inst.log(fmi2Status_fmi2Warning, "logStatusWarning", &msg);
        Ok(fmi2Status_fmi2Warning)
    })
}

/// fmi2GetRealOutputDerivatives, for a model that declares `maxOutputDerivativeOrder` >= 1 (else
/// refused as not supported). FMI 2.0 section 4.2.1: the restrictions are those of fmi2GetReal (the
/// same states; in initialisation mode the model is initialised first), the value is the
/// derivative at the FMU's current time (after fmi2DoStep: at the end of the step). A variable that
/// is not a Real output, or an order other than 1 ..= maxOutputDerivativeOrder, is fmi2Error naming
/// the variable.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `order` point to `nvr` elements, `value` to `nvr` writable ones.
pub unsafe fn get_real_output_derivatives<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetRealOutputDerivatives";
    // SAFETY: by the FMI contract `c` is NULL or a live instance of this FMU, `vr` and `order` hold
    // `nvr` elements and `value` `nvr` writable ones, alive and not aliased during the call.
    let (inst, vrs, orders, values) = unsafe { (instance::<M>(c), slice(vr, nvr), slice(order, nvr), slice_mut(value, nvr)) };
    let max = inst.as_ref().map_or(0, |i| i.info.capabilities.max_output_derivative_order);
    entry(inst, F, if max > 0 { GET_PHASES } else { ALL_PHASES }, |inst| {
        if max == 0 {
            return Err(inst.error("not supported: maxOutputDerivativeOrder is 0"));
        }
        let (Some(vrs), Some(orders), Some(values)) = (vrs, orders, values) else {
            return Err(inst.error("NULL value reference, order or value array."));
        };
        if vrs.is_empty() {
            return Ok(fmi2Status_fmi2OK);
        }
        for (&r, &o) in vrs.iter().zip(orders) {
            let var = inst.variable(VarType::Real, r)?;
            let name = var.name;
            if var.causality != Causality::Output {
                return Err(inst.error(&format!(
                    "variable {name} is a {} {}; only Real outputs have derivatives here.",
                    var.variability.as_str(),
                    var.causality.as_str()
                )));
            }
            if o < 1 || o as i64 > max as i64 {
                return Err(inst.error(&format!("order {o} of the derivative of {name}: maxOutputDerivativeOrder is {max}.")));
            }
        }
        inst.ensure_initialized()?;
        for (&r, out) in vrs.iter().zip(values) {
            let name = inst.variable(VarType::Real, r)?.name;
            *out = inst.core.model.get_output_derivative(r).map_err(|m| inst.error(&format!("{name}: {m}")))?;
        }
        Ok(fmi2Status_fmi2OK)
    })
}
