//! Error-controlled internal stepping of the segment (`rtol` > 0, src/artery/mod.rs): the global
//! error falls as the tolerance falls, it is what the local estimates add up to (the estimate is
//! calibrated), fixed-step runs are untouched, a rejected step changes nothing, and a state saved
//! (serialised as the FMU state is) and restored continues bit for bit with the controller.
//!
//! The driven segment: inlet pressure 80 + 40 sin^2(pi t/0.8) mmHg, outlet flow p_u/R_out, both
//! given as secant lines over communication steps of H = 2 ms (`advance_extrapolated`), n = 50,
//! viscous blood; the reference is the same problem with fixed internal steps of 2.5 us.
use artery_cosim::artery::{Artery, ArteryParams, SolverStats};
use artery_cosim::units::MMHG;

const H: f64 = 2e-3;
const T_END: f64 = 0.8;
const R_OUT: f64 = 90.0 * MMHG / 8.3e-5;

fn p_in(t: f64) -> f64 {
    (80.0 + 40.0 * (std::f64::consts::PI * t / 0.8).sin().powi(2)) * MMHG
}

fn params(rtol: f64, dt_max: f64) -> ArteryParams {
    ArteryParams { n_cells: 50, dt_max, rtol, mu: 3.5e-3, ..ArteryParams::default() }
}

fn start(p: ArteryParams) -> Artery {
    let mut a = Artery::new(p).unwrap();
    a.equilibrate(p_in(0.0), p_in(0.0) / R_OUT).unwrap();
    a
}

/// One communication step k (from t = k H) of the driven problem.
fn advance(a: &mut Artery, k: usize) {
    let t = k as f64 * H;
    let slope = (p_in(t + H) - p_in(t)) / H;
    a.advance_extrapolated(H, p_in(t), p_in(t) / R_OUT, [Some(slope), Some(slope / R_OUT)]).unwrap();
}

/// p_mid (Pa) at every communication point, and the counters.
fn run(p: ArteryParams) -> (Vec<f64>, SolverStats) {
    let mut a = start(p);
    let steps = (T_END / H).round() as usize;
    let mut out = Vec::with_capacity(steps);
    for k in 0..steps {
        advance(&mut a, k);
        out.push(a.p_mid());
    }
    (out, a.stats())
}

fn max_rel(a: &[f64], reference: &[f64]) -> f64 {
    let (lo, hi) = reference.iter().fold((f64::MAX, f64::MIN), |(l, h), &v| (l.min(v), h.max(v)));
    a.iter().zip(reference).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / (hi - lo)
}

#[test]
fn the_error_falls_with_the_tolerance_and_is_what_the_local_estimates_add_up_to() {
    let (reference, _) = run(params(0.0, 2.5e-6));
    let scale = ArteryParams::default().scales().pressure;
    let mut last = f64::INFINITY;
    let mut last_steps = 0;
    for rtol in [1e-6, 1e-7, 1e-8] {
        let (p, s) = run(params(rtol, 1e-2));
        let e = max_rel(&p, &reference);
        // a local error within rtol (|y| + 1) a step, added over the steps without decay (a weakly
        // damped wave problem), bounds the global error; the estimate is calibrated when the bound is
        // within a small factor of what is measured
        let abs = e * (reference.iter().cloned().fold(f64::MIN, f64::max) - reference.iter().cloned().fold(f64::MAX, f64::min));
        let bound = s.steps as f64 * rtol * 2.0 * scale;
        println!(
            "rtol {rtol:e}: error {e:.3e} of peak-to-peak ({abs:.3e} Pa, summed local tolerance {bound:.3e} Pa), {} steps, {} rejected by the error test, steps {:.3e} .. {:.3e} s",
            s.steps, s.error_test_failures, s.smallest_step, s.largest_step
        );
        assert!(e < 0.6 * last, "rtol {rtol:e}: error {e:e} did not fall enough from {last:e}");
        assert!(s.steps > last_steps);
        assert!(abs < bound && abs > 0.02 * bound, "rtol {rtol:e}: error {abs:e} Pa against the summed local tolerance {bound:e} Pa");
        last = e;
        last_steps = s.steps;
    }
}

#[test]
fn a_restored_state_continues_bit_for_bit_with_the_controller() {
    let mut a = start(params(1e-7, 1e-2));
    for k in 0..150 {
        advance(&mut a, k);
    }
    assert!(a.stats().error_test_failures > 0, "the test wants a controller that has rejected steps");
    // the FMU state is this struct serialised with postcard (src/fmi2/export/state.rs)
    let bytes = postcard::to_stdvec(&a).unwrap();
    let mut b: Artery = postcard::from_bytes(&bytes).unwrap();
    for k in 150..250 {
        advance(&mut a, k);
        advance(&mut b, k);
    }
    assert_eq!(a.stats(), b.stats());
    for (x, y) in [(a.u(), b.u()), (a.p(), b.p()), (a.r(), b.r()), (a.s(), b.s())] {
        assert!(x.iter().zip(y).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
    assert_eq!(a.q_u().to_bits(), b.q_u().to_bits());
}

#[test]
fn fixed_steps_take_no_estimate_and_tolerances_are_checked() {
    let (_, s) = run(params(0.0, 1e-3));
    assert_eq!(s.error_test_failures, 0);
    assert_eq!(s.steps, 800, "fixed steps: 2 internal steps of 1 ms in each of the 400 communication steps of 2 ms");
    assert_eq!((s.smallest_step, s.largest_step), (1e-3, 1e-3));
    for (rtol, atol, what) in [(-1e-3, 0.0, "rtol"), (f64::NAN, 0.0, "rtol"), (0.5, 0.0, "rtol"), (1e-3, -1.0, "atol"), (0.0, 1e-3, "atol")]
    {
        let p = ArteryParams { rtol, atol, ..params(0.0, 1e-3) };
        let e = Artery::new(p).unwrap_err().to_string();
        assert!(e.contains(&format!("invalid parameter {what}")), "{e}");
    }
}

mod fmi_support;

/// fmi2SetupExperiment's tolerance reaches the FMU's error control while `rtol` is not set; a set
/// `rtol` wins; a defined tolerance that is not > 0 is ignored with fmi2Warning.
#[test]
fn the_experiment_tolerance_drives_the_error_control_of_the_fmu() {
    use artery_cosim::fmi_sys::fmi2::*;
    use artery_cosim::fmi2::CoSimModel;
    use artery_cosim::fmi2::export as e;
    use artery_cosim::fmus::Artery1D;
    let guid = std::ffi::CString::new(Artery1D::info().guid).unwrap();
    let vr = |n: &str| Artery1D::info().by_name(n).unwrap().value_reference;
    let get = |c: fmi2Component, n: &str| {
        let mut v = f64::NAN;
        unsafe { assert_eq!(e::get_real::<Artery1D>(c, &vr(n), 1, &mut v), fmi2Status_fmi2OK) };
        v
    };
    // (toleranceDefined, tolerance, rtol set before, expected status, expected rtol)
    for (defined, tol, set, status, want) in [
        (1, 1e-6, None, fmi2Status_fmi2OK, 1e-6),
        (1, 1e-6, Some(0.0), fmi2Status_fmi2OK, 0.0),
        (1, 1e-6, Some(1e-7), fmi2Status_fmi2OK, 1e-7),
        (0, 1e-6, None, fmi2Status_fmi2OK, 0.0),
        (1, 0.0, None, fmi2Status_fmi2Warning, 0.0),
        (1, f64::NAN, None, fmi2Status_fmi2Warning, 0.0),
    ] {
        let c = fmi_support::instantiate::<Artery1D>(c"tol", &guid, true);
        if let Some(r) = set {
            unsafe { assert_eq!(e::set_real::<Artery1D>(c, &vr("rtol"), 1, &r), fmi2Status_fmi2OK) };
        }
        unsafe { assert_eq!(e::setup_experiment::<Artery1D>(c, defined, tol, 0.0, 0, 0.0), status, "tolerance {tol} defined {defined}") };
        let n: i32 = 20;
        unsafe {
            assert_eq!(
                e::set_integer::<Artery1D>(c, &Artery1D::info().by_name("n_cells").unwrap().value_reference, 1, &n),
                fmi2Status_fmi2OK
            );
            assert_eq!(e::enter_initialization_mode::<Artery1D>(c), fmi2Status_fmi2OK);
        }
        assert_eq!(get(c, "rtol"), want, "tolerance {tol} defined {defined}, rtol set {set:?}");
        unsafe {
            assert_eq!(e::exit_initialization_mode::<Artery1D>(c), fmi2Status_fmi2OK);
            assert_eq!(e::do_step::<Artery1D>(c, 0.0, 1e-3), fmi2Status_fmi2OK);
            assert_eq!(e::terminate::<Artery1D>(c), fmi2Status_fmi2OK);
            e::free_instance::<Artery1D>(c);
        }
    }
    assert!(fmi_support::log_contains("error-controlled internal steps with rtol = 0.000001"));
    // the run used it: the summaries at fmi2Terminate
    assert!(fmi_support::log_contains("internal steps (error control, rtol = 0.000001, atol = 0.000001)"));
    assert!(fmi_support::log_contains("internal steps (error control, rtol = 0.0000001, atol = 0.0000001)"));
    assert!(fmi_support::log_contains("internal steps (fixed, dt_max = 0.0001 s)"));
    assert!(fmi_support::log_contains("toleranceDefined with tolerance 0, which is not > 0: ignored"));
}
