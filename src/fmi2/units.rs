//! SI units on the FMI interface, with the display units a haemodynamics user reads.
//!
//! FMI 2.0: `DisplayUnit_value = factor * Unit_value + offset` (fmi2Unit.xsd).

/// One `<Unit>`: SI base-unit exponents and its display units.
pub struct UnitDef {
    pub name: &'static str,
    /// Exponents of kg, m, s (the only base units these models need).
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub display: &'static [(&'static str, f64)],
    /// The `nominal` written for inputs and outputs in this unit: the size of such a signal in the
    /// circulation (importers scale by it; the `cosim` master measures coupling errors against it
    /// before a signal's own range is known). None: no nominal attribute.
    pub nominal: Option<f64>,
}

pub use crate::units::{DYN_PER_CM, ML, MMHG};

pub const UNITS: &[UnitDef] = &[
    UnitDef { name: "s", kg: 0, m: 0, s: 1, display: &[("ms", 1e3)], nominal: None },
    UnitDef { name: "m", kg: 0, m: 1, s: 0, display: &[("cm", 1e2), ("mm", 1e3)], nominal: Some(1e-2) },
    UnitDef { name: "m/s", kg: 0, m: 1, s: -1, display: &[("cm/s", 1e2)], nominal: Some(0.1) },
    UnitDef { name: "Pa", kg: 1, m: -1, s: -2, display: &[("mmHg", 1.0 / MMHG), ("kPa", 1e-3)], nominal: Some(1e4) },
    UnitDef { name: "m3", kg: 0, m: 3, s: 0, display: &[("ml", 1.0 / ML), ("l", 1e3)], nominal: Some(1e-4) },
    UnitDef { name: "m3/s", kg: 0, m: 3, s: -1, display: &[("ml/s", 1.0 / ML), ("l/min", 6e4)], nominal: Some(1e-4) },
    UnitDef { name: "Pa.s/m3", kg: 1, m: -4, s: -1, display: &[("mmHg.s/ml", ML / MMHG)], nominal: None },
    UnitDef { name: "m3/Pa", kg: -1, m: 4, s: 2, display: &[("ml/mmHg", MMHG / ML)], nominal: None },
    UnitDef { name: "Pa.s2/m3", kg: 1, m: -4, s: 0, display: &[("mmHg.s2/ml", ML / MMHG)], nominal: None },
    UnitDef { name: "Pa/m3", kg: 1, m: -4, s: -2, display: &[("mmHg/ml", ML / MMHG)], nominal: None },
    UnitDef { name: "N/m", kg: 1, m: 0, s: -2, display: &[("dyn/cm", 1.0 / DYN_PER_CM)], nominal: None },
    UnitDef { name: "kg/m3", kg: 1, m: -3, s: 0, display: &[("g/cm3", 1e-3)], nominal: None },
    UnitDef { name: "Pa.s", kg: 1, m: -1, s: -1, display: &[("cP", 1e3), ("P", 10.0)], nominal: None },
    UnitDef { name: "1", kg: 0, m: 0, s: 0, display: &[], nominal: None },
];

pub fn unit(name: &str) -> Option<&'static UnitDef> {
    UNITS.iter().find(|u| u.name == name)
}
