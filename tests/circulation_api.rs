//! The circulation model through its public API only, as the FMI layer and the master use it.

use artery_cosim::circulation::{Circulation, CirculationError, CirculationParams, ML, MMHG, beat_metrics, measure_beat};

#[test]
fn standalone_beat_through_the_public_api() {
    let mut c = Circulation::new(CirculationParams::default()).unwrap();
    // fmpy-like communication steps, not a divisor of the period
    let mut samples = vec![artery_cosim::circulation::BeatSample::of(&c)];
    while c.time() < 0.8 - 1e-12 {
        let h = (0.8 - c.time()).min(0.0128);
        c.advance(h, None).unwrap();
        samples.push(artery_cosim::circulation::BeatSample::of(&c));
    }
    let m = beat_metrics(&samples);
    assert!(m.co > 5.0 && m.co < 6.0, "CO {}", m.co);
    assert!(m.p_ao_mean > 90.0 && m.p_ao_mean < 100.0);
    let (m2, _) = measure_beat(&mut c, 800).unwrap();
    assert!((m2.edv - m.edv).abs() < 1.0, "EDV {} vs {}", m2.edv, m.edv);
    // outputs in SI
    assert!(c.p_u() > 60.0 * MMHG && c.p_u() < 130.0 * MMHG);
    assert!(c.v_lv() > 40.0 * ML && c.v_lv() < 140.0 * ML);
    assert!(c.q_ao() >= 0.0 && c.q_mv() >= 0.0);
    assert!(c.p_lv().is_finite() && c.p_rv().is_finite() && c.v_rv() > 0.0);
    assert!(c.p_sv() > 0.0 && c.p_pa() > 0.0 && c.p_pv() > 0.0 && c.p_ao() > 0.0);
    assert!(c.q_d().is_finite() && c.v_total() > 0.0);
}

#[test]
fn coupled_step_and_errors_through_the_public_api() {
    let mut c = Circulation::new(CirculationParams::default()).unwrap();
    let (q_u, p_d) = (c.q_d(), c.p_u());
    c.advance(1.0e-4, Some((q_u, p_d))).unwrap();
    assert_eq!(c.time(), 1.0e-4);
    let err = c.advance(1.0e-4, Some((f64::NAN, p_d))).unwrap_err();
    assert!(matches!(&err, CirculationError::Input { name, .. } if name == "Q_u"));
    assert!(err.to_string().contains("Q_u"));
    let mut p = CirculationParams::default();
    p.set("t_s", 0.9).unwrap();
    let err = Circulation::new(p).unwrap_err();
    assert!(err.to_string().contains("t_s"), "{err}");
}
