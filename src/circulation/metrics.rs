//! Beat metrics: the haemodynamic figures of one cardiac period, in display units (mmHg, ml, l/min).
//!
//! Definitions (so that other tools, e.g. the Python scripts, compute the same numbers from sampled
//! outputs of one period [t0, t0 + t_c], equally spaced, both ends included):
//! - systolic/diastolic pressure: max/min of the samples; mean: trapezoidal time average over the
//!   period;
//! - EDV/ESV: max/min of the ventricular volume samples (attained on the isovolumic plateaus, so
//!   sampling does not bias them); SV = EDV - ESV; EF = SV/EDV; CO = SV * 60 / t_c (l/min with SV in
//!   litres);
//! - aortic pressure is x1 (`p_ao`, aortic root) and also reported for x3 (`p_u`, thoracic aorta at
//!   the segment inlet); pulmonary arterial pressure is x7; venous pressure is x5; pulmonary venous
//!   pressure x11.

use serde::{Deserialize, Serialize};

use super::{Circulation, CirculationError, ML, MMHG};

/// One sample of the outputs used by [`beat_metrics`], SI units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeatSample {
    pub t: f64,
    pub p_ao: f64,
    pub p_u: f64,
    pub p_lv: f64,
    pub v_lv: f64,
    pub p_rv: f64,
    pub v_rv: f64,
    pub p_pa: f64,
    pub p_sv: f64,
    pub p_pv: f64,
    pub q_ao: f64,
}

impl BeatSample {
    /// The sample of a circulation's current outputs.
    pub fn of(c: &Circulation) -> Self {
        Self {
            t: c.time(),
            p_ao: c.p_ao(),
            p_u: c.p_u(),
            p_lv: c.p_lv(),
            v_lv: c.v_lv(),
            p_rv: c.p_rv(),
            v_rv: c.v_rv(),
            p_pa: c.p_pa(),
            p_sv: c.p_sv(),
            p_pv: c.p_pv(),
            q_ao: c.q_ao(),
        }
    }
}

/// Haemodynamic figures of one beat, display units (pressures mmHg, volumes ml, CO l/min, EF as a
/// fraction).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeatMetrics {
    /// Aortic root pressure x1: systolic, diastolic, mean.
    pub p_ao_sys: f64,
    pub p_ao_dia: f64,
    pub p_ao_mean: f64,
    /// Thoracic aortic pressure x3 = p_u: systolic, diastolic, mean.
    pub p_u_sys: f64,
    pub p_u_dia: f64,
    pub p_u_mean: f64,
    /// Peak left-ventricular pressure.
    pub p_lv_max: f64,
    /// Left ventricle: end-diastolic, end-systolic and stroke volume; ejection fraction.
    pub edv: f64,
    pub esv: f64,
    pub sv: f64,
    pub ef: f64,
    /// Cardiac output (l/min) = SV * 60 / t_c.
    pub co: f64,
    /// Right ventricle: end-diastolic, end-systolic volume, ejection fraction; peak pressure.
    pub rv_edv: f64,
    pub rv_esv: f64,
    pub rv_ef: f64,
    pub p_rv_max: f64,
    /// Pulmonary arterial pressure x7: systolic, diastolic, mean.
    pub p_pa_sys: f64,
    pub p_pa_dia: f64,
    pub p_pa_mean: f64,
    /// Mean systemic venous pressure x5, with its min and max over the beat.
    pub p_sv_mean: f64,
    pub p_sv_min: f64,
    pub p_sv_max: f64,
    /// Mean pulmonary venous pressure x11.
    pub p_pv_mean: f64,
    /// Peak aortic valve flow (ml/s).
    pub q_ao_max: f64,
    /// Time the aortic valve is open in the beat (s), resolved to the sample spacing: the summed
    /// spacing of sample intervals whose both ends have q_ao > 0.
    pub ejection_time: f64,
}

fn stats(samples: &[BeatSample], f: impl Fn(&BeatSample) -> f64) -> (f64, f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut integral = 0.0;
    for (k, s) in samples.iter().enumerate() {
        let v = f(s);
        lo = lo.min(v);
        hi = hi.max(v);
        if k > 0 {
            let prev = &samples[k - 1];
            integral += 0.5 * (v + f(prev)) * (s.t - prev.t);
        }
    }
    let span = samples[samples.len() - 1].t - samples[0].t;
    (hi, lo, integral / span)
}

/// Metrics of one period from samples spanning it (first and last sample one period apart). The
/// cardiac output uses the span of the samples as the period.
///
/// # Panics
/// If fewer than two samples are given or they span no time.
pub fn beat_metrics(samples: &[BeatSample]) -> BeatMetrics {
    assert!(samples.len() >= 2, "beat_metrics needs at least two samples");
    let period = samples[samples.len() - 1].t - samples[0].t;
    assert!(period > 0.0, "beat_metrics: samples span no time");
    let mm = |(a, b, c): (f64, f64, f64)| (a / MMHG, b / MMHG, c / MMHG);
    let (p_ao_sys, p_ao_dia, p_ao_mean) = mm(stats(samples, |s| s.p_ao));
    let (p_u_sys, p_u_dia, p_u_mean) = mm(stats(samples, |s| s.p_u));
    let (p_pa_sys, p_pa_dia, p_pa_mean) = mm(stats(samples, |s| s.p_pa));
    let (p_sv_max, p_sv_min, p_sv_mean) = mm(stats(samples, |s| s.p_sv));
    let (_, _, p_pv_mean) = mm(stats(samples, |s| s.p_pv));
    let (p_lv_max, _, _) = mm(stats(samples, |s| s.p_lv));
    let (p_rv_max, _, _) = mm(stats(samples, |s| s.p_rv));
    let (edv, esv, _) = stats(samples, |s| s.v_lv / ML);
    let (rv_edv, rv_esv, _) = stats(samples, |s| s.v_rv / ML);
    let (q_ao_max, _, _) = stats(samples, |s| s.q_ao / ML);
    let sv = edv - esv;
    let ejection_time = samples.windows(2).filter(|w| w[0].q_ao > 0.0 && w[1].q_ao > 0.0).map(|w| w[1].t - w[0].t).sum();
    BeatMetrics {
        p_ao_sys,
        p_ao_dia,
        p_ao_mean,
        p_u_sys,
        p_u_dia,
        p_u_mean,
        p_lv_max,
        edv,
        esv,
        sv,
        ef: sv / edv,
        co: sv * 1.0e-3 * 60.0 / period,
        rv_edv,
        rv_esv,
        rv_ef: (rv_edv - rv_esv) / rv_edv,
        p_rv_max,
        p_pa_sys,
        p_pa_dia,
        p_pa_mean,
        p_sv_mean,
        p_sv_min,
        p_sv_max,
        p_pv_mean,
        q_ao_max,
        ejection_time,
    }
}

/// Runs the (standalone) circulation over one period t_c from its current time in `n_samples`
/// equal communication steps and returns the beat's metrics (and leaves the circulation one period
/// later).
pub fn measure_beat(c: &mut Circulation, n_samples: usize) -> Result<(BeatMetrics, Vec<BeatSample>), CirculationError> {
    let n = n_samples.max(2);
    let h = c.params().t_c / n as f64;
    let mut samples = Vec::with_capacity(n + 1);
    samples.push(BeatSample::of(c));
    for _ in 0..n {
        c.advance(h, None)?;
        samples.push(BeatSample::of(c));
    }
    Ok((beat_metrics(&samples), samples))
}
