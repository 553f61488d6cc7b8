//! The FMU-state entry points: get, set and free an FMU state, its serialised size, serialise and
//! deserialise it; and the serialised format ([`serialize_core`], [`deserialize_core`]).

use fmi_sys::fmi2::*;

use super::super::model::CoSimModel;
use super::{ALL_PHASES, Core, Fail, Instance, entry, instance, slice, slice_mut};

/// Magic bytes at the start of a serialised FMU state.
pub const STATE_MAGIC: &[u8; 8] = b"ACFMUST\0";
/// Version of the serialised FMU state layout; bump when [`Core`] or a model's state changes shape.
/// 2: the Artery1D settings (n_cells, c_s: Option) and the segment's Newton work struct.
/// 3: a CRC-32 of the whole buffer at its end.
/// 4: the segment's grid carries the outlet impedance `zc` (the weak outlet, docs/stability.md section 7).
/// 5: the input derivatives of every FMU (pending and last slopes) and the segment's Q_u of the two
///    internal steps before the last (its output derivatives).
/// 6: the segment's wall law, friction and momentum-flux coefficients, flow inlet and Windkessel outlet
///    (issue 11; version 5 was left unbumped when they were added).
/// postcard is not self-describing: a field missing from a payload is a decode error, never a serde
/// default, so the structs of a state carry no `#[serde(default)]`, and every change of shape bumps this.
pub const STATE_FORMAT_VERSION: u32 = 6;
/// Marker at the start of every FMU-state box this layer hands out.
const STATE_BOX_MAGIC: u64 = 0x4143_464d_5553_5431;

/// What an `fmi2FMUstate` points to: a box made here, with the magic first.
#[repr(C)]
struct StateBox<M: CoSimModel> {
    magic: u64,
    core: Core<M>,
}

impl<M: CoSimModel> StateBox<M> {
    /// A new FMU state holding `core`, handed to the importer.
    fn into_state(core: Core<M>) -> fmi2FMUstate {
        Box::into_raw(Box::new(StateBox { magic: STATE_BOX_MAGIC, core })) as fmi2FMUstate
    }
}

/// The box behind `state`, or an error naming it NULL or not a state of this FMU.
///
/// # Safety
/// `state` is NULL or a pointer the importer got from this FMU (fmi2GetFMUstate,
/// fmi2DeSerializeFMUstate) and has not freed, not used otherwise for `'a`. The magic guards against
/// the commonest misuse (a state of another FMU type).
unsafe fn state_ref<'a, M: CoSimModel>(inst: &Instance<M>, state: fmi2FMUstate) -> Result<&'a mut StateBox<M>, Fail> {
    let b = state as *mut StateBox<M>;
    // SAFETY: the caller's promise; the magic is read through the raw pointer before a reference to
    // the box is made.
    if b.is_null() || unsafe { (*b).magic } != STATE_BOX_MAGIC {
        return Err(inst.error("FMUstate is NULL or not a state of this FMU."));
    }
    // SAFETY: a box of this FMU (the magic matches), by the caller's promise not otherwise in use.
    Ok(unsafe { &mut *b })
}

/// fmi2GetFMUstate: a new state in `*state`, or the existing one there overwritten.
///
/// # Safety
/// FMI 2.0 contract: `c` is NULL or an instance of this FMU; `state` is NULL or points to an
/// `fmi2FMUstate` that is NULL or a state of this FMU.
pub unsafe fn get_fmu_state<M: CoSimModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: the caller's promise (the FMI contract), for the duration of the call.
    let (inst, slot) = unsafe { (instance::<M>(c), state.as_mut()) };
    entry(inst, "fmi2GetFMUstate", ALL_PHASES, |inst| {
        let Some(slot) = slot else {
            return Err(inst.error("FMUstate pointer is NULL."));
        };
        if slot.is_null() {
            *slot = StateBox::into_state(inst.core.clone());
            return Ok(fmi2Status_fmi2OK);
        }
        let existing = *slot as *mut StateBox<M>;
        // SAFETY: not NULL, so by the caller's promise a state of this FMU; only the magic is read.
        if unsafe { (*existing).magic } != STATE_BOX_MAGIC {
            return Err(inst.error("*FMUstate is not NULL and not a state of this FMU."));
        }
        // SAFETY: a box of this FMU (the magic matches), not otherwise in use during the call.
        unsafe { (*existing).core = inst.core.clone() };
        Ok(fmi2Status_fmi2OK)
    })
}

/// fmi2SetFMUstate: restores everything, including the lifecycle state it was taken in.
///
/// # Safety
/// FMI 2.0 contract: `c` is NULL or an instance of this FMU; `state` is NULL or a state of this FMU.
pub unsafe fn set_fmu_state<M: CoSimModel>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` as the caller promises.
    let inst = unsafe { instance::<M>(c) };
    entry(inst, "fmi2SetFMUstate", ALL_PHASES, |inst| {
        // SAFETY: `state` as the caller promises.
        let b = unsafe { state_ref(inst, state) }?;
        inst.core = b.core.clone();
        Ok(fmi2Status_fmi2OK)
    })
}

/// fmi2FreeFMUstate: frees `*state` and sets it to NULL (nothing to do if it is NULL).
///
/// # Safety
/// FMI 2.0 contract: `c` is NULL or an instance of this FMU; `state` is NULL or points to an
/// `fmi2FMUstate` that is NULL or a state of this FMU.
pub unsafe fn free_fmu_state<M: CoSimModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: the caller's promise (the FMI contract), for the duration of the call.
    let (inst, slot) = unsafe { (instance::<M>(c), state.as_mut()) };
    entry(inst, "fmi2FreeFMUstate", ALL_PHASES, |inst| {
        let Some(slot) = slot.filter(|s| !s.is_null()) else {
            return Ok(fmi2Status_fmi2OK);
        };
        // SAFETY: `*slot` as the caller promises.
        unsafe { state_ref(inst, *slot) }?;
        // SAFETY: made by `Box::into_raw` in `StateBox::into_state` (the magic matches); the importer
        // gives it up with this call, and the slot is cleared.
        drop(unsafe { Box::from_raw(*slot as *mut StateBox<M>) });
        *slot = std::ptr::null_mut();
        Ok(fmi2Status_fmi2OK)
    })
}

/// The serialised form of an FMU state: magic, format version, GUID (length-prefixed), postcard
/// payload, and the CRC-32 (IEEE, little endian) of all the bytes before it.
pub fn serialize_core<M: CoSimModel>(guid: &str, core: &Core<M>) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    out.extend_from_slice(STATE_MAGIC);
    out.extend_from_slice(&STATE_FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(guid.len() as u32).to_le_bytes());
    out.extend_from_slice(guid.as_bytes());
    let payload = postcard::to_stdvec(core).map_err(|e| format!("cannot serialise the FMU state: {e}"))?;
    out.extend_from_slice(&payload);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    Ok(out)
}

/// Reads a buffer written by [`serialize_core`], checking every header field and the checksum
/// before the payload is decoded.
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
    let Some(body_len) = bytes.len().checked_sub(4).filter(|&n| n >= gstart.saturating_add(glen)) else {
        return Err(format!("serialised FMU state is truncated ({} bytes)", bytes.len()));
    };
    let (body, tail) = bytes.split_at(body_len);
    let stored = u32::from_le_bytes(tail.try_into().unwrap());
    let computed = crc32fast::hash(body);
    if stored != computed {
        return Err(format!(
            "serialised FMU state is corrupt: its CRC-32 checksum is {stored:#010x} but the {} bytes before it give {computed:#010x} (the buffer was changed or cut after fmi2SerializeFMUstate wrote it)",
            body.len()
        ));
    }
    let g = &body[gstart..gstart + glen];
    if g != guid.as_bytes() {
        return Err(format!("serialised FMU state belongs to GUID {} but this FMU is {guid}", String::from_utf8_lossy(g)));
    }
    postcard::from_bytes(&body[gstart + glen..]).map_err(|e| format!("serialised FMU state is corrupt: {e}"))
}

/// fmi2SerializedFMUstateSize.
///
/// # Safety
/// FMI 2.0 contract: `c` is NULL or an instance of this FMU; `state` is NULL or a state of this FMU;
/// `size` is NULL or writable.
pub unsafe fn serialized_fmu_state_size<M: CoSimModel>(c: fmi2Component, state: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    // SAFETY: the caller's promise (the FMI contract), for the duration of the call.
    let (inst, size) = unsafe { (instance::<M>(c), size.as_mut()) };
    entry(inst, "fmi2SerializedFMUstateSize", ALL_PHASES, |inst| {
        // SAFETY: `state` as the caller promises.
        let b = unsafe { state_ref(inst, state) }?;
        let Some(size) = size else {
            return Err(inst.error("size pointer is NULL."));
        };
        let bytes = serialize_core(inst.info.guid, &b.core).map_err(|m| inst.error(&m))?;
        *size = bytes.len();
        Ok(fmi2Status_fmi2OK)
    })
}

/// fmi2SerializeFMUstate.
///
/// # Safety
/// FMI 2.0 contract: `c` is NULL or an instance of this FMU; `state` is NULL or a state of this FMU;
/// `buffer` is NULL or holds `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: CoSimModel>(c: fmi2Component, state: fmi2FMUstate, buffer: *mut fmi2Byte, size: usize) -> fmi2Status {
    // SAFETY: the caller's promise (the FMI contract), for the duration of the call.
    let (inst, buffer) = unsafe { (instance::<M>(c), slice_mut(buffer as *mut u8, size)) };
    entry(inst, "fmi2SerializeFMUstate", ALL_PHASES, |inst| {
        // SAFETY: `state` as the caller promises.
        let b = unsafe { state_ref(inst, state) }?;
        let bytes = serialize_core(inst.info.guid, &b.core).map_err(|m| inst.error(&m))?;
        // (a serialised state is never empty, so a NULL buffer of size 0 is refused here too)
        let Some(buffer) = buffer.filter(|buf| buf.len() >= bytes.len()) else {
            return Err(inst.error(&format!(
                "buffer of {size} bytes is too small (or NULL); {} bytes are needed (see fmi2SerializedFMUstateSize).",
                bytes.len()
            )));
        };
        buffer[..bytes.len()].copy_from_slice(&bytes);
        Ok(fmi2Status_fmi2OK)
    })
}

/// fmi2DeSerializeFMUstate: a new state in `*state`, or the existing one there overwritten.
///
/// # Safety
/// FMI 2.0 contract: `c` is NULL or an instance of this FMU; `buffer` holds `size` bytes; `state` is
/// NULL or points to an `fmi2FMUstate` that is NULL or a state of this FMU.
pub unsafe fn deserialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    buffer: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: the caller's promise (the FMI contract), for the duration of the call.
    let (inst, bytes, slot) = unsafe { (instance::<M>(c), slice(buffer as *const u8, size), state.as_mut()) };
    entry(inst, "fmi2DeSerializeFMUstate", ALL_PHASES, |inst| {
        let (Some(bytes), Some(slot)) = (bytes, slot) else {
            return Err(inst.error("NULL buffer or FMUstate pointer."));
        };
        let core = deserialize_core::<M>(inst.info.guid, bytes).map_err(|m| inst.error(&m))?;
        if slot.is_null() {
            *slot = StateBox::into_state(core);
        } else {
            // SAFETY: `*slot` as the caller promises.
            unsafe { state_ref::<M>(inst, *slot) }?.core = core;
        }
        Ok(fmi2Status_fmi2OK)
    })
}
