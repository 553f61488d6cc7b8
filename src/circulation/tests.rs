//! Unit tests of the circulation model. Each asserts a number that could be wrong; the measured
//! figures are printed (run with `--nocapture` to see them).

use super::*;

fn default_circ() -> Circulation {
    Circulation::new(CirculationParams::default()).unwrap()
}

/// Scaled max-norm distance between two states: pressures in units of 100 mmHg, flows of
/// 100 ml/s, volumes of 100 ml.
fn state_distance(a: &[f64; 12], b: &[f64; 12]) -> f64 {
    let scale = |i: usize| {
        if [1, 3, 5, 7, 9, 11].contains(&i) { 100.0 * ML } else { 100.0 * MMHG }
    };
    (0..12).map(|i| (a[i] - b[i]).abs() / scale(i)).fold(0.0, f64::max)
}

#[test]
fn volume_conserved_to_round_off_over_10_beats() {
    for h in [1.0e-4_f64, 0.0128, 0.8] {
        let mut c = default_circ();
        let v0 = c.v_total();
        let n = (10.0 * 0.8 / h).round() as usize;
        let mut worst = 0.0_f64;
        for _ in 0..n {
            c.advance(h, None).unwrap();
            worst = worst.max(((c.v_total() - v0) / v0).abs());
        }
        println!("communication step {h} s: max |V_total - V0|/V0 over 10 beats = {worst:.2e}");
        assert!(worst < 1.0e-13, "volume drift {worst:e} with h = {h}");
        assert_eq!(c.exchanged_volume(), 0.0);
    }
}

#[test]
fn closed_valves_carry_no_flow_and_ventricles_never_backflow() {
    let mut c = default_circ();
    let mut prev = (c.valves_open(), c.v_lv(), c.v_rv());
    let (mut n_closed, mut n_isovolumic) = (0usize, 0usize);
    for _ in 0..2 * 8000 {
        c.advance(1.0e-4, None).unwrap();
        let open = c.valves_open();
        let q = c.valve_flows();
        for i in 0..4 {
            assert!(q[i] >= 0.0, "negative {} flow {} at t = {}", VALVE_NAMES[i], q[i], c.time());
            if !open[i] {
                assert_eq!(q[i], 0.0, "flow through the closed {} valve", VALVE_NAMES[i]);
                n_closed += 1;
            }
        }
        let (po, vl, vr) = prev;
        // Left ventricle: aortic closed at both ends => no outflow, volume cannot fall; mitral
        // closed at both ends => no inflow, volume cannot rise; both => bitwise constant.
        if !po[0] && !open[0] {
            assert!(c.v_lv() >= vl, "LV volume fell with the aortic valve closed, t = {}", c.time());
        }
        if !po[3] && !open[3] {
            assert!(c.v_lv() <= vl, "LV volume rose with the mitral valve closed, t = {}", c.time());
        }
        if !po[0] && !open[0] && !po[3] && !open[3] {
            assert_eq!(c.v_lv(), vl, "LV volume changed while isovolumic, t = {}", c.time());
            n_isovolumic += 1;
        }
        // Right ventricle: pulmonary (index 2) is its outflow, tricuspid (1) its inflow.
        if !po[2] && !open[2] {
            assert!(c.v_rv() >= vr, "RV volume fell with the pulmonary valve closed");
        }
        if !po[1] && !open[1] {
            assert!(c.v_rv() <= vr, "RV volume rose with the tricuspid valve closed");
        }
        if !po[1] && !open[1] && !po[2] && !open[2] {
            assert_eq!(c.v_rv(), vr, "RV volume changed while isovolumic");
            n_isovolumic += 1;
        }
        prev = (open, c.v_lv(), c.v_rv());
    }
    println!("checked {n_closed} closed-valve samples and {n_isovolumic} isovolumic intervals");
    assert!(n_closed > 10_000 && n_isovolumic > 1000);
}

#[test]
fn valves_switch_cleanly_eight_times_a_beat() {
    let mut c = default_circ();
    for _ in 0..10 {
        c.advance(0.8, None).unwrap();
    }
    println!("located valve switchings over 10 beats: {}", c.switch_count());
    assert_eq!(c.switch_count(), 80, "each of the 4 valves should open and close once a beat");
}

#[test]
fn ventricular_pressure_consistent_with_valve_flows() {
    let p = CirculationParams::default();
    let mut c = default_circ();
    let (mut n_ej, mut n_fill) = (0, 0);
    for _ in 0..8000 {
        c.advance(1.0e-4, None).unwrap();
        let q = c.valve_flows();
        if q[0] > 0.0 {
            let q_from_p = (c.p_lv() - c.p_ao()) / p.r1;
            assert!((q_from_p - q[0]).abs() <= 1e-9 * q[0].max(1e-6), "{q_from_p} vs {}", q[0]);
            n_ej += 1;
        }
        if q[3] > 0.0 {
            let q_from_p = (c.p_pv() - c.p_lv()) / p.r8;
            assert!((q_from_p - q[3]).abs() <= 1e-9 * q[3].max(1e-6));
            n_fill += 1;
        }
    }
    assert!(n_ej > 1000 && n_fill > 1000);
}

fn cold_start() -> Circulation {
    let p = CirculationParams::default();
    let mut c = Circulation::new(p.clone()).unwrap();
    let v = c.v_total();
    let mut x = [0.0; 12];
    x[5] = p.v0_r;
    x[11] = p.v0_l;
    x[4] = (v - p.v0_r - p.v0_l) / p.c3;
    c.set_state(x).unwrap();
    c
}

/// Beats until the beat-to-beat state change falls below `tol`.
fn beats_to_periodic(c: &mut Circulation, tol: f64, max: usize) -> Option<usize> {
    for beat in 1..=max {
        let before = *c.state();
        c.advance(c.params().t_c, None).unwrap();
        if state_distance(&before, c.state()) < tol {
            return Some(beat);
        }
    }
    None
}

#[test]
fn periodic_steady_state_reached() {
    // The default x0 is the periodic state: one beat later it is back to within 1e-9.
    let mut c = default_circ();
    let n_default = beats_to_periodic(&mut c, 1e-9, 5);
    // From a cold start (the same volume, all in the systemic veins, ventricles at V0).
    let mut cold = cold_start();
    let v = cold.v_total();
    let n_cold = beats_to_periodic(&mut cold, 1e-9, 100);
    println!("beats to a beat-to-beat change < 1e-9: default x0 {n_default:?}, cold start {n_cold:?}");
    assert_eq!(n_default, Some(1));
    assert!(n_cold.is_some_and(|n| n <= 35), "cold start took {n_cold:?} beats");
    // Both reach the same periodic orbit (same volume, hence same state at t' = 0).
    let mut c = default_circ();
    c.set_time(cold.time());
    assert!(state_distance(c.state(), cold.state()) < 1e-7);
    assert!(((cold.v_total() - v) / v).abs() < 1e-13);
}

#[test]
fn physiological_ranges_in_steady_state() {
    let mut c = default_circ();
    for _ in 0..2 {
        c.advance(0.8, None).unwrap();
    }
    let (m, _) = measure_beat(&mut c, 8000).unwrap();
    println!("{m:#?}");
    let within = |name: &str, v: f64, lo: f64, hi: f64| {
        assert!(v >= lo && v <= hi, "{name} = {v} outside [{lo}, {hi}]");
    };
    within("aortic root systolic", m.p_ao_sys, 115.0, 125.0);
    within("aortic root diastolic", m.p_ao_dia, 75.0, 85.0);
    within("aortic root mean", m.p_ao_mean, 90.0, 100.0);
    within("thoracic aortic (p_u) systolic", m.p_u_sys, 112.0, 125.0);
    within("thoracic aortic (p_u) diastolic", m.p_u_dia, 75.0, 85.0);
    within("thoracic aortic (p_u) mean", m.p_u_mean, 90.0, 100.0);
    within("cardiac output", m.co, 5.0, 6.0);
    within("LV EDV", m.edv, 110.0, 140.0);
    within("LV EF", m.ef, 0.55, 0.65);
    within("PA systolic", m.p_pa_sys, 22.0, 28.0);
    within("PA diastolic", m.p_pa_dia, 8.0, 12.0);
    within("systemic venous mean", m.p_sv_mean, 2.0, 8.0);
    within("systemic venous min", m.p_sv_min, 2.0, 8.0);
    within("systemic venous max", m.p_sv_max, 2.0, 8.0);
    // Periodic: what the left ventricle ejects the right ventricle ejects too.
    let rv_sv = m.rv_edv - m.rv_esv;
    assert!((rv_sv - m.sv).abs() < 1e-6 * m.sv, "LV SV {} vs RV SV {rv_sv}", m.sv);
}

/// One beat from the default x0 with a given dt_max; returns the final state.
fn one_beat(dt_max: f64) -> [f64; 12] {
    let p = CirculationParams { dt_max, ..CirculationParams::default() };
    let mut c = Circulation::new(p).unwrap();
    c.advance(0.8, None).unwrap();
    *c.state()
}

#[test]
fn convergence_order_in_dt_is_four() {
    let reference = one_beat(1.0e-5);
    let dts = [1.6e-3, 8.0e-4, 4.0e-4, 2.0e-4];
    let errors: Vec<f64> = dts.iter().map(|&dt| state_distance(&one_beat(dt), &reference)).collect();
    let mut orders = Vec::new();
    for k in 1..dts.len() {
        let order = (errors[k - 1] / errors[k]).log2();
        orders.push(order);
        println!(
            "dt_max {:.1e} -> {:.1e}: error {:.3e} -> {:.3e}, observed order {order:.3}",
            dts[k - 1],
            dts[k],
            errors[k - 1],
            errors[k]
        );
    }
    for o in &orders {
        assert!(*o > 3.6 && *o < 4.6, "observed orders {orders:?}");
    }
    // At the default dt_max = 1e-4 the error after one beat is far below any physiological
    // resolution.
    let e_default = state_distance(&one_beat(1.0e-4), &reference);
    println!("dt_max 1e-4: scaled error after one beat {e_default:.2e}");
    assert!(e_default < 1e-9);
}

#[test]
fn coupled_mode_volume_balance() {
    // A zero-length "segment" closed explicitly through the coupling inputs, one communication
    // step late: q_u = x4 and p_d = x3 from the previous step, as a master would hand them over.
    let h = 1.0e-4;
    let mut c = default_circ();
    let v0 = c.v_total();
    let mut trapezoid = 0.0;
    let mut worst = 0.0_f64;
    for _ in 0..10 * 8000 {
        let (q_u, p_d) = (c.q_d() * 1.01, c.p_u());
        let x4_before = c.q_d();
        c.advance(h, Some((q_u, p_d))).unwrap();
        trapezoid += h * (q_u - 0.5 * (x4_before + c.q_d()));
        worst = worst.max(((c.v_total() + c.exchanged_volume() - v0) / v0).abs());
    }
    let dv = c.v_total() - v0;
    println!(
        "coupled, 10 beats: V_total change {:.4} ml, exchanged {:.4} ml, trapezoid of (q_u - x4) \
         {:.4} ml; max |V_total + exchanged - V0|/V0 = {worst:.2e}",
        dv / ML,
        c.exchanged_volume() / ML,
        trapezoid / ML
    );
    // The 0D volume changes by minus the volume handed to the segment, to round-off ...
    assert!(worst < 1e-13);
    // ... which is the integral of (q_u - x4) dt (independent trapezoidal sum).
    assert!((c.exchanged_volume() - trapezoid).abs() < 1e-4 * trapezoid.abs());
    // The 1 % excess inflow drains 1 % of the output of 8 s at about 5.5 l/min: about 7 ml.
    assert!(-dv > 5.0 * ML && -dv < 10.0 * ML, "dv = {} ml", dv / ML);
}

#[test]
fn coupled_mode_with_exact_partner_matches_standalone() {
    // With q_u = x4 and p_d = x3 held over a small step, coupled mode approaches standalone.
    let h = 1.0e-4;
    let mut coupled = default_circ();
    let mut alone = default_circ();
    for _ in 0..8000 {
        let inputs = (coupled.q_d(), coupled.p_u());
        coupled.advance(h, Some(inputs)).unwrap();
        alone.advance(h, None).unwrap();
    }
    let d = state_distance(coupled.state(), alone.state());
    println!("one beat, explicit coupling lag {h} s vs standalone: scaled state distance {d:.2e}");
    assert!(d < 1e-2, "{d}");
    assert!(d > 0.0);
}

#[test]
fn advance_lands_exactly_and_does_not_depend_on_communication_step() {
    let mut fine = default_circ();
    let mut coarse = default_circ();
    for _ in 0..8000 {
        fine.advance(1.0e-4, None).unwrap();
    }
    let mut t = 0.0;
    for _ in 0..62 {
        coarse.advance(0.0128, None).unwrap();
        t += 0.0128;
        assert_eq!(coarse.time(), t, "advance must land exactly on time + h");
    }
    coarse.advance(0.8 - coarse.time(), None).unwrap();
    let d = state_distance(fine.state(), coarse.state());
    println!("one beat in 8000 steps of 1e-4 vs 62 of 0.0128 + rest: scaled distance {d:.2e}");
    assert!(d < 1e-10, "{d}");
}

#[test]
fn bad_parameters_refused_with_their_name() {
    let d = CirculationParams::default;
    let cases: Vec<(CirculationParams, &str)> = vec![
        (CirculationParams { r1: 0.0, ..d() }, "R1"),
        (CirculationParams { r3: -1.0, ..d() }, "R3"),
        (CirculationParams { r_l: -1.0, ..d() }, "R_l"),
        (CirculationParams { r_r: f64::NAN, ..d() }, "R_r"),
        (CirculationParams { c3: 0.0, ..d() }, "C3"),
        (CirculationParams { c6: -1e-9, ..d() }, "C6"),
        (CirculationParams { l2: 0.0, ..d() }, "L2"),
        (CirculationParams { l4: f64::INFINITY, ..d() }, "L4"),
        (CirculationParams { es_l: -1.0, ..d() }, "Es_l"),
        (CirculationParams { ed_r: -1.0, ..d() }, "Ed_r"),
        (CirculationParams { u0_l: -1.0, ..d() }, "U0_l"),
        (CirculationParams { v0_r: -1e-6, ..d() }, "V0_r"),
        (CirculationParams { t_s: 0.0, ..d() }, "t_s"),
        (CirculationParams { t_s: 0.8, ..d() }, "t_s"),
        (CirculationParams { t_s: 0.9, ..d() }, "t_s"),
        (CirculationParams { t_c: 0.0, ..d() }, "t_c"),
        (CirculationParams { dt_max: 0.0, ..d() }, "dt_max"),
        (CirculationParams { dt_max: f64::NAN, ..d() }, "dt_max"),
    ];
    for (p, name) in cases {
        match Circulation::new(p) {
            Err(CirculationError::Parameter { name: n, message }) => {
                assert_eq!(n, name, "{message}");
                assert!(format!("{}", CirculationError::Parameter { name: n, message }).contains(name));
            }
            other => panic!("{name}: expected a parameter error, got {other:?}"),
        }
    }
    let mut p = d();
    p.x0[11] = -1e-6;
    assert!(matches!(Circulation::new(p), Err(CirculationError::Parameter { name, .. }) if name == "x12"));
    let mut p = d();
    p.x0[2] = f64::NAN;
    assert!(matches!(Circulation::new(p), Err(CirculationError::Parameter { name, .. }) if name == "x3"));
    // Zero ventricular resistances and elastances, and zero U0, are allowed.
    assert!(Circulation::new(CirculationParams { r_l: 0.0, r_r: 0.0, u0_l: 0.0, ..d() }).is_ok());
    // set_state refuses the same things.
    let mut c = default_circ();
    let mut x = *c.state();
    x[5] = -1.0;
    assert!(matches!(c.set_state(x), Err(CirculationError::Parameter { name, .. }) if name == "x6"));
}

#[test]
fn nan_and_bad_inputs_refused_without_side_effects() {
    let mut c = default_circ();
    c.advance(0.1, None).unwrap();
    let (t, x) = (c.time(), *c.state());
    type Case = (f64, Option<(f64, f64)>, &'static str);
    let cases: Vec<Case> = vec![
        (1e-4, Some((f64::NAN, 1.0e4)), "Q_u"),
        (1e-4, Some((1.0e-4, f64::NAN)), "p_d"),
        (1e-4, Some((f64::INFINITY, 1.0e4)), "Q_u"),
        (1e-4, Some((1.0e-4, f64::NEG_INFINITY)), "p_d"),
        (0.0, None, "h"),
        (-1e-4, None, "h"),
        (f64::NAN, None, "h"),
        (f64::INFINITY, None, "h"),
    ];
    for (h, coupling, name) in cases {
        match c.advance(h, coupling) {
            Err(CirculationError::Input { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: expected an input error, got {other:?}"),
        }
        assert_eq!(c.time(), t);
        assert_eq!(c.state(), &x);
    }
}

#[test]
fn solver_failure_keeps_the_last_good_state() {
    // dt_max = 0.05 s is far beyond the RK4 stability limit of the L2 branch (R3/L2 = 204 /s).
    let p = CirculationParams { dt_max: 0.05, ..CirculationParams::default() };
    let mut c = Circulation::new(p).unwrap();
    let mut failure = None;
    for _ in 0..100 {
        let t_before = c.time();
        if let Err(e) = c.advance(0.8, None) {
            failure = Some((e, t_before));
            break;
        }
    }
    let (e, t_before) = failure.expect("an unstable step size should fail");
    println!("{e}");
    match e {
        CirculationError::Solver { time, .. } => {
            assert_eq!(time, c.time());
            assert!(time >= t_before && time < t_before + 0.8);
        }
        other => panic!("expected a solver error, got {other:?}"),
    }
    assert!(c.state().iter().all(|v| v.is_finite()));
    assert!(c.v_lv() >= 0.0 && c.v_rv() >= 0.0);
}

#[test]
fn serde_and_clone_round_trip_continue_identically() {
    let mut c = default_circ();
    c.advance(0.33, None).unwrap();
    let bytes = postcard::to_stdvec(&c).unwrap();
    let mut restored: Circulation = postcard::from_bytes(&bytes).unwrap();
    let mut cloned = c.clone();
    for circ in [&mut c, &mut restored, &mut cloned] {
        circ.advance(0.5, Some((1.0e-4, 1.0e4))).unwrap();
        circ.advance(0.5, None).unwrap();
    }
    assert_eq!(c.state(), restored.state());
    assert_eq!(c.state(), cloned.state());
    assert_eq!(c.time(), restored.time());
    assert_eq!(c.exchanged_volume(), restored.exchanged_volume());
    println!("postcard state size: {} bytes", bytes.len());
}

#[test]
fn outputs_are_the_documented_states() {
    let c = default_circ();
    let x = *c.state();
    assert_eq!(c.p_ao(), x[0]);
    assert_eq!(c.p_u(), x[2]);
    assert_eq!(c.q_d(), x[3]);
    assert_eq!(c.p_sv(), x[4]);
    assert_eq!(c.v_rv(), x[5]);
    assert_eq!(c.p_pa(), x[6]);
    assert_eq!(c.p_pv(), x[10]);
    assert_eq!(c.v_lv(), x[11]);
    let p = c.params();
    let v = p.c1 * x[0] + p.c2 * x[2] + p.c3 * x[4] + p.c4 * x[6] + p.c5 * x[8] + p.c6 * x[10] + x[5] + x[11];
    assert_eq!(c.v_total(), v);
    // At t = 0 (a = 0), p_lv = Ed_l (V_l - V0_l).
    assert!((c.p_lv() - p.ed_l * (x[11] - p.v0_l)).abs() < 1e-9);
}

#[test]
fn without_switch_location_the_error_is_much_larger() {
    // The same refinement with the valve crossings not located (the valve state is only updated
    // at step ends): the kinks of the valve flows then limit the order. This shows what the
    // location buys; the conservation of volume holds either way.
    let reference = one_beat(1.0e-5);
    let beat = |dt_max: f64| {
        let p = CirculationParams { dt_max, ..CirculationParams::default() };
        let mut c = Circulation::new(p).unwrap().without_switch_location();
        let v0 = c.v_total();
        c.advance(0.8, None).unwrap();
        assert!(((c.v_total() - v0) / v0).abs() < 1e-13);
        *c.state()
    };
    let dts = [1.6e-3, 8.0e-4, 4.0e-4, 2.0e-4];
    let errors: Vec<f64> = dts.iter().map(|&dt| state_distance(&beat(dt), &reference)).collect();
    let orders: Vec<f64> = (1..dts.len()).map(|k| (errors[k - 1] / errors[k]).log2()).collect();
    println!("without switch location: errors {errors:?}, observed orders {orders:.3?}");
    // The error is irregular in dt (it depends on where the crossings fall in their steps) and
    // orders of magnitude above the located one: at 2e-4 s about 1e-6 against about 1e-12.
    assert!(errors[0] > 100.0 * state_distance(&one_beat(dts[0]), &reference));
    assert!(errors[3] > 1.0e4 * state_distance(&one_beat(dts[3]), &reference));
}

#[test]
fn parameters_by_paper_name() {
    let mut p = CirculationParams::default();
    for (name, v) in p.clone().named_values() {
        assert_eq!(p.get(name), Some(v), "{name}");
        p.set(name, 2.0 * v).unwrap();
        assert_eq!(p.get(name), Some(2.0 * v), "{name}");
    }
    p.set("x12", 1.0e-4).unwrap();
    assert_eq!(p.x0[11], 1.0e-4);
    assert_eq!(p.get("x1"), Some(p.x0[0]));
    assert!(matches!(p.set("R9", 1.0), Err(CirculationError::Parameter { name, .. }) if name == "R9"));
    assert_eq!(p.get("nonsense"), None);
}

#[test]
fn beat_phase_follows_time_mod_t_c_also_far_from_zero() {
    // The same state started at t = 0 and at t = 1000 t_c gives the same beat (to round-off of the
    // time arithmetic), and a start mid-beat uses the right phase of a(t).
    let mut a = default_circ();
    let mut b = default_circ();
    b.set_time(1000.0 * 0.8);
    for _ in 0..8 {
        a.advance(0.1, None).unwrap();
        b.advance(0.1, None).unwrap();
    }
    let d = state_distance(a.state(), b.state());
    println!("one beat at t = 0 vs t = 800 s: scaled distance {d:.2e}");
    // (1.2e-10 before the step length was tied to the clock's representable increment)
    assert!(d < 1e-11, "{d}");
    assert_eq!(b.switch_count(), 8);
    // Mid-beat: advance 0.3 s, then copy the state into a circulation whose clock says 0.3 s.
    let mut c = default_circ();
    c.advance(0.3, None).unwrap();
    let mut e = default_circ();
    e.set_state(*c.state()).unwrap();
    e.set_time(0.3);
    c.advance(0.5, None).unwrap();
    e.advance(0.5, None).unwrap();
    assert_eq!(c.state(), e.state());
}

#[test]
fn regression_steady_beat_metrics_of_the_default_set() {
    // Stored figures of the default set (docs/circulation-parameters.md). A change here means the
    // model, the integrator or the defaults changed: update the doc with the new figures.
    let mut c = default_circ();
    let (m, _) = measure_beat(&mut c, 8000).unwrap();
    let stored = [
        ("p_ao_sys", m.p_ao_sys, 118.4296),
        ("p_ao_dia", m.p_ao_dia, 76.8775),
        ("p_ao_mean", m.p_ao_mean, 98.1108),
        ("p_u_sys", m.p_u_sys, 114.6888),
        ("p_u_dia", m.p_u_dia, 75.3202),
        ("p_u_mean", m.p_u_mean, 94.4208),
        ("co", m.co, 5.5351),
        ("edv", m.edv, 123.8432),
        ("esv", m.esv, 50.0421),
        ("p_pa_sys", m.p_pa_sys, 25.4400),
        ("p_pa_dia", m.p_pa_dia, 10.0176),
        ("p_sv_mean", m.p_sv_mean, 4.0144),
        ("p_pv_mean", m.p_pv_mean, 8.3911),
        ("q_ao_max", m.q_ao_max, 559.0896),
    ];
    for (name, got, want) in stored {
        assert!((got - want).abs() < 1e-3, "{name}: {got} (stored {want})");
    }
}

#[test]
fn non_finite_time_refused() {
    let mut c = default_circ();
    c.set_time(f64::NAN);
    assert!(matches!(c.advance(1e-4, None), Err(CirculationError::Input { name, .. }) if name == "time"));
}

/// The outputs against (4.2)-(4.4) written out here from the parameters and the state, at every
/// millisecond of two beats: a(t) = (1 - cos(2 pi t'/t_s))/2 in systole and 0 in diastole, P_v =
/// U0 a + (Ed + Es a)(V - V0), the drives z1..z4, the flows max(z, 0)/R and p_v = P_v - R_v q.
#[test]
fn valve_flows_and_ventricular_pressures_follow_the_paper_through_two_beats() {
    let mut c = default_circ();
    let p = c.params().clone();
    let (mut open, mut systolic) = ([0usize; 4], 0usize);
    for k in 1..=1600 {
        c.advance(1.0e-3, None).unwrap();
        let (t, x) = (c.time(), *c.state());
        assert!((t - k as f64 * 1.0e-3).abs() < 1e-12);
        let tau = t - (t / p.t_c).floor() * p.t_c;
        let a = if tau < p.t_s { 0.5 * (1.0 - (2.0 * std::f64::consts::PI * tau / p.t_s).cos()) } else { 0.0 };
        systolic += usize::from(a > 0.0);
        let pl = p.u0_l * a + (p.ed_l + p.es_l * a) * (x[11] - p.v0_l);
        let pr = p.u0_r * a + (p.ed_r + p.es_r * a) * (x[5] - p.v0_r);
        let q = |z: f64, r: f64| if z > 0.0 { z / r } else { 0.0 };
        let expected = [
            q(pl - x[0], p.r_l + p.r1), // aortic
            q(x[4] - pr, p.r4),         // tricuspid
            q(pr - x[6], p.r_r + p.r5), // pulmonary
            q(x[10] - pl, p.r8),        // mitral
        ];
        let got = [c.q_ao(), c.q_tv(), c.q_pv(), c.q_mv()];
        assert_eq!(got, c.valve_flows());
        for i in 0..4 {
            assert!((got[i] - expected[i]).abs() <= 1e-12 * expected[i].abs() + 1e-18, "t = {t}: valve {i}: {} vs {}", got[i], expected[i]);
            open[i] += usize::from(expected[i] > 0.0);
            assert_eq!(c.valves_open()[i], expected[i] > 0.0, "t = {t}: valve {i}");
        }
        let (plv, prv) = (pl - p.r_l * expected[0], pr - p.r_r * expected[2]);
        assert!((c.p_lv() - plv).abs() <= 1e-9 * plv.abs().max(MMHG), "t = {t}: p_lv {} vs {plv}", c.p_lv());
        assert!((c.p_rv() - prv).abs() <= 1e-9 * prv.abs().max(MMHG), "t = {t}: p_rv {} vs {prv}", c.p_rv());
    }
    println!("open samples (aortic, tricuspid, pulmonary, mitral): {open:?}; systolic samples {systolic}");
    // every valve opens and closes, and systole is t_s / t_c of the samples
    assert!(open.iter().all(|&n| n > 100 && n < 1500), "{open:?}");
    assert_eq!(systolic, 2 * (p.t_s / 1.0e-3).round() as usize - 2);
}

/// The internal step count: each smooth piece of the beat (systole, diastole) is cut into
/// ceil(span / dt_max) steps, and a located valve crossing adds at most one step.
#[test]
fn step_count_is_the_pieces_over_dt_max_plus_at_most_one_a_switch() {
    let d = CirculationParams::default();
    let p = CirculationParams { dt_max: 2.0e-3, r1: 1.5 * d.r1, ..d };
    let mut c = Circulation::new(p.clone()).unwrap();
    assert_eq!(c.params().r1, p.r1);
    assert_eq!(c.params().dt_max, 2.0e-3);
    assert_eq!(c.step_count(), 0);
    c.advance(p.t_c, None).unwrap();
    let pieces = (p.t_s / p.dt_max).ceil() as u64 + ((p.t_c - p.t_s) / p.dt_max).ceil() as u64;
    let (steps, events) = (c.step_count(), c.switch_count());
    println!("one beat at dt_max = 2 ms: {steps} steps, {events} switchings, {pieces} without switchings");
    assert_eq!(events, 8);
    assert!(steps >= pieces && steps <= pieces + events, "{steps} steps, {pieces} pieces, {events} switchings");
    // Then 10 beats in advances of 10 dt_max from t_k = k 20 ms (rounded; set_time, as a master
    // does): an advance with no switching is exactly 10 steps, also where it ends on a beat's end or
    // on t_s (multiples of 20 ms, a few ulp off t_k), and a switching adds at most one step. A
    // spurious sliver of a step at a rounded beat end, or a step count off by the relative
    // tolerance, would show here. (Times summed over many advances drift further than time_eps, 16
    // ulp: then a sliver step of ~1e-14 s at a beat's end is correct and harmless.)
    let (mut quiet, mut with_switch) = (0, 0);
    // (and again 1000 beats later, where k 20 ms and n t_c round differently by some ulp)
    for k in (40..440).chain(40040..40440) {
        c.set_time(k as f64 * (10.0 * p.dt_max));
        let (s0, e0) = (c.step_count(), c.switch_count());
        c.advance(10.0 * p.dt_max, None).unwrap();
        let (ds, de) = (c.step_count() - s0, c.switch_count() - e0);
        if de == 0 {
            assert_eq!(ds, 10, "t = {}: {ds} steps in an advance of 10 dt_max", c.time());
            quiet += 1;
        } else {
            assert!(ds >= 10 && ds <= 10 + de, "t = {}: {ds} steps, {de} switchings", c.time());
            with_switch += 1;
        }
    }
    println!("{quiet} advances without switching, {with_switch} with; {} switchings", c.switch_count());
    assert!(c.switch_count() >= 168);
    assert!(quiet > 600 && with_switch >= 80, "{quiet} advances without switching, {with_switch} with");
    // Advances of 3.5 dt_max from an odd start straddle t_s and the beat ends: with no switching the
    // count is the pieces' between the breakpoints k t_c and k t_c + t_s, each ceil(length/dt_max).
    let h = 3.5 * p.dt_max;
    let (mut across_t_s, mut across_beat_end, mut checked) = (0, 0, 0);
    for k in 0..2000 {
        let a = 8.8 + 0.25 * p.dt_max + k as f64 * h;
        c.set_time(a);
        let (s0, e0) = (c.step_count(), c.switch_count());
        c.advance(h, None).unwrap();
        if c.switch_count() != e0 {
            continue;
        }
        let b = a + h;
        let mut cuts = vec![a];
        let beat = (a / p.t_c).floor();
        for (t, at_beat_end) in [(beat * p.t_c + p.t_s, false), ((beat + 1.0) * p.t_c, true), ((beat + 1.0) * p.t_c + p.t_s, false)] {
            if t > a && t < b {
                cuts.push(t);
                *(if at_beat_end { &mut across_beat_end } else { &mut across_t_s }) += 1;
            }
        }
        cuts.push(b);
        let expected: u64 = cuts.windows(2).map(|w| ((w[1] - w[0]) / p.dt_max).ceil() as u64).sum();
        assert_eq!(c.step_count() - s0, expected, "advance [{a}, {b}] cut at {cuts:?}");
        checked += 1;
    }
    println!("{checked} advances of 3.5 dt_max without switching: {across_t_s} across t_s, {across_beat_end} across a beat end");
    assert!(checked > 1800 && across_t_s >= 5 && across_beat_end >= 3, "{checked}, {across_t_s}, {across_beat_end}");
}

/// [`Circulation::rates`] against second-order one-sided differences of the stepped outputs
/// (h = 1e-6 s, one RK4 step each; measured agreement 6e-6, asserted 5e-5), at every 10 ms of the
/// second beat, standalone and coupled: the states, the valve flows, the ventricular pressures and
/// V_total (+ exchanged volume coupled). Samples where a valve switches inside [t, t + 2h] are
/// skipped.
#[test]
fn rates_are_the_time_derivatives_of_the_outputs() {
    // t_s = 0.35 s: with the default t_s = t_c/2 a phase error of 2 t_c (t' = t + t_c for t - t_c
    // in the second beat) would be a whole number of activation periods and go unseen
    let mut c = Circulation::new(CirculationParams { t_s: 0.35, ..CirculationParams::default() }).unwrap();
    c.advance(0.8, None).unwrap();
    let h = 1.0e-6;
    let outputs = |c: &Circulation| -> Vec<f64> {
        let mut v: Vec<f64> = c.state().to_vec();
        v.extend(c.valve_flows());
        v.extend([c.p_lv(), c.p_rv(), c.v_total() + c.exchanged_volume()]);
        v
    };
    // each output's largest size over the beat
    let mut size = outputs(&c).iter().map(|v| v.abs()).collect::<Vec<_>>();
    let mut probe = c.clone();
    for _ in 0..80 {
        probe.advance(0.01, None).unwrap();
        for (s, v) in size.iter_mut().zip(outputs(&probe)) {
            *s = s.max(v.abs());
        }
    }
    let (mut checked, mut worst) = (0, 0.0_f64);
    for coupling in [None, Some((80.0 * ML, 90.0 * MMHG))] {
        let mut base = c.clone();
        for _ in 0..80 {
            base.advance(0.01, coupling).unwrap();
            let r = base.rates(coupling);
            let mut got: Vec<f64> = r.dx.to_vec();
            got.extend(r.dq_valves);
            got.extend([r.dp_lv, r.dp_rv, r.dv_total]);
            if let Some((q_u, _)) = coupling {
                // V_total + exchanged is invariant: its rate is dV_total/dt + (q_u - x4)
                let last = got.len() - 1;
                got[last] += q_u - base.q_d();
            }
            let (mut c1, e0) = (base.clone(), base.switch_count());
            c1.advance(h, coupling).unwrap();
            let mut c2 = c1.clone();
            c2.advance(h, coupling).unwrap();
            if c2.switch_count() != e0 {
                continue;
            }
            let (y0, y1, y2) = (outputs(&base), outputs(&c1), outputs(&c2));
            for i in 0..got.len() {
                let fd = (-3.0 * y0[i] + 4.0 * y1[i] - y2[i]) / (2.0 * h);
                // relative, with a floor of 1e-4 of the output's largest size over the beat (per second)
                let scale = got[i].abs().max(fd.abs()).max(1e-4 * size[i]);
                let err = (got[i] - fd).abs();
                worst = worst.max(err / scale);
                assert!(err <= 5e-5 * scale, "t = {}, output {i}: rate {} vs difference {fd}", base.time(), got[i]);
            }
            checked += 1;
        }
    }
    println!("rates checked at {checked} times; worst relative difference {worst:.2e}");
    assert!(checked >= 140, "{checked}");
}

/// The Illinois iteration locates each valve crossing in a few drive evaluations (superlinear
/// convergence; measured 5.1 and 5.9 on average, asserted at most 7), not the ~43 halvings that
/// bisection would need to reach THETA_TOL from [0, 1]; and each valve switches once per crossing
/// (8 a beat).
#[test]
fn valve_crossings_are_located_in_a_few_evaluations() {
    for dt_max in [1.0e-4, 1.0e-3] {
        let mut c = Circulation::new(CirculationParams { dt_max, ..CirculationParams::default() }).unwrap();
        for _ in 0..5 {
            c.advance(0.8, None).unwrap();
        }
        let (events, evals) = (c.switch_count(), c.locate_evaluations());
        println!("dt_max = {dt_max}: {events} switchings located in {evals} drive evaluations ({:.1} each)", evals as f64 / events as f64);
        assert_eq!(events, 40);
        assert!(evals >= events && evals <= 7 * events, "{evals} evaluations for {events} switchings");
    }
}

/// validate() at the boundaries of every documented range, parameter by parameter: R1..R8,
/// C1..C6, L1..L4 refused at 0 and accepted just above; R_l, R_r, U0, Es, Ed, V0 accepted at 0 and
/// refused just below; every value refused as NaN and infinite; t_s refused at 0 and at t_c, and
/// x6, x12 accepted at 0, refused just below. Each refusal names the parameter.
#[test]
fn every_parameter_range_is_checked_at_its_boundary() {
    let refused = |p: &CirculationParams, name: &str| match p.validate() {
        Err(CirculationError::Parameter { name: n, .. }) => assert_eq!(n, name),
        other => panic!("{name}: expected a refusal, got {other:?}"),
    };
    let names: Vec<&str> = CirculationParams::default().named_values().iter().map(|(n, _)| *n).collect();
    for name in names {
        let with = |v: f64| {
            let mut p = CirculationParams::default();
            p.set(name, v).unwrap();
            p
        };
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            refused(&with(v), name);
        }
        match name {
            "t_s" | "t_c" | "dt_max" => {}
            "R_l" | "R_r" | "U0_l" | "Es_l" | "Ed_l" | "V0_l" | "U0_r" | "Es_r" | "Ed_r" | "V0_r" => {
                assert!(with(0.0).validate().is_ok(), "{name} = 0");
                refused(&with(-1e-300), name);
            }
            _ => {
                refused(&with(0.0), name);
                refused(&with(-1.0), name);
                assert!(with(1e-300).validate().is_ok(), "{name} = 1e-300");
            }
        }
    }
    let d = CirculationParams::default;
    refused(&CirculationParams { t_s: 0.0, ..d() }, "t_s");
    refused(&CirculationParams { t_s: d().t_c, ..d() }, "t_s");
    assert!(CirculationParams { t_s: d().t_c * (1.0 - 1e-15), ..d() }.validate().is_ok());
    assert!(CirculationParams { t_s: 1e-300, ..d() }.validate().is_ok());
    refused(&CirculationParams { t_c: 0.0, t_s: -1.0, ..d() }, "t_c");
    refused(&CirculationParams { dt_max: 0.0, ..d() }, "dt_max");
    assert!(CirculationParams { dt_max: 1e-300, ..d() }.validate().is_ok());
    for (i, name) in [(5, "x6"), (11, "x12")] {
        let mut p = d();
        p.x0[i] = 0.0;
        assert!(p.validate().is_ok(), "{name} = 0");
        p.x0[i] = -1e-300;
        refused(&p, name);
    }
    for (i, name) in STATE_NAMES.iter().enumerate() {
        let mut p = d();
        p.x0[i] = f64::INFINITY;
        refused(&p, name);
    }
}

/// beat_metrics on synthetic samples with known answers: each output a different offset plus a
/// sinusoid over the period T (the trapezoid mean of equally spaced samples of a full period is
/// exact for it), so that each figure is told apart from the others.
#[test]
fn beat_metrics_of_known_signals() {
    use std::f64::consts::PI;
    let (period, n) = (0.75, 300);
    let wave = |mean: f64, amp: f64, t: f64| mean + amp * (2.0 * PI * t / period).sin();
    let samples: Vec<BeatSample> = (0..=n)
        .map(|k| {
            let t = 2.0 + period * k as f64 / n as f64;
            BeatSample {
                t,
                p_ao: wave(93.0, 27.0, t) * MMHG,
                p_u: wave(91.0, 25.0, t) * MMHG,
                p_lv: wave(60.0, 61.0, t) * MMHG,
                v_lv: wave(100.0, 30.0, t) * ML,
                p_rv: wave(12.0, 13.0, t) * MMHG,
                v_rv: wave(110.0, 20.0, t) * ML,
                p_pa: wave(15.0, 5.0, t) * MMHG,
                p_sv: wave(4.0, 1.5, t) * MMHG,
                p_pv: wave(8.0, 0.5, t) * MMHG,
                // closed (0), then open (positive) at samples 20..=120, a third of the beat, then closed
                q_ao: if (20..=120).contains(&k) { (400.0 * (3.0 * PI * (k - 20) as f64 / n as f64).sin()).max(1e-9) * ML } else { 0.0 },
            }
        })
        .collect();
    let m = beat_metrics(&samples);
    let close = |got: f64, want: f64, what: &str| assert!((got - want).abs() <= 1e-9 * want.abs().max(1.0), "{what}: {got} vs {want}");
    close(m.p_ao_sys, 120.0, "p_ao_sys");
    close(m.p_ao_dia, 66.0, "p_ao_dia");
    close(m.p_ao_mean, 93.0, "p_ao_mean");
    close(m.p_u_sys, 116.0, "p_u_sys");
    close(m.p_u_dia, 66.0, "p_u_dia");
    close(m.p_u_mean, 91.0, "p_u_mean");
    close(m.p_lv_max, 121.0, "p_lv_max");
    close(m.edv, 130.0, "edv");
    close(m.esv, 70.0, "esv");
    close(m.sv, 60.0, "sv");
    close(m.ef, 60.0 / 130.0, "ef");
    close(m.co, 60.0e-3 * 60.0 / period, "co");
    close(m.rv_edv, 130.0, "rv_edv");
    close(m.rv_esv, 90.0, "rv_esv");
    close(m.rv_ef, 40.0 / 130.0, "rv_ef");
    close(m.p_rv_max, 25.0, "p_rv_max");
    close(m.p_pa_sys, 20.0, "p_pa_sys");
    close(m.p_pa_dia, 10.0, "p_pa_dia");
    close(m.p_pa_mean, 15.0, "p_pa_mean");
    close(m.p_sv_mean, 4.0, "p_sv_mean");
    close(m.p_sv_min, 2.5, "p_sv_min");
    close(m.p_sv_max, 5.5, "p_sv_max");
    close(m.p_pv_mean, 8.0, "p_pv_mean");
    close(m.q_ao_max, 400.0, "q_ao_max");
    // intervals with both ends open: samples 20..=120, so 100 intervals of T/n
    close(m.ejection_time, 100.0 * period / n as f64, "ejection_time");
}

#[test]
#[should_panic(expected = "at least two samples")]
fn beat_metrics_refuses_one_sample() {
    let c = default_circ();
    beat_metrics(&[BeatSample::of(&c)]);
}

#[test]
#[should_panic(expected = "span no time")]
fn beat_metrics_refuses_samples_that_span_no_time() {
    let c = default_circ();
    beat_metrics(&[BeatSample::of(&c), BeatSample::of(&c)]);
}

/// measure_beat samples one period in n equal steps from the current time, both ends included,
/// and leaves the circulation one period later; n is at least 2.
#[test]
fn measure_beat_samples_one_period() {
    let mut c = default_circ();
    c.advance(0.3, None).unwrap();
    let (m, s) = measure_beat(&mut c, 160).unwrap();
    assert_eq!(s.len(), 161);
    assert!((c.time() - (0.3 + 0.8)).abs() < 1e-12);
    assert!((s[0].t - 0.3).abs() < 1e-15 && (s[160].t - 1.1).abs() < 1e-12);
    for w in s.windows(2) {
        assert!((w[1].t - w[0].t - 0.8 / 160.0).abs() < 1e-12);
    }
    assert_eq!(m, beat_metrics(&s));
    let (_, s2) = measure_beat(&mut c, 0).unwrap();
    assert_eq!(s2.len(), 3);
}
