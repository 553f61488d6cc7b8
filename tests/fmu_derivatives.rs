//! Input and output derivatives of the three FMUs (issue 9, item 2), driven through the C entry
//! points of the export layer in-process: fmi2SetRealInputDerivatives makes an input follow
//! u + u' s over the next step, fmi2GetRealOutputDerivatives gives dy/dt at the current time.
//!
//! Each check is built so that it fails when the feature is missing: the extrapolated step is
//! compared with a reference of short held steps and must be much closer to it than the same step
//! with the input held; the output derivatives are compared with centred differences of the
//! outputs.

mod fmi_support;
use fmi_support::{instantiate, log_contains};
use std::marker::PhantomData;

use artery_cosim::fmi_sys::fmi2::*;
use artery_cosim::fmi2::CoSimModel;
use artery_cosim::fmi2::export as e;
use artery_cosim::fmus::{Artery1D, Circulation0D, Windkessel};
use artery_cosim::units::{ML, MMHG};

/// One FMU instance of the model `M`, driven through the C entry points.
struct Fmu<M: CoSimModel> {
    c: fmi2Component,
    t: f64,
    _m: PhantomData<M>,
}

impl<M: CoSimModel> Fmu<M> {
    /// Instantiated (logging on, so warnings reach the log), nothing else.
    fn instantiate() -> Self {
        let guid = std::ffi::CString::new(M::info().guid).unwrap();
        Fmu { c: instantiate::<M>(c"d", &guid, true), t: 0.0, _m: PhantomData }
    }

    /// Instantiated, the Real and Integer parameters set, initialised, in StepComplete at t = 0.
    fn start(reals: &[(&str, f64)], ints: &[(&str, i32)]) -> Self {
        let f = Self::instantiate();
        unsafe {
            assert_eq!(e::setup_experiment::<M>(f.c, 0, 0.0, 0.0, 0, 0.0), fmi2Status_fmi2OK);
        }
        for (n, v) in reals {
            f.set(n, *v);
        }
        for (n, v) in ints {
            let vr = Self::vr(n);
            unsafe { assert_eq!(e::set_integer::<M>(f.c, &vr, 1, v), fmi2Status_fmi2OK) };
        }
        unsafe {
            assert_eq!(e::enter_initialization_mode::<M>(f.c), fmi2Status_fmi2OK);
            assert_eq!(e::exit_initialization_mode::<M>(f.c), fmi2Status_fmi2OK);
        }
        f
    }

    fn vr(name: &str) -> u32 {
        M::info().by_name(name).unwrap_or_else(|| panic!("no variable {name}")).value_reference
    }

    fn outputs() -> Vec<&'static str> {
        M::info().variables.iter().filter(|v| v.causality == artery_cosim::fmi2::Causality::Output).map(|v| v.name).collect()
    }

    fn set(&self, name: &str, v: f64) {
        let vr = Self::vr(name);
        unsafe { assert_eq!(e::set_real::<M>(self.c, &vr, 1, &v), fmi2Status_fmi2OK, "set {name}") };
    }

    fn get(&self, name: &str) -> f64 {
        let vr = Self::vr(name);
        let mut v = f64::NAN;
        unsafe { assert_eq!(e::get_real::<M>(self.c, &vr, 1, &mut v), fmi2Status_fmi2OK, "get {name}") };
        v
    }

    fn set_der_status(&self, name: &str, order: i32, d: f64) -> fmi2Status {
        let vr = Self::vr(name);
        unsafe { e::set_real_input_derivatives::<M>(self.c, &vr, 1, &order, &d) }
    }

    fn set_der(&self, name: &str, d: f64) {
        assert_eq!(self.set_der_status(name, 1, d), fmi2Status_fmi2OK, "derivative of {name}");
    }

    fn get_der_status(&self, name: &str, order: i32) -> (fmi2Status, f64) {
        let vr = Self::vr(name);
        let mut v = f64::NAN;
        let s = unsafe { e::get_real_output_derivatives::<M>(self.c, &vr, 1, &order, &mut v) };
        (s, v)
    }

    fn get_der(&self, name: &str) -> f64 {
        let (s, v) = self.get_der_status(name, 1);
        assert_eq!(s, fmi2Status_fmi2OK, "output derivative of {name}");
        v
    }

    fn step(&mut self, h: f64) {
        unsafe { assert_eq!(e::do_step::<M>(self.c, self.t, h), fmi2Status_fmi2OK, "step at t = {}", self.t) };
        self.t += h;
    }

    fn all(&self, names: &[&str]) -> Vec<f64> {
        names.iter().map(|n| self.get(n)).collect()
    }
}

impl<M: CoSimModel> Drop for Fmu<M> {
    fn drop(&mut self) {
        unsafe { e::free_instance::<M>(self.c) };
    }
}

/// The largest |a - b| / scale over the named outputs, with the worst one named.
fn worst(names: &[&str], a: &[f64], b: &[f64], scale: &[f64]) -> (f64, String) {
    let mut w = (0.0, String::new());
    for i in 0..names.len() {
        let r = (a[i] - b[i]).abs() / scale[i];
        if r > w.0 || w.1.is_empty() {
            w = (r, names[i].to_string());
        }
    }
    w
}

// ------------------------------------------------------------------ output derivatives

/// Runs `fmu` to `t_end` in steps of `h` with its inputs on the lines `lines` (name, value at 0,
/// slope), setting each input's value and derivative before every step; returns the output
/// derivatives at `t_end` and the centred difference (y(t_end + h) - y(t_end - h)) / 2h of the
/// outputs along the same lines.
fn derivative_and_centred_difference<M: CoSimModel>(
    mut fmu: Fmu<M>,
    lines: &[(&str, f64, f64)],
    t_end: f64,
    h: f64,
) -> (Vec<&'static str>, Vec<f64>, Vec<f64>) {
    let names = Fmu::<M>::outputs();
    let n = (t_end / h).round() as usize;
    let set_lines = |f: &Fmu<M>, t: f64| {
        for (name, u0, du) in lines {
            f.set(name, u0 + du * t);
            f.set_der(name, *du);
        }
    };
    let mut before = Vec::new();
    for k in 0..=n {
        if k == n - 1 {
            before = fmu.all(&names);
        }
        if k == n {
            break;
        }
        set_lines(&fmu, fmu.t);
        fmu.step(h);
    }
    let der: Vec<f64> = names.iter().map(|nm| fmu.get_der(nm)).collect();
    set_lines(&fmu, fmu.t);
    fmu.step(h);
    let after = fmu.all(&names);
    let fd = (0..names.len()).map(|i| (after[i] - before[i]) / (2.0 * h)).collect();
    (names, der, fd)
}

/// Windkessel: the output derivatives are exact, so they meet the centred difference of steps of
/// 1e-5 s to its own error: truncation h^2 y'''/6 (~1e-10 of the scale for the pulse, y''' ~ A
/// (2 pi/t_s)^3/2) and rounding eps |y| / h (~3e-7 Pa/s on 1e4 Pa: 1e-11 of the 5e4 Pa/s scale).
#[test]
fn windkessel_output_derivatives_match_centred_differences() {
    let fmu = Fmu::<Windkessel>::start(&[], &[]);
    // mid-systole, p_d rising on a line, Q_u on another
    let (names, der, fd) =
        derivative_and_centred_difference(fmu, &[("p_d", 85.0 * MMHG, 300.0 * MMHG), ("Q_u", 100.0 * ML, 2000.0 * ML)], 0.1, 1e-5);
    // scales: the size of each derivative in this run (Pa/s, m^3/s^2, m^3/s)
    let scale: Vec<f64> = names
        .iter()
        .map(|n| match *n {
            "p_u" => 5e4,
            "Q_d" | "Q_p" => 1e-3,
            "P_c" => 1e4,
            _ => 1e-4,
        })
        .collect();
    let (w, which) = worst(&names, &der, &fd, &scale);
    eprintln!("Windkessel: derivatives {der:?}\n centred {fd:?}\n worst relative {w:e} ({which})");
    // measured 7e-9 (p_u)
    assert!(w < 1e-7, "{which}: {w:e}");
    assert!(der.iter().zip(&scale).all(|(d, s)| d.abs() > 1e-3 * s), "a derivative is ~0: {der:?}");
}

/// Circulation0D, coupled, during ejection (t = 0.15 s: the aortic valve open for the whole
/// difference window, no valve event within 1e-5 s): the exact derivatives against the centred
/// difference of steps of 1e-5 s (RK4 with these steps: error ~1e-20 a step; truncation of the
/// difference h^2 y'''/6 ~ 1e-10 y'''; rounding eps |y| / h ~ 1e-11 |y|/s).
#[test]
fn circulation_output_derivatives_match_centred_differences() {
    let mut fmu = Fmu::<Circulation0D>::start(&[], &[]);
    // a settled coupled beat with the inputs at their start values (the segment's x4(0), x3(0))
    let (q0, p0) = (fmu.get("Q_u"), fmu.get("p_d"));
    for _ in 0..80 {
        fmu.set("Q_u", fmu.get("Q_d"));
        fmu.set("p_d", fmu.get("p_u"));
        fmu.step(1e-3);
    }
    let t0 = fmu.t;
    let (q, p) = (fmu.get("Q_d"), fmu.get("p_u"));
    assert!(q.is_finite() && p.is_finite() && q0.is_finite() && p0.is_finite());
    // go on from t0 = 0.08 s to 0.15 s (ejection) with the inputs on lines from there
    let lines = [("Q_u", q, 50.0 * ML), ("p_d", p, 200.0 * MMHG)];
    let shifted: Vec<(&str, f64, f64)> = lines.iter().map(|(n, u, d)| (*n, u - d * t0, *d)).collect();
    let h = 1e-5;
    let (names, der, fd) = {
        let mut f = fmu;
        // steps to 0.15 s on the lines (the value at t is u + du (t - t0))
        let n = ((0.15 - t0) / h).round() as usize;
        let names = Fmu::<Circulation0D>::outputs();
        let mut before = Vec::new();
        for k in 0..n {
            if k == n - 1 {
                before = f.all(&names);
            }
            for (nm, u0, du) in &shifted {
                f.set(nm, u0 + du * f.t);
                f.set_der(nm, *du);
            }
            f.step(h);
        }
        let der: Vec<f64> = names.iter().map(|nm| f.get_der(nm)).collect();
        for (nm, u0, du) in &shifted {
            f.set(nm, u0 + du * f.t);
            f.set_der(nm, *du);
        }
        f.step(h);
        let after = f.all(&names);
        let fd: Vec<f64> = (0..names.len()).map(|i| (after[i] - before[i]) / (2.0 * h)).collect();
        (names, der, fd)
    };
    // each output's scale: the larger of its derivative and a floor of its kind
    let scale: Vec<f64> = names
        .iter()
        .zip(&der)
        .map(|(n, d)| {
            let floor = match *n {
                n if n.starts_with('p') => 1e3,
                n if n.starts_with('Q') => 1e-4,
                _ => 1e-5,
            };
            d.abs().max(floor)
        })
        .collect();
    let (w, which) = worst(&names, &der, &fd, &scale);
    eprintln!("Circulation0D: derivatives {der:?}\n centred {fd:?}\n worst relative {w:e} ({which})");
    // measured 3e-8 (Q_ao)
    assert!(w < 1e-6, "{which}: {w:e}");
}

/// Artery1D (n = 40 cells, internal step dt_max = 1e-4 s): the BDF2 backward derivative against the
/// centred difference of steps of dt_max. Both are second order, their difference is
/// ~ dt^2 y''' (the backward formula's h^2 y'''/3 against the centred h^2 y'''/6); for this drive (a
/// pressure rising on a line from the equilibrium, the pulse it starts travelling in the segment)
/// that is below 1 % of each derivative's size in the run.
#[test]
fn artery_output_derivatives_match_centred_differences() {
    let fmu = Fmu::<Artery1D>::start(&[("input_ramp", 0.0)], &[("n_cells", 40)]);
    // at the static equilibrium every derivative is 0
    for n in Fmu::<Artery1D>::outputs() {
        assert_eq!(fmu.get_der(n), 0.0, "{n} at the equilibrium");
    }
    let dt = 1e-4;
    let (names, der, fd) =
        derivative_and_centred_difference(fmu, &[("p_u", 95.0 * MMHG, 100.0 * MMHG), ("Q_d", 0.0, 200.0 * ML)], 0.02, dt);
    let scale: Vec<f64> = der.iter().zip(&fd).map(|(a, b)| a.abs().max(b.abs())).collect();
    let (w, which) = worst(&names, &der, &fd, &scale);
    eprintln!("Artery1D: derivatives {der:?}\n centred {fd:?}\n worst relative {w:e} ({which})");
    // measured 3.7e-3 (p_d)
    assert!(w < 1e-2, "{which}: {w:e}");
}

/// V_segment' is Q_u - Q_d exactly (the discrete mass balance), and each derivative is that of the
/// step just taken: a held input gives the BDF derivative of the solver's states.
#[test]
fn artery_volume_rate_is_the_net_inflow() {
    let mut fmu = Fmu::<Artery1D>::start(&[], &[("n_cells", 40)]);
    fmu.set("p_u", 100.0 * MMHG);
    fmu.set("Q_d", 5.0 * ML);
    for _ in 0..30 {
        fmu.step(1e-4);
    }
    assert_eq!(fmu.get_der("V_segment"), fmu.get("Q_u") - fmu.get("Q_d"));
    assert!(fmu.get_der("V_segment").abs() > 1e-7);
}

// ------------------------------------------------------------------ extrapolated inputs

/// Windkessel: one step of 0.2 s with p_d and Q_u on lines against 20000 steps of 1e-5 s with the
/// inputs held at the value of each short step's midpoint (a midpoint rule: error ~ (1e-5 s)^2
/// p_d'/tau ~ 1e-9 of P_c here). The same long step with the inputs held is 1e-2 off: the test
/// fails if the derivative is not used.
#[test]
fn windkessel_extrapolated_step_matches_short_held_steps() {
    let (p0, dp, q0, dq) = (85.0 * MMHG, 100.0 * MMHG, 50.0 * ML, -100.0 * ML);
    let h = 0.2;
    let names = ["P_c", "Q_p", "V_in", "p_u"];
    let scale = [1e4, 1e-4, 1e-5, 1e4];
    let run_long = |with_der: bool| {
        let mut f = Fmu::<Windkessel>::start(&[], &[]);
        f.set("p_d", p0);
        f.set("Q_u", q0);
        if with_der {
            f.set_der("p_d", dp);
            f.set_der("Q_u", dq);
        }
        f.step(h);
        if with_der {
            // the inputs hold their values at the end of the step, bit for bit
            assert_eq!(f.get("p_d"), p0 + dp * h);
            assert_eq!(f.get("Q_u"), q0 + dq * h);
            assert_eq!(f.get("Q_d"), (p0 + dp * h - f.get("P_c")) / f.get("R_c"));
        }
        f.all(&names)
    };
    let mut r = Fmu::<Windkessel>::start(&[], &[]);
    let n = 20_000;
    let hs = h / n as f64;
    for k in 0..n {
        let s = (k as f64 + 0.5) * hs;
        r.set("p_d", p0 + dp * s);
        r.set("Q_u", q0 + dq * s);
        r.step(hs);
    }
    let reference = r.all(&names);
    let (w, which) = worst(&names, &run_long(true), &reference, &scale);
    let (w_held, _) = worst(&names, &run_long(false), &reference, &scale);
    eprintln!("Windkessel extrapolated step: worst {w:e} ({which}); held: {w_held:e}");
    // measured 1.4e-10 (P_c); held 0.2
    assert!(w < 1e-8, "{which}: {w:e}");
    assert!(w_held > 1e3 * w.max(1e-9), "held {w_held:e}");
}

/// Circulation0D, coupled: one step of 10 ms (100 internal RK4 steps) with Q_u and p_d on lines
/// against 1000 steps of 1e-5 s with the inputs held at each short step's midpoint (midpoint rule:
/// error ~ (1e-5 s)^2 |u'| per unit sensitivity, ~1e-9 relative here; the RK4 error of both ~ 1e-12).
/// The same step with the inputs held is far off (the test fails without the derivatives).
#[test]
fn circulation_extrapolated_step_matches_short_held_steps() {
    let names = Fmu::<Circulation0D>::outputs();
    let settle = |f: &mut Fmu<Circulation0D>| {
        for _ in 0..120 {
            f.set("Q_u", f.get("Q_d"));
            f.set("p_d", f.get("p_u"));
            f.step(1e-3);
        }
    };
    let mut base = Fmu::<Circulation0D>::start(&[], &[]);
    settle(&mut base);
    let (q0, p0) = (base.get("Q_d"), base.get("p_u"));
    let (dq, dp) = (100.0 * ML, 500.0 * MMHG);
    let h = 0.01;
    let scale: Vec<f64> = names
        .iter()
        .map(|n| match *n {
            n if n.starts_with('p') => 1e4,
            n if n.starts_with('Q') => 1e-4,
            _ => 1e-4,
        })
        .collect();
    let run_long = |with_der: bool| {
        let mut f = Fmu::<Circulation0D>::start(&[], &[]);
        settle(&mut f);
        f.set("Q_u", q0);
        f.set("p_d", p0);
        if with_der {
            f.set_der("Q_u", dq);
            f.set_der("p_d", dp);
        }
        f.step(h);
        f.all(&names)
    };
    let mut r = base;
    let n = 1000;
    let hs = h / n as f64;
    for k in 0..n {
        let s = (k as f64 + 0.5) * hs;
        r.set("Q_u", q0 + dq * s);
        r.set("p_d", p0 + dp * s);
        r.step(hs);
    }
    let reference = r.all(&names);
    let (w, which) = worst(&names, &run_long(true), &reference, &scale);
    let (w_held, which_held) = worst(&names, &run_long(false), &reference, &scale);
    eprintln!("Circulation0D extrapolated step: worst {w:e} ({which}); held: {w_held:e} ({which_held})");
    // measured 7e-9 (Q_d); held 3e-2
    assert!(w < 1e-7, "{which}: {w:e}");
    assert!(w_held > 1e3 * w.max(1e-10), "held {w_held:e}");
}

/// Artery1D (n = 40): one step of 50 internal steps (5 ms) with p_u and Q_d on lines against 50
/// steps of dt_max with input_ramp = 0 and the inputs set to the lines' values at each step's end:
/// the extrapolated step applies exactly those values at its internal step ends, so the two agree
/// to the rounding of the internal times (measured ~1e-12). The same step with the inputs ramped
/// (input_ramp = 1 s: over the step) or held is far off.
#[test]
fn artery_extrapolated_step_matches_short_held_steps() {
    let names = Fmu::<Artery1D>::outputs();
    let dt = 1e-4;
    let k = 50;
    let h = k as f64 * dt;
    let (p0, dp, q0, dq) = (100.0 * MMHG, 400.0 * MMHG, 2.0 * ML, 1000.0 * ML);
    let prelude = |ramp: f64| {
        let mut f = Fmu::<Artery1D>::start(&[("input_ramp", ramp), ("p_u", 95.0 * MMHG)], &[("n_cells", 40)]);
        for i in 0..20 {
            f.set("p_u", (95.0 + 5.0 * (i + 1) as f64 / 20.0) * MMHG);
            f.set("Q_d", q0 * (i + 1) as f64 / 20.0);
            f.step(dt);
        }
        f
    };
    let mut r = prelude(0.0);
    for j in 0..k {
        let s = (j + 1) as f64 * dt;
        r.set("p_u", p0 + dp * s);
        r.set("Q_d", q0 + dq * s);
        r.step(dt);
    }
    let reference = r.all(&names);
    let scale: Vec<f64> = reference.iter().map(|v| v.abs().max(1e-9)).collect();
    let long = |ramp: f64, with_der: bool| {
        let mut f = prelude(ramp);
        if with_der {
            f.set_der("p_u", dp);
            f.set_der("Q_d", dq);
        }
        f.set("p_u", p0);
        f.set("Q_d", q0);
        f.step(h);
        if with_der {
            assert_eq!(f.get("p_u"), p0 + dp * h);
            assert_eq!(f.get("Q_d"), q0 + dq * h);
        }
        f.all(&names)
    };
    let (w, which) = worst(&names, &long(0.0, true), &reference, &scale);
    // the ramp setting does not matter to an input with a derivative
    let (w_ramp_set, _) = worst(&names, &long(1.0, true), &reference, &scale);
    let (w_held, which_held) = worst(&names, &long(0.0, false), &reference, &scale);
    let (w_ramped, _) = worst(&names, &long(1.0, false), &reference, &scale);
    eprintln!(
        "Artery1D extrapolated step: worst {w:e} ({which}); with input_ramp = 1: {w_ramp_set:e}; held: {w_held:e} ({which_held}); ramped: {w_ramped:e}"
    );
    // measured 1.3e-11 (u_mid); held and ramped 0.9
    assert!(w < 1e-9 && w_ramp_set < 1e-9, "{which}: {w:e}, {w_ramp_set:e}");
    assert!(w_held > 1e-4 && w_ramped > 1e-4, "held {w_held:e}, ramped {w_ramped:e}");
}

// ------------------------------------------------------------------ the paths without derivatives

/// A run that reads output derivatives at every step and sets only ignored (order 2) input
/// derivatives is bit for bit a run that never calls the new functions, for each FMU.
fn no_derivative_path_is_untouched<M: CoSimModel>(reals: &[(&str, f64)], ints: &[(&str, i32)], inputs: &[(&str, f64, f64)], h: f64) {
    let names = Fmu::<M>::outputs();
    let run = |probe: bool| {
        let mut f = Fmu::<M>::start(reals, ints);
        let mut rows = Vec::new();
        for k in 0..40 {
            for (n, u0, du) in inputs {
                f.set(n, u0 + du * k as f64 * h);
                if probe {
                    assert_eq!(f.set_der_status(n, 2, 1e3), fmi2Status_fmi2Warning);
                }
            }
            f.step(h);
            if probe {
                for n in &names {
                    assert!(f.get_der(n).is_finite());
                }
            }
            rows.push(f.all(&names).iter().map(|v| v.to_bits()).collect::<Vec<_>>());
        }
        rows
    };
    assert_eq!(run(false), run(true));
    assert!(log_contains("only first-order input derivatives are used"));
}

#[test]
fn no_derivative_paths_are_bit_for_bit_untouched() {
    no_derivative_path_is_untouched::<Windkessel>(&[], &[], &[("p_d", 85.0 * MMHG, 100.0 * MMHG)], 1e-3);
    no_derivative_path_is_untouched::<Circulation0D>(&[], &[], &[("p_d", 90.0 * MMHG, 200.0 * MMHG), ("Q_u", 1e-5, 1e-3)], 1e-3);
    no_derivative_path_is_untouched::<Artery1D>(&[], &[("n_cells", 40)], &[("p_u", 95.0 * MMHG, 500.0 * MMHG), ("Q_d", 0.0, 1e-3)], 1e-4);
}

/// The model-level entry points with zero slopes are the held paths, bit for bit.
#[test]
fn zero_slopes_are_the_held_paths_bit_for_bit() {
    use artery_cosim::artery::{Artery, ArteryParams};
    use artery_cosim::circulation::{Circulation, CirculationParams, LinearCoupling};
    let mut a = Circulation::new(CirculationParams::default()).unwrap();
    let mut b = a.clone();
    for _ in 0..300 {
        a.advance(1e-3, Some((1e-4, 90.0 * MMHG))).unwrap();
        b.advance_linear(1e-3, Some(LinearCoupling { q_u: 1e-4, dq_u: 0.0, p_d: 90.0 * MMHG, dp_d: 0.0 })).unwrap();
    }
    assert_eq!(a.state().map(f64::to_bits), b.state().map(f64::to_bits));
    assert_eq!(a.exchanged_volume().to_bits(), b.exchanged_volume().to_bits());
    let mut x = Artery::new(ArteryParams { n_cells: 40, input_ramp: 0.0, ..Default::default() }).unwrap();
    x.equilibrate(95.0 * MMHG, 0.0).unwrap();
    let mut y = x.clone();
    for i in 0..30 {
        let p = (95.0 + i as f64) * MMHG;
        x.advance(1e-3, p, 1e-6).unwrap();
        y.advance_extrapolated(1e-3, p, 1e-6, [Some(0.0), Some(0.0)]).unwrap();
    }
    assert_eq!(x.p().iter().map(|v| v.to_bits()).collect::<Vec<_>>(), y.p().iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    assert_eq!(x.q_u().to_bits(), y.q_u().to_bits());
}

// ------------------------------------------------------------------ FMU states

/// A derivative pending when the FMU state is saved is part of it: restoring the state (directly and
/// through a serialised buffer) and running on gives the same outputs and output derivatives, bit
/// for bit.
fn state_with_pending_derivative_continues<M: CoSimModel>(ints: &[(&str, i32)], input: &str, value: f64, der: f64, h: f64) {
    let mut f = Fmu::<M>::start(&[], ints);
    let names = Fmu::<M>::outputs();
    for _ in 0..5 {
        f.step(h);
    }
    f.set(input, value);
    f.set_der(input, der);
    let t = f.t;
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    unsafe { assert_eq!(e::get_fmu_state::<M>(f.c, &mut s), fmi2Status_fmi2OK) };
    let run = |f: &mut Fmu<M>| {
        let mut rows = Vec::new();
        for k in 0..6 {
            f.step(h);
            if k == 2 {
                f.set_der(input, -der);
            }
            let mut row: Vec<u64> = f.all(&names).iter().map(|v| v.to_bits()).collect();
            row.extend(names.iter().map(|n| f.get_der(n).to_bits()));
            row.push(f.get(input).to_bits());
            rows.push(row);
        }
        rows
    };
    let first = run(&mut f);
    unsafe {
        assert_eq!(e::set_fmu_state::<M>(f.c, s), fmi2Status_fmi2OK);
        f.t = t;
        assert_eq!(run(&mut f), first, "restored state");
        let mut size = 0usize;
        assert_eq!(e::serialized_fmu_state_size::<M>(f.c, s, &mut size), fmi2Status_fmi2OK);
        let mut buf = vec![0 as fmi2Byte; size];
        assert_eq!(e::serialize_fmu_state::<M>(f.c, s, buf.as_mut_ptr(), size), fmi2Status_fmi2OK);
        let g = Fmu::<M>::instantiate();
        let mut s2: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(e::deserialize_fmu_state::<M>(g.c, buf.as_ptr(), size, &mut s2), fmi2Status_fmi2OK);
        assert_eq!(e::set_fmu_state::<M>(g.c, s2), fmi2Status_fmi2OK);
        let mut g = g;
        g.t = t;
        assert_eq!(run(&mut g), first, "deserialised state in another instance");
        assert_eq!(e::free_fmu_state::<M>(g.c, &mut s2), fmi2Status_fmi2OK);
        assert_eq!(e::free_fmu_state::<M>(f.c, &mut s), fmi2Status_fmi2OK);
    }
    // the pending derivative mattered: without it the first step differs
    let mut plain = Fmu::<M>::start(&[], ints);
    for _ in 0..5 {
        plain.step(h);
    }
    plain.set(input, value);
    plain.step(h);
    let row: Vec<u64> = plain.all(&names).iter().map(|v| v.to_bits()).collect();
    assert_ne!(row, first[0][..names.len()].to_vec());
}

#[test]
fn fmu_state_with_a_pending_derivative_continues_bit_for_bit() {
    state_with_pending_derivative_continues::<Windkessel>(&[], "p_d", 90.0 * MMHG, 1e4, 1e-3);
    state_with_pending_derivative_continues::<Circulation0D>(&[], "p_d", 90.0 * MMHG, 1e4, 1e-3);
    state_with_pending_derivative_continues::<Artery1D>(&[("n_cells", 40)], "p_u", 96.0 * MMHG, 1e4, 1e-4);
}

// ------------------------------------------------------------------ errors

/// Wrong variable, wrong order, NaN, wrong state: fmi2Error (or fmi2Warning for an order above 1 of
/// an input), each message naming the function and the variable or the state.
fn errors_are_named<M: CoSimModel>(input: &str, output: &str, param: &str) {
    let f = Fmu::<M>::start(&[], &[]);
    let reset = |f: &Fmu<M>| unsafe {
        assert_eq!(e::reset::<M>(f.c), fmi2Status_fmi2OK);
        assert_eq!(e::setup_experiment::<M>(f.c, 0, 0.0, 0.0, 0, 0.0), fmi2Status_fmi2OK);
        assert_eq!(e::enter_initialization_mode::<M>(f.c), fmi2Status_fmi2OK);
        assert_eq!(e::exit_initialization_mode::<M>(f.c), fmi2Status_fmi2OK);
    };
    assert_eq!(f.set_der_status(output, 1, 1.0), fmi2Status_fmi2Error);
    assert!(log_contains(&format!(
        "fmi2SetRealInputDerivatives: variable {output} is a continuous output; only Real inputs take derivatives"
    )));
    reset(&f);
    assert_eq!(f.set_der_status(param, 1, 1.0), fmi2Status_fmi2Error);
    assert!(log_contains(&format!(
        "fmi2SetRealInputDerivatives: variable {param} is a fixed parameter; only Real inputs take derivatives"
    )));
    reset(&f);
    assert_eq!(f.set_der_status(input, 0, 1.0), fmi2Status_fmi2Error);
    assert!(log_contains(&format!("fmi2SetRealInputDerivatives: order 0 of the derivative of {input}: the order must be at least 1")));
    reset(&f);
    assert_eq!(f.set_der_status(input, 1, f64::NAN), fmi2Status_fmi2Error);
    assert!(log_contains(&format!("fmi2SetRealInputDerivatives: derivative of {input} is NaN; refused.")));
    reset(&f);
    assert_eq!(f.set_der_status(input, 1, f64::INFINITY), fmi2Status_fmi2Error);
    assert!(log_contains(&format!("fmi2SetRealInputDerivatives: derivative of {input} is inf; refused.")));
    reset(&f);
    assert_eq!(f.set_der_status(input, 3, 1.0), fmi2Status_fmi2Warning);
    assert!(log_contains(&format!(
        "fmi2SetRealInputDerivatives: ignored the derivative of {input} (order 3): only first-order input derivatives are used"
    )));
    // a refused element in a call changes nothing: the good one before it is not applied either
    let before = f.get_der(output);
    let vrs = [Fmu::<M>::vr(input), Fmu::<M>::vr(output)];
    let status = unsafe { e::set_real_input_derivatives::<M>(f.c, vrs.as_ptr(), 2, [1, 1].as_ptr(), [1e9, 1.0].as_ptr()) };
    assert_eq!(status, fmi2Status_fmi2Error);
    assert_eq!(f.get_der(output), before, "(read in state Error)");
    reset(&f);

    assert_eq!(f.get_der_status(input, 1).0, fmi2Status_fmi2Error);
    assert!(log_contains(&format!(
        "fmi2GetRealOutputDerivatives: variable {input} is a continuous input; only Real outputs have derivatives"
    )));
    reset(&f);
    assert_eq!(f.get_der_status(param, 1).0, fmi2Status_fmi2Error);
    assert!(log_contains(&format!("fmi2GetRealOutputDerivatives: variable {param} is a fixed parameter")));
    reset(&f);
    assert_eq!(f.get_der_status(output, 2).0, fmi2Status_fmi2Error);
    assert!(log_contains(&format!("fmi2GetRealOutputDerivatives: order 2 of the derivative of {output}: maxOutputDerivativeOrder is 1.")));
    reset(&f);
    assert_eq!(f.get_der_status(output, 0).0, fmi2Status_fmi2Error);
    reset(&f);
    unsafe {
        // wrong states: input derivatives after fmi2Terminate, output derivatives before initialisation
        assert_eq!(e::terminate::<M>(f.c), fmi2Status_fmi2OK);
        assert_eq!(f.get_der_status(output, 1).0, fmi2Status_fmi2OK, "allowed in Terminated, as fmi2GetReal");
        assert_eq!(f.set_der_status(input, 1, 1.0), fmi2Status_fmi2Error);
        assert!(log_contains(
            "fmi2SetRealInputDerivatives: Illegal call sequence: the instance is in state Terminated but this function is allowed only in Instantiated, InitializationMode, StepComplete."
        ));
        assert_eq!(e::reset::<M>(f.c), fmi2Status_fmi2OK);
        assert_eq!(f.get_der_status(output, 1).0, fmi2Status_fmi2Error);
        assert!(log_contains("fmi2GetRealOutputDerivatives: Illegal call sequence: the instance is in state Instantiated"));
        // allowed: input derivatives in Instantiated and InitializationMode, output derivatives once
        // in initialisation mode
        assert_eq!(e::reset::<M>(f.c), fmi2Status_fmi2OK);
        assert_eq!(f.set_der_status(input, 1, 1.0), fmi2Status_fmi2OK);
        assert_eq!(e::setup_experiment::<M>(f.c, 0, 0.0, 0.0, 0, 0.0), fmi2Status_fmi2OK);
        assert_eq!(e::enter_initialization_mode::<M>(f.c), fmi2Status_fmi2OK);
        assert_eq!(f.set_der_status(input, 1, 2.0), fmi2Status_fmi2OK);
        assert_eq!(f.get_der_status(output, 1).0, fmi2Status_fmi2OK);
    }
}

#[test]
fn errors_name_the_variable_the_order_and_the_state() {
    errors_are_named::<Windkessel>("p_d", "Q_d", "R_c");
    errors_are_named::<Circulation0D>("Q_u", "p_u", "R1");
    errors_are_named::<Artery1D>("Q_d", "p_d", "c0");
}

/// A derivative set in initialisation mode applies to the first step.
#[test]
fn a_derivative_set_in_initialisation_mode_applies_to_the_first_step() {
    let f = Fmu::<Windkessel>::instantiate();
    unsafe {
        assert_eq!(e::setup_experiment::<Windkessel>(f.c, 0, 0.0, 0.0, 0, 0.0), fmi2Status_fmi2OK);
        assert_eq!(e::enter_initialization_mode::<Windkessel>(f.c), fmi2Status_fmi2OK);
    }
    let p0 = f.get("p_d");
    f.set_der("p_d", 1000.0);
    // before the first step the output derivative uses the pending slope: Q_d' = (p_d' - P_c')/R_c
    let r_c = f.get("R_c");
    assert_eq!(f.get_der("Q_d"), (1000.0 - f.get_der("P_c")) / r_c);
    unsafe { assert_eq!(e::exit_initialization_mode::<Windkessel>(f.c), fmi2Status_fmi2OK) };
    let mut f = f;
    f.step(0.01);
    assert_eq!(f.get("p_d"), p0 + 1000.0 * 0.01);
    // the derivative is cleared: the next step holds the input
    f.step(0.01);
    assert_eq!(f.get("p_d"), p0 + 1000.0 * 0.01);
}
