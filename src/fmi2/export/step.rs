//! The step entry points: do step, cancel step, and the status queries.

use fmi_sys::fmi2::*;

use super::super::model::{CoSimModel, Phase, StepFailure};
use super::{entry, instance, unsupported};

/// Relative tolerance on `currentCommunicationPoint` (against the instance's own clock).
const TIME_TOLERANCE: f64 = 1e-9;

/// The states in which the status queries answer.
const STATUS_PHASES: &[Phase] = &[Phase::StepComplete, Phase::StepFailed, Phase::Terminated, Phase::Error];

/// fmi2DoStep.
///
/// # Safety
/// FMI 2.0 contract: `c` is NULL or an instance of this FMU.
pub unsafe fn do_step<M: CoSimModel>(c: fmi2Component, t: fmi2Real, h: fmi2Real) -> fmi2Status {
    // SAFETY: `c` as the caller promises.
    let inst = unsafe { instance::<M>(c) };
    entry(inst, "fmi2DoStep", &[Phase::StepComplete], |inst| {
        let now = inst.core.time;
        if !(h > 0.0) || !h.is_finite() {
            return Err(inst.error(&format!("communicationStepSize must be positive and finite, was {h}.")));
        }
        if !t.is_finite() || (t - now).abs() > TIME_TOLERANCE * now.abs().max(1.0) {
            return Err(inst.error(&format!("expected currentCommunicationPoint = {now} but was {t}.")));
        }
        if let Some(stop) = inst.core.stop_time
            && t + h > stop + TIME_TOLERANCE * stop.abs().max(1.0)
        {
            return Err(inst.error(&format!("the step from {t} by {h} would pass the stopTime {stop} given in fmi2SetupExperiment.")));
        }
        let result = inst.core.model.do_step(t, h);
        inst.flush_model_log();
        match result {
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
                Ok(inst.discard(&format!("step from t = {t} s by {h} s discarded; state kept at t = {last_good_time} s: {message}")))
            }
            Err(StepFailure::Error(message)) => {
                inst.core.phase = Phase::Error;
                Err(inst.error(&format!("step from t = {t} s by {h} s failed: {message}")))
            }
        }
    })
}

/// fmi2CancelStep: steps are never asynchronous, so there is nothing to cancel.
///
/// # Safety
/// FMI 2.0 contract: `c` is NULL or an instance of this FMU.
pub unsafe fn cancel_step<M: CoSimModel>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` as the caller promises.
    unsafe { unsupported::<M>(c, "fmi2CancelStep", "steps are never asynchronous (fmi2DoStep does not return fmi2Pending)") }
}

/// The output argument of fmi2GetStatus, fmi2GetRealStatus, fmi2GetIntegerStatus,
/// fmi2GetBooleanStatus, fmi2GetStringStatus.
pub enum StatusValue {
    Status(*mut fmi2Status),
    Real(*mut fmi2Real),
    Integer(*mut fmi2Integer),
    Boolean(*mut fmi2Boolean),
    String(*mut fmi2String),
}

/// A [`StatusValue`] this FMU may write: the ones it answers, if not NULL.
enum StatusOut<'a> {
    /// A status pointer that is not NULL (never written: no fmi2DoStepStatus without fmi2Pending).
    Status,
    Real(&'a mut fmi2Real),
    Boolean(&'a mut fmi2Boolean),
    /// NULL, or a kind of value this FMU never answers (Integer, String).
    None,
}

impl StatusValue {
    /// # Safety
    /// The pointer is NULL or points to one writable value of its type, not accessed otherwise for `'a`.
    unsafe fn out<'a>(self) -> StatusOut<'a> {
        // SAFETY: the caller's promise.
        let out = unsafe {
            match self {
                StatusValue::Status(p) => (!p.is_null()).then_some(StatusOut::Status),
                StatusValue::Real(p) => p.as_mut().map(StatusOut::Real),
                StatusValue::Boolean(p) => p.as_mut().map(StatusOut::Boolean),
                StatusValue::Integer(_) | StatusValue::String(_) => None,
            }
        };
        out.unwrap_or(StatusOut::None)
    }
}

/// The status queries of the C API: fmi2LastSuccessfulTime (Real) and fmi2Terminated (Boolean) are
/// answered; anything else is an fmi2Discard.
///
/// # Safety
/// FMI 2.0 contract: `c` is NULL or an instance of this FMU; `value` is NULL or points to one
/// writable value of its type.
pub unsafe fn get_status<M: CoSimModel>(c: fmi2Component, function: &'static str, kind: fmi2StatusKind, value: StatusValue) -> fmi2Status {
    // SAFETY: the caller's promise (the FMI contract), for the duration of the call.
    let (inst, out) = unsafe { (instance::<M>(c), value.out()) };
    entry(inst, function, STATUS_PHASES, |inst| {
        match (kind, out) {
        (k, StatusOut::Real(p)) if k == fmi2StatusKind_fmi2LastSuccessfulTime => {
            *p = inst.core.last_successful_time;
            Ok(fmi2Status_fmi2OK)
        }
        (k, StatusOut::Boolean(p)) if k == fmi2StatusKind_fmi2Terminated => {
            *p = inst.core.terminated as fmi2Boolean;
            Ok(fmi2Status_fmi2OK)
        }
        (k, StatusOut::Status) if k == fmi2StatusKind_fmi2DoStepStatus => {
            // fmi2DoStep never returns fmi2Pending here (no asynchronous steps).
            Ok(inst.discard("fmi2DoStepStatus is only defined after fmi2Pending, which this FMU never returns."))
        }
        _ => Ok(inst.discard(&format!(
            "status kind {kind} is not provided by this FMU (it answers fmi2LastSuccessfulTime with fmi2GetRealStatus and fmi2Terminated with fmi2GetBooleanStatus)."
        ))),
    }
    })
}
