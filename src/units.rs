//! The unit conversions of the project, defined once: every Rust module, test, example and benchmark
//! uses these (the Python side reads the same numbers from `scripts/units.py`, checked against this
//! file by `tests/python/test_units.py`). SI inside; these turn the clinical units into SI.

/// 1 mmHg in Pa (conventional millimetre of mercury, 13.5951 g/cm^3 x 9.80665 m/s^2 x 1 mm).
pub const MMHG: f64 = 133.322387415;
/// 1 ml in m^3.
pub const ML: f64 = 1e-6;
/// 1 dyn/cm in N/m.
pub const DYN_PER_CM: f64 = 1e-3;
/// 1 mmHg.s/ml (a resistance) in Pa.s/m^3.
pub const MMHG_S_PER_ML: f64 = MMHG / ML;
/// 1 ml/mmHg (a compliance) in m^3/Pa.
pub const ML_PER_MMHG: f64 = ML / MMHG;
/// 1 mmHg.s^2/ml (an inertance) in Pa.s^2/m^3.
pub const MMHG_S2_PER_ML: f64 = MMHG / ML;
/// 1 mmHg/ml (an elastance) in Pa/m^3.
pub const MMHG_PER_ML: f64 = MMHG / ML;
