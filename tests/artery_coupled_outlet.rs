//! Regression test for the coupled-system blow-up (docs/artery-numerics.md section 11): the segment
//! between a prescribed inlet pressure (the Windkessel FMU's pulse) and the Circulation0D FMU's outlet
//! branch, an inertance L2 in series with the peripheral resistance R3 into the veins,
//! L2 Q_d' = p_d - R3 Q_d - x5, written here in Rust (no FMI). The load impedance R3 + i w L2 is ~15
//! times the segment's characteristic impedance, so the outlet reflects almost everything; with the
//! static-pressure inlet p_0 = p_u the mean inflow fed acoustic energy into the ~17 Hz quarter-wave
//! mode at the rate 2 u0/L and the run failed in the 4th-5th beat. With the total-pressure inlet it is
//! periodic.
use artery_cosim::artery::{Artery, ArteryParams};
use std::f64::consts::PI;

use artery_cosim::units::MMHG;
const ML: f64 = 1e-6;
const TC: f64 = 0.8;

fn p_inlet(t: f64) -> f64 {
    let tp = t.rem_euclid(TC);
    let s = if tp < 0.3 { (PI * tp / 0.3).sin() } else { 0.0 };
    (80.0 + 40.0 * s * s) * MMHG
}

/// Per beat: the samples of (Q_u in ml/s, p_d in mmHg) at every step.
fn run(n: usize, beats: usize) -> Result<Vec<Vec<(f64, f64)>>, String> {
    // Circulation0D defaults (docs/circulation-parameters.md)
    let l2 = 5.0e-3 * MMHG / ML; // Pa s^2/m^3
    let r3 = 0.98 * MMHG / ML; // Pa s/m^3
    let x5 = 3.85 * MMHG;
    let h = 1e-4;
    let mut a = Artery::new(ArteryParams { n_cells: n, ..Default::default() }).unwrap();
    // start at the steady state of the outlet law: Q_d = (p_d - x5)/R3
    let mut q = (p_inlet(0.0) - x5) / r3;
    for _ in 0..5 {
        a.equilibrate(p_inlet(0.0), q).unwrap();
        q = (a.p_d() - x5) / r3;
    }
    a.equilibrate(p_inlet(0.0), q).unwrap();
    let steps_per_beat = (TC / h).round() as usize;
    let mut out = Vec::new();
    for b in 0..beats {
        let mut beat = Vec::with_capacity(steps_per_beat);
        for k in 0..steps_per_beat {
            let t = (b * steps_per_beat + k + 1) as f64 * h;
            a.advance(h, p_inlet(t), q).map_err(|e| format!("beat {b}: {e}"))?;
            // the L2 branch, explicit Euler with the new p_d (Gauss-Seidel order)
            q += h / l2 * (a.p_d() - r3 * q - x5);
            beat.push((a.q_u() / ML, a.p_d() / MMHG));
        }
        out.push(beat);
    }
    Ok(out)
}

#[test]
fn reflecting_inertance_outlet_is_periodic() {
    for n in [100, 200] {
        let beats = run(n, 5).unwrap_or_else(|e| panic!("n = {n}: {e}"));
        let stats: Vec<[f64; 4]> = beats
            .iter()
            .map(|b| {
                let (mut qmax, mut qmin, mut pmax, mut pmin) = (f64::MIN, f64::MAX, f64::MIN, f64::MAX);
                for &(q, p) in b {
                    (qmax, qmin, pmax, pmin) = (qmax.max(q), qmin.min(q), pmax.max(p), pmin.min(p));
                }
                [qmax, qmin, pmax, pmin]
            })
            .collect();
        let diff = |k: usize| {
            let (mut dq, mut dp) = (0.0f64, 0.0f64);
            for (x, y) in beats[k].iter().zip(&beats[k - 1]) {
                dq = dq.max((x.0 - y.0).abs());
                dp = dp.max((x.1 - y.1).abs());
            }
            (dq, dp)
        };
        for (k, s) in stats.iter().enumerate() {
            let d = if k > 0 { diff(k) } else { (f64::NAN, f64::NAN) };
            eprintln!(
                "n = {n} beat {k}: Q_u {:.2}/{:.2} ml/s, p_d {:.3}/{:.3} mmHg; change vs previous beat: Q_u {:.3} ml/s, p_d {:.4} mmHg",
                s[0], s[1], s[2], s[3], d.0, d.1
            );
        }
        // bounded, physiological: no growing ringing (Q_u dips to ~2 ml/s at the end of systole)
        for s in &stats {
            assert!(s[0] < 250.0 && s[1] > -20.0, "n = {n}: Q_u out of range {:?}", s);
            assert!(s[2] < 125.0 && s[3] > 70.0, "n = {n}: p_d out of range {:?}", s);
        }
        let (dq, dp) = diff(4);
        assert!(dq < 2.0 && dp < 0.2, "n = {n}: not periodic: beat 4 differs from beat 3 by {dq} ml/s in Q_u, {dp} mmHg in p_d");
        let (dq3, _) = diff(3);
        assert!(dq <= dq3 * 1.05, "n = {n}: beat-to-beat change grows: {dq3} -> {dq} ml/s");
    }
}
