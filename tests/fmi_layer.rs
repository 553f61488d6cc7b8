//! The export layer driven in-process through its C entry points, with a tiny test model that can
//! be told to panic or to fail a step: checks the panic guard, Discard handling and
//! fmi2LastSuccessfulTime, which the real models cannot be made to do on demand.

mod fmi_support;
use fmi_support::log_contains;

use artery_cosim::fmi_sys::fmi2::*;
use artery_cosim::fmi2::export as e;
use artery_cosim::fmi2::{Capabilities, CoSimModel, DefaultExperiment, ModelInfo, StepFailure, table};
use serde::{Deserialize, Serialize};

/// x' = -k x, with a step that panics past `panic_at` and fails (Discard) past `fail_at`.
#[derive(Clone, Serialize, Deserialize)]
struct Decay {
    p: [f64; 3], // k, panic_at, fail_at
    x: f64,
    t: f64,
}

const PARAMS: &[table::ParamSpec<[f64; 3]>] = &[
    table::ParamSpec { name: "k", unit: "1", display: None, description: "rate", get: |p| p[0], set: |p, v| p[0] = v },
    table::ParamSpec { name: "panic_at", unit: "s", display: None, description: "", get: |p| p[1], set: |p, v| p[1] = v },
    table::ParamSpec { name: "fail_at", unit: "s", display: None, description: "", get: |p| p[2], set: |p, v| p[2] = v },
];
const OUTPUTS: &[table::OutputSpec<f64>] = &[table::OutputSpec { name: "x", unit: "1", display: None, description: "", get: |x| *x }];

impl CoSimModel for Decay {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "Decay",
            model_identifier: "Decay",
            guid: "{decay}",
            description: "test model",
            version: "0",
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.1, tolerance: None },
            variables: table::variables(&[], &[], OUTPUTS, PARAMS, &[], &[1.0, 1e9, 1e9]),
            capabilities: Capabilities::NONE,
        }
    }
    fn new() -> Self {
        Decay { p: [1.0, 1e9, 1e9], x: 1.0, t: 0.0 }
    }
    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        match table::real_slot(vr, 0, 1, 3) {
            Some(table::RealSlot::Output(_)) => Ok(self.x),
            Some(table::RealSlot::Param(i)) => Ok(self.p[i]),
            _ => Err("bad vr".into()),
        }
    }
    fn set_real(&mut self, vr: u32, v: f64) -> Result<(), String> {
        match table::real_slot(vr, 0, 1, 3) {
            Some(table::RealSlot::Param(i)) => self.p[i] = v,
            _ => return Err("bad vr".into()),
        }
        Ok(())
    }
    fn initialize(&mut self, t0: f64) -> Result<(), String> {
        if self.p[0] < 0.0 {
            return Err(format!("invalid parameter k: must be >= 0, is {}", self.p[0]));
        }
        self.x = 1.0;
        self.t = t0;
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure> {
        let n = 10;
        for i in 0..n {
            let tt = t + h * i as f64 / n as f64;
            if tt >= self.p[1] {
                panic!("test panic at t = {tt}");
            }
            if tt >= self.p[2] {
                return Err(StepFailure::Discard { last_good_time: tt, message: "cannot go on".into() });
            }
            self.x *= (-self.p[0] * h / n as f64).exp();
            self.t = tt + h / n as f64;
        }
        Ok(())
    }
}

fn instantiate() -> fmi2Component {
    fmi_support::instantiate::<Decay>(c"t", c"{decay}", false)
}

fn start(c: fmi2Component, params: &[(u32, f64)]) {
    unsafe {
        assert_eq!(e::setup_experiment::<Decay>(c, 0, 0.0, 0.0, 0, 0.0), fmi2Status_fmi2OK);
        for (vr, v) in params {
            assert_eq!(e::set_real::<Decay>(c, vr, 1, v), fmi2Status_fmi2OK);
        }
        assert_eq!(e::enter_initialization_mode::<Decay>(c), fmi2Status_fmi2OK);
        assert_eq!(e::exit_initialization_mode::<Decay>(c), fmi2Status_fmi2OK);
    }
}

#[test]
fn a_panic_in_the_model_is_caught_and_reported() {
    let c = instantiate();
    start(c, &[(2, 0.25)]); // panic_at (vr 2: after the output x at vr 0 and k at vr 1)
    unsafe {
        assert_eq!(e::do_step::<Decay>(c, 0.0, 0.2), fmi2Status_fmi2OK);
        assert_eq!(e::do_step::<Decay>(c, 0.2, 0.2), fmi2Status_fmi2Error);
        assert!(log_contains("panic caught at the FMI boundary): test panic at t = 0.2"));
        // the instance is in the Error state: stepping is refused, reset brings it back
        assert_eq!(e::do_step::<Decay>(c, 0.2, 0.2), fmi2Status_fmi2Error);
        assert!(log_contains("the instance is in state Error"));
        assert_eq!(e::reset::<Decay>(c), fmi2Status_fmi2OK);
        start(c, &[]);
        assert_eq!(e::do_step::<Decay>(c, 0.0, 0.5), fmi2Status_fmi2OK);
        let mut x = 0.0;
        assert_eq!(e::get_real::<Decay>(c, &0, 1, &mut x), fmi2Status_fmi2OK);
        assert!((x - (-0.5f64).exp()).abs() < 1e-12, "x = {x}");
        e::free_instance::<Decay>(c);
    }
}

#[test]
fn a_failed_step_is_a_discard_with_the_last_successful_time() {
    let c = instantiate();
    start(c, &[(3, 0.335)]); // fail_at: the step from 0.3 stops after sub-steps to 0.36
    unsafe {
        assert_eq!(e::do_step::<Decay>(c, 0.0, 0.3), fmi2Status_fmi2OK);
        assert_eq!(e::do_step::<Decay>(c, 0.3, 0.3), fmi2Status_fmi2Discard);
        let mut t = 0.0;
        assert_eq!(
            e::get_status::<Decay>(c, "fmi2GetRealStatus", fmi2StatusKind_fmi2LastSuccessfulTime, e::StatusValue::Real(&mut t)),
            fmi2Status_fmi2OK
        );
        assert!((t - 0.36).abs() < 1e-12, "last successful time {t}");
        let mut term = 0;
        assert_eq!(
            e::get_status::<Decay>(c, "fmi2GetBooleanStatus", fmi2StatusKind_fmi2Terminated, e::StatusValue::Boolean(&mut term)),
            fmi2Status_fmi2OK
        );
        assert_eq!(term, 1);
        assert!(log_contains("state kept at t = 0.36"));
        // outputs at the last good time are still readable
        let mut x = 0.0;
        assert_eq!(e::get_real::<Decay>(c, &0, 1, &mut x), fmi2Status_fmi2OK);
        assert!((x - (-0.36f64).exp()).abs() < 1e-9, "x = {x}");
        // terminate is allowed in StepFailed
        assert_eq!(e::terminate::<Decay>(c), fmi2Status_fmi2OK);
        e::free_instance::<Decay>(c);
    }
}

#[test]
fn a_bad_parameter_is_refused_at_initialisation_and_a_null_instance_is_an_error() {
    let c = instantiate();
    unsafe {
        assert_eq!(e::setup_experiment::<Decay>(c, 0, 0.0, 0.0, 0, 0.0), fmi2Status_fmi2OK);
        assert_eq!(e::set_real::<Decay>(c, &1, 1, &-2.0), fmi2Status_fmi2OK);
        assert_eq!(e::enter_initialization_mode::<Decay>(c), fmi2Status_fmi2OK);
        assert_eq!(e::exit_initialization_mode::<Decay>(c), fmi2Status_fmi2Error);
        assert!(log_contains("initialisation failed: invalid parameter k: must be >= 0, is -2"));
        assert_eq!(e::do_step::<Decay>(std::ptr::null_mut(), 0.0, 0.1), fmi2Status_fmi2Error);
        e::free_instance::<Decay>(c);
        e::free_instance::<Decay>(std::ptr::null_mut());
    }
}

/// An instance stepped to t = 0.4 s, its FMU state and that state serialised (checked: size query,
/// serialisation into a buffer of exactly that size).
fn serialised_after_a_step() -> (fmi2Component, fmi2FMUstate, Vec<fmi2Byte>) {
    let c = instantiate();
    start(c, &[]);
    unsafe {
        assert_eq!(e::do_step::<Decay>(c, 0.0, 0.4), fmi2Status_fmi2OK);
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(e::get_fmu_state::<Decay>(c, &mut s), fmi2Status_fmi2OK);
        let mut size = 0usize;
        assert_eq!(e::serialized_fmu_state_size::<Decay>(c, s, &mut size), fmi2Status_fmi2OK);
        let mut buf = vec![0 as fmi2Byte; size];
        assert_eq!(e::serialize_fmu_state::<Decay>(c, s, buf.as_mut_ptr(), size), fmi2Status_fmi2OK);
        (c, s, buf)
    }
}

#[test]
fn serialised_state_round_trips_and_rejects_another_guid() {
    let (c, mut s, mut buf) = serialised_after_a_step();
    let size = buf.len();
    unsafe {
        assert_eq!(e::serialize_fmu_state::<Decay>(c, s, buf.as_mut_ptr(), size - 1), fmi2Status_fmi2Error);
        let bytes: Vec<u8> = buf.iter().map(|b| *b as u8).collect();
        assert_eq!(&bytes[..8], e::STATE_MAGIC);
        assert!(e::deserialize_core::<Decay>("{other}", &bytes).err().unwrap().contains("belongs to GUID {decay}"));
        let core = e::deserialize_core::<Decay>("{decay}", &bytes).unwrap();
        assert!((core.model.x - (-0.4f64).exp()).abs() < 1e-12);
        assert!((core.time - 0.4).abs() < 1e-15);
        let mut s2: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(e::deserialize_fmu_state::<Decay>(c, buf.as_ptr(), size, &mut s2), fmi2Status_fmi2OK);
        assert_eq!(e::free_fmu_state::<Decay>(c, &mut s), fmi2Status_fmi2OK);
        assert!(s.is_null());
        assert_eq!(e::free_fmu_state::<Decay>(c, &mut s2), fmi2Status_fmi2OK);
        e::free_instance::<Decay>(c);
    }
}

/// The deserialised state is used, not only decoded: the instance moves on to t = 0.7, is set to the
/// state deserialised from the t = 0.4 bytes, reads x(0.4) and continues from there as the original
/// run would (x = e^-0.5 at 0.5).
#[test]
fn a_deserialised_state_restores_the_instance() {
    let (c, mut s, buf) = serialised_after_a_step();
    unsafe {
        let mut s2: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(e::deserialize_fmu_state::<Decay>(c, buf.as_ptr(), buf.len(), &mut s2), fmi2Status_fmi2OK);
        assert!(!s2.is_null());
        let mut x = 0.0;
        assert_eq!(e::do_step::<Decay>(c, 0.4, 0.3), fmi2Status_fmi2OK);
        assert_eq!(e::get_real::<Decay>(c, &0, 1, &mut x), fmi2Status_fmi2OK);
        assert!((x - (-0.7f64).exp()).abs() < 1e-12, "x = {x}");
        assert_eq!(e::set_fmu_state::<Decay>(c, s2), fmi2Status_fmi2OK);
        assert_eq!(e::get_real::<Decay>(c, &0, 1, &mut x), fmi2Status_fmi2OK);
        let bytes: Vec<u8> = buf.iter().map(|b| *b as u8).collect();
        assert_eq!(x, e::deserialize_core::<Decay>("{decay}", &bytes).unwrap().model.x, "restored x = {x}");
        assert!((x - (-0.4f64).exp()).abs() < 1e-12, "restored x = {x}");
        assert_eq!(e::do_step::<Decay>(c, 0.4, 0.1), fmi2Status_fmi2OK);
        assert_eq!(e::get_real::<Decay>(c, &0, 1, &mut x), fmi2Status_fmi2OK);
        assert!((x - (-0.5f64).exp()).abs() < 1e-12, "after the restore x = {x}");
        assert_eq!(e::free_fmu_state::<Decay>(c, &mut s), fmi2Status_fmi2OK);
        assert_eq!(e::free_fmu_state::<Decay>(c, &mut s2), fmi2Status_fmi2OK);
        e::free_instance::<Decay>(c);
    }
}

#[test]
fn a_serialised_state_with_one_byte_flipped_is_refused_by_its_checksum() {
    let (c, mut s, buf) = serialised_after_a_step();
    let size = buf.len();
    unsafe {
        let good: Vec<u8> = buf.iter().map(|b| *b as u8).collect();
        assert!(e::deserialize_core::<Decay>("{decay}", &good).is_ok());
        // the GUID, the start, middle and end of the payload, the checksum itself (the magic and
        // the version have their own messages)
        let guid_at = 16;
        for pos in [guid_at, guid_at + 3, 24, size / 2, size - 5, size - 1] {
            for bit in [0x01u8, 0x80] {
                let mut bad = good.clone();
                bad[pos] ^= bit;
                let err = e::deserialize_core::<Decay>("{decay}", &bad).err().unwrap_or_else(|| panic!("byte {pos} ^ {bit:#x} accepted"));
                assert!(err.contains("CRC-32 checksum"), "byte {pos}: {err}");
                // through the C API: fmi2Error with the message, the state slot untouched
                let mut s2: fmi2FMUstate = std::ptr::null_mut();
                let raw: Vec<fmi2Byte> = bad.iter().map(|b| *b as fmi2Byte).collect();
                assert_eq!(e::deserialize_fmu_state::<Decay>(c, raw.as_ptr(), size, &mut s2), fmi2Status_fmi2Error);
                assert!(s2.is_null());
                assert_eq!(e::reset::<Decay>(c), fmi2Status_fmi2OK);
            }
        }
        assert!(log_contains("fmi2DeSerializeFMUstate: serialised FMU state is corrupt: its CRC-32 checksum is"));
        let mut cut = good.clone();
        cut.truncate(size - 9);
        assert!(e::deserialize_core::<Decay>("{decay}", &cut).err().unwrap().contains("checksum"));
        assert!(e::deserialize_core::<Decay>("{decay}", &good[..18]).err().unwrap().contains("truncated"));
        assert_eq!(e::free_fmu_state::<Decay>(c, &mut s), fmi2Status_fmi2OK);
        e::free_instance::<Decay>(c);
    }
}

#[test]
fn after_an_error_only_reset_free_state_restore_and_diagnosis_are_allowed() {
    let c = instantiate();
    start(c, &[]);
    unsafe {
        assert_eq!(e::do_step::<Decay>(c, 0.0, 0.1), fmi2Status_fmi2OK);
        let mut saved: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(e::get_fmu_state::<Decay>(c, &mut saved), fmi2Status_fmi2OK);
        // a bad argument: fmi2Error, and from now on the instance is in state Error
        assert_eq!(e::do_step::<Decay>(c, 0.5, 0.1), fmi2Status_fmi2Error);
        assert!(log_contains("fmi2DoStep: expected currentCommunicationPoint = 0.1 but was 0.5"));
        // refused, each naming itself and the state
        assert_eq!(e::do_step::<Decay>(c, 0.1, 0.1), fmi2Status_fmi2Error);
        assert!(log_contains("fmi2DoStep: Illegal call sequence: the instance is in state Error"));
        assert_eq!(e::set_real::<Decay>(c, &1, 1, &2.0), fmi2Status_fmi2Error);
        assert!(log_contains("fmi2SetReal: Illegal call sequence: the instance is in state Error"));
        assert_eq!(e::terminate::<Decay>(c), fmi2Status_fmi2Error);
        assert!(log_contains("fmi2Terminate: Illegal call sequence: the instance is in state Error"));
        assert_eq!(e::setup_experiment::<Decay>(c, 0, 0.0, 0.0, 0, 0.0), fmi2Status_fmi2Error);
        assert_eq!(e::enter_initialization_mode::<Decay>(c), fmi2Status_fmi2Error);
        assert_eq!(e::exit_initialization_mode::<Decay>(c), fmi2Status_fmi2Error);
        // allowed, for diagnosis: getters, status queries, FMU-state functions, debug logging
        let mut x = 0.0;
        assert_eq!(e::get_real::<Decay>(c, &0, 1, &mut x), fmi2Status_fmi2OK);
        assert!((x - (-0.1f64).exp()).abs() < 1e-12);
        let mut t = -1.0;
        assert_eq!(
            e::get_status::<Decay>(c, "fmi2GetRealStatus", fmi2StatusKind_fmi2LastSuccessfulTime, e::StatusValue::Real(&mut t)),
            fmi2Status_fmi2OK
        );
        assert!((t - 0.1).abs() < 1e-15);
        let mut in_error: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(e::get_fmu_state::<Decay>(c, &mut in_error), fmi2Status_fmi2OK);
        let mut size = 0usize;
        assert_eq!(e::serialized_fmu_state_size::<Decay>(c, in_error, &mut size), fmi2Status_fmi2OK);
        assert_eq!(e::free_fmu_state::<Decay>(c, &mut in_error), fmi2Status_fmi2OK);
        assert_eq!(e::set_debug_logging::<Decay>(c, 1, 0, std::ptr::null()), fmi2Status_fmi2OK);
        // a state saved before the error brings the instance back to StepComplete
        assert_eq!(e::set_fmu_state::<Decay>(c, saved), fmi2Status_fmi2OK);
        assert_eq!(e::do_step::<Decay>(c, 0.1, 0.1), fmi2Status_fmi2OK);
        // so does fmi2Reset, after another error
        assert_eq!(e::get_real::<Decay>(c, &99, 1, &mut x), fmi2Status_fmi2Error);
        assert_eq!(e::do_step::<Decay>(c, 0.2, 0.1), fmi2Status_fmi2Error);
        assert_eq!(e::reset::<Decay>(c), fmi2Status_fmi2OK);
        start(c, &[]);
        assert_eq!(e::do_step::<Decay>(c, 0.0, 0.1), fmi2Status_fmi2OK);
        assert_eq!(e::free_fmu_state::<Decay>(c, &mut saved), fmi2Status_fmi2OK);
        e::free_instance::<Decay>(c);
    }
}
