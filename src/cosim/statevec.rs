//! The real numbers of a serialised FMU state, for the FMUs of this crate (whose state layout the
//! master knows: the same crate wrote it), so that the periodic-state search can extrapolate the
//! whole state of an FMU that has no restartable state (the 1D segment): `--periodic-whole-state`.
//!
//! A state buffer of this crate's FMUs is a header, the postcard encoding of the FMU's `Core` and a
//! checksum ([`crate::fmi2::export::state`]). Postcard writes an f64 as its 8 bytes little-endian;
//! [`Offsets`] is a serde serializer that writes postcard's format itself and notes where each f64
//! goes, and is checked against postcard's own bytes (a mismatch: the layout is not known).

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::fmi2::export::Core;
use crate::fmi2::export::state::{deserialize_core, serialize_core};
use crate::fmi2::model::CoSimModel;

/// The decoded state: the postcard payload of the `Core`, where its f64 numbers are, and how to
/// encode an edited payload again.
pub struct Layout {
    payload: Vec<u8>,
    /// Byte offsets of the f64 numbers in `payload`.
    pub offsets: Vec<usize>,
    guid: String,
    reencode: fn(&str, &[u8]) -> Result<Vec<u8>, String>,
}

impl Layout {
    /// The numbers, in order.
    pub fn values(&self) -> Vec<f64> {
        self.offsets.iter().map(|&o| f64::from_le_bytes(self.payload[o..o + 8].try_into().unwrap_or([0; 8]))).collect()
    }

    /// A state buffer with the numbers replaced by `values`.
    pub fn encode(&self, values: &[f64]) -> Result<Vec<u8>, String> {
        let mut p = self.payload.clone();
        for (&o, v) in self.offsets.iter().zip(values) {
            p[o..o + 8].copy_from_slice(&v.to_le_bytes());
        }
        (self.reencode)(&self.guid, &p)
    }

    /// Runs of adjacent numbers (a vector's elements, neighbouring fields): (first index, count).
    pub fn groups(&self) -> Vec<(usize, usize)> {
        let mut g: Vec<(usize, usize)> = Vec::new();
        for (i, &o) in self.offsets.iter().enumerate() {
            match g.last_mut() {
                Some((s, n)) if self.offsets[*s + *n - 1] + 8 == o => *n += 1,
                _ => g.push((i, 1)),
            }
        }
        g
    }
}

fn reencode<M: CoSimModel + Serialize + DeserializeOwned>(guid: &str, payload: &[u8]) -> Result<Vec<u8>, String> {
    let core: Core<M> = postcard::from_bytes(payload).map_err(|e| format!("edited state does not decode: {e}"))?;
    serialize_core(guid, &core)
}

fn layout_of<M: CoSimModel + Serialize + DeserializeOwned>(guid: &str, bytes: &[u8]) -> Result<Layout, String> {
    let core = deserialize_core::<M>(guid, bytes)?;
    let mut w = Offsets::default();
    core.serialize(&mut w).map_err(|e| e.0)?;
    let theirs = postcard::to_stdvec(&core).map_err(|e| e.to_string())?;
    if w.out != theirs {
        return Err("the state's encoding is not the one the master knows".into());
    }
    Ok(Layout { payload: w.out, offsets: w.f64s, guid: guid.to_string(), reencode: reencode::<M> })
}

/// Can [`decode`] read the states of this FMU (an FMU of this crate, of this build)?
pub fn readable(model_identifier: &str, guid: &str) -> bool {
    use crate::fmus::{artery1d, circulation0d, windkessel};
    matches!(
        (model_identifier, guid),
        ("Artery1D", g) if g == artery1d::GUID
    ) || matches!((model_identifier, guid), ("Circulation0D", g) if g == circulation0d::GUID)
        || matches!((model_identifier, guid), ("Windkessel", g) if g == windkessel::GUID)
}

/// The layout of a state of an FMU of this crate (`None`: another FMU, or another build of it).
pub fn decode(model_identifier: &str, guid: &str, bytes: &[u8]) -> Option<Result<Layout, String>> {
    use crate::fmus::{artery1d, circulation0d, windkessel};
    let ours = |g: &str| g == guid;
    match model_identifier {
        "Artery1D" if ours(artery1d::GUID) => Some(layout_of::<artery1d::Artery1D>(guid, bytes)),
        "Circulation0D" if ours(circulation0d::GUID) => Some(layout_of::<circulation0d::Circulation0D>(guid, bytes)),
        "Windkessel" if ours(windkessel::GUID) => Some(layout_of::<windkessel::Windkessel>(guid, bytes)),
        _ => None,
    }
}

#[derive(Debug)]
pub struct Error(String);

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Error {}

impl serde::ser::Error for Error {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        Error(msg.to_string())
    }
}

/// Postcard's wire format (varints, zigzag for signed, f64 little-endian, lengths before sequences,
/// variant indices as varints), with the offset of every f64 noted.
#[derive(Default)]
struct Offsets {
    out: Vec<u8>,
    f64s: Vec<usize>,
}

impl Offsets {
    fn varint(&mut self, mut v: u64) {
        loop {
            let b = (v & 0x7f) as u8;
            v >>= 7;
            if v == 0 {
                self.out.push(b);
                break;
            }
            self.out.push(b | 0x80);
        }
    }

    fn zigzag(&mut self, v: i64) {
        self.varint(((v << 1) ^ (v >> 63)) as u64);
    }
}

type R = Result<(), Error>;

impl serde::Serializer for &mut Offsets {
    type Ok = ();
    type Error = Error;
    type SerializeSeq = Self;
    type SerializeTuple = Self;
    type SerializeTupleStruct = Self;
    type SerializeTupleVariant = Self;
    type SerializeMap = Self;
    type SerializeStruct = Self;
    type SerializeStructVariant = Self;

    fn serialize_bool(self, v: bool) -> R {
        self.out.push(v as u8);
        Ok(())
    }
    fn serialize_i8(self, v: i8) -> R {
        self.out.push(v as u8);
        Ok(())
    }
    fn serialize_i16(self, v: i16) -> R {
        self.zigzag(v as i64);
        Ok(())
    }
    fn serialize_i32(self, v: i32) -> R {
        self.zigzag(v as i64);
        Ok(())
    }
    fn serialize_i64(self, v: i64) -> R {
        self.zigzag(v);
        Ok(())
    }
    fn serialize_u8(self, v: u8) -> R {
        self.out.push(v);
        Ok(())
    }
    fn serialize_u16(self, v: u16) -> R {
        self.varint(v as u64);
        Ok(())
    }
    fn serialize_u32(self, v: u32) -> R {
        self.varint(v as u64);
        Ok(())
    }
    fn serialize_u64(self, v: u64) -> R {
        self.varint(v);
        Ok(())
    }
    fn serialize_f32(self, v: f32) -> R {
        self.out.extend_from_slice(&v.to_le_bytes());
        Ok(())
    }
    fn serialize_f64(self, v: f64) -> R {
        self.f64s.push(self.out.len());
        self.out.extend_from_slice(&v.to_le_bytes());
        Ok(())
    }
    fn serialize_char(self, v: char) -> R {
        let mut b = [0; 4];
        self.serialize_str(v.encode_utf8(&mut b))
    }
    fn serialize_str(self, v: &str) -> R {
        self.varint(v.len() as u64);
        self.out.extend_from_slice(v.as_bytes());
        Ok(())
    }
    fn serialize_bytes(self, v: &[u8]) -> R {
        self.varint(v.len() as u64);
        self.out.extend_from_slice(v);
        Ok(())
    }
    fn serialize_none(self) -> R {
        self.out.push(0);
        Ok(())
    }
    fn serialize_some<T: ?Sized + Serialize>(self, v: &T) -> R {
        self.out.push(1);
        v.serialize(self)
    }
    fn serialize_unit(self) -> R {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> R {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, i: u32, _: &'static str) -> R {
        self.varint(i as u64);
        Ok(())
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(self, _: &'static str, v: &T) -> R {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(self, _: &'static str, i: u32, _: &'static str, v: &T) -> R {
        self.varint(i as u64);
        v.serialize(self)
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<Self, Error> {
        let n = len.ok_or_else(|| Error("a sequence of unknown length".into()))?;
        self.varint(n as u64);
        Ok(self)
    }
    fn serialize_tuple(self, _: usize) -> Result<Self, Error> {
        Ok(self)
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Self, Error> {
        Ok(self)
    }
    fn serialize_tuple_variant(self, _: &'static str, i: u32, _: &'static str, _: usize) -> Result<Self, Error> {
        self.varint(i as u64);
        Ok(self)
    }
    fn serialize_map(self, len: Option<usize>) -> Result<Self, Error> {
        let n = len.ok_or_else(|| Error("a map of unknown length".into()))?;
        self.varint(n as u64);
        Ok(self)
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, Error> {
        Ok(self)
    }
    fn serialize_struct_variant(self, _: &'static str, i: u32, _: &'static str, _: usize) -> Result<Self, Error> {
        self.varint(i as u64);
        Ok(self)
    }
}

macro_rules! compound {
    ($trait:ident, $method:ident) => {
        impl serde::ser::$trait for &mut Offsets {
            type Ok = ();
            type Error = Error;
            fn $method<T: ?Sized + Serialize>(&mut self, v: &T) -> R {
                v.serialize(&mut **self)
            }
            fn end(self) -> R {
                Ok(())
            }
        }
    };
}
compound!(SerializeSeq, serialize_element);
compound!(SerializeTuple, serialize_element);
compound!(SerializeTupleStruct, serialize_field);
compound!(SerializeTupleVariant, serialize_field);

impl serde::ser::SerializeMap for &mut Offsets {
    type Ok = ();
    type Error = Error;
    fn serialize_key<T: ?Sized + Serialize>(&mut self, k: &T) -> R {
        k.serialize(&mut **self)
    }
    fn serialize_value<T: ?Sized + Serialize>(&mut self, v: &T) -> R {
        v.serialize(&mut **self)
    }
    fn end(self) -> R {
        Ok(())
    }
}

impl serde::ser::SerializeStruct for &mut Offsets {
    type Ok = ();
    type Error = Error;
    fn serialize_field<T: ?Sized + Serialize>(&mut self, _: &'static str, v: &T) -> R {
        v.serialize(&mut **self)
    }
    fn end(self) -> R {
        Ok(())
    }
}

impl serde::ser::SerializeStructVariant for &mut Offsets {
    type Ok = ();
    type Error = Error;
    fn serialize_field<T: ?Sized + Serialize>(&mut self, _: &'static str, v: &T) -> R {
        v.serialize(&mut **self)
    }
    fn end(self) -> R {
        Ok(())
    }
}
