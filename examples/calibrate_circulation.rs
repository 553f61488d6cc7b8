//! Calibration and report of the default circulation parameters.
//!
//! ```text
//! cargo run --release --example calibrate_circulation            # report the defaults
//! cargo run --release --example calibrate_circulation -- --fit 400          # re-fit all free parameters
//! cargo run --release --example calibrate_circulation -- --fit 200 R3 x5(0) # re-fit only these
//! cargo run --release --example calibrate_circulation -- --csv beat.csv   # one steady beat as CSV
//! cargo run --release --example calibrate_circulation -- --set t_s=0.3    # report a variant
//! ```
//!
//! The report runs the standalone model from the default x0 to periodic steady state, prints the
//! beat metrics against the targets of ../shared/DESIGN.md section 3, the valve timings, and the periodic
//! state at a beat start (the default x0 is that state). `--fit` minimises a weighted least-squares
//! distance to the targets over a few free parameters (Nelder-Mead on their logarithms) starting
//! from the defaults, and prints the fitted values to be copied into `CirculationParams::default`.

use artery_cosim::circulation::*;

/// Runs to periodic steady state: returns the number of beats after which the relative change of
/// the beat-start state over one beat fell below `tol` (or `max_beats`).
fn to_steady_state(c: &mut Circulation, tol: f64, max_beats: usize) -> (usize, f64) {
    let mut change = f64::INFINITY;
    for beat in 1..=max_beats {
        let before = *c.state();
        c.advance(c.params().t_c, None).expect("steady-state run failed");
        change = relative_change(&before, c.state());
        if change < tol {
            return (beat, change);
        }
    }
    (max_beats, change)
}

/// max_i |a_i - b_i| / scale_i, with the scale of each state's kind (pressures, flows, volumes).
fn relative_change(a: &[f64; 12], b: &[f64; 12]) -> f64 {
    let scale = [
        100.0 * MMHG,
        100.0 * ML,
        100.0 * MMHG,
        100.0 * ML,
        100.0 * MMHG,
        100.0 * ML,
        100.0 * MMHG,
        100.0 * ML,
        100.0 * MMHG,
        100.0 * ML,
        100.0 * MMHG,
        100.0 * ML,
    ];
    (0..12).map(|i| (a[i] - b[i]).abs() / scale[i]).fold(0.0, f64::max)
}

/// Valve opening and closing times within the beat starting at the current time, sampled at 0.1 ms.
fn valve_timings(c: &mut Circulation) -> Vec<(f64, usize, bool)> {
    let t0 = c.time();
    let mut prev = c.valves_open();
    let mut out = Vec::new();
    let n = (c.params().t_c / 1e-4).round() as usize;
    for _ in 0..n {
        c.advance(1e-4, None).unwrap();
        let v = c.valves_open();
        for i in 0..4 {
            if v[i] != prev[i] {
                out.push((c.time() - t0, i, v[i]));
            }
        }
        prev = v;
    }
    out
}

struct Target {
    name: &'static str,
    value: f64,
    tol: f64,
    get: fn(&BeatMetrics) -> f64,
}

fn targets() -> Vec<Target> {
    vec![
        Target { name: "p_ao systolic (x1), mmHg", value: 120.0, tol: 1.5, get: |m| m.p_ao_sys },
        Target { name: "p_ao diastolic (x1), mmHg", value: 80.0, tol: 1.5, get: |m| m.p_ao_dia },
        Target { name: "p_ao mean (x1), mmHg", value: 97.0, tol: 1.0, get: |m| m.p_ao_mean },
        Target { name: "p_u mean (x3), mmHg", value: 95.0, tol: 1.5, get: |m| m.p_u_mean },
        Target { name: "p_u systolic (x3), mmHg", value: 119.0, tol: 2.0, get: |m| m.p_u_sys },
        Target { name: "p_u diastolic (x3), mmHg", value: 79.0, tol: 2.0, get: |m| m.p_u_dia },
        Target { name: "cardiac output, l/min", value: 5.5, tol: 0.1, get: |m| m.co },
        Target { name: "LV EDV, ml", value: 125.0, tol: 3.0, get: |m| m.edv },
        Target { name: "LV EF", value: 0.60, tol: 0.015, get: |m| m.ef },
        Target { name: "PA systolic, mmHg", value: 25.0, tol: 1.0, get: |m| m.p_pa_sys },
        Target { name: "PA diastolic, mmHg", value: 10.0, tol: 1.0, get: |m| m.p_pa_dia },
        Target { name: "systemic venous mean, mmHg", value: 4.0, tol: 0.5, get: |m| m.p_sv_mean },
        Target { name: "pulmonary venous mean, mmHg", value: 8.0, tol: 1.0, get: |m| m.p_pv_mean },
        Target { name: "RV EDV, ml", value: 135.0, tol: 10.0, get: |m| m.rv_edv },
        Target { name: "peak aortic flow, ml/s", value: 500.0, tol: 150.0, get: |m| m.q_ao_max },
        Target { name: "ejection duration, s", value: 0.27, tol: 0.05, get: |m| m.ejection_time },
    ]
}

/// Steady-state metrics of a parameter set (None if it fails).
fn steady_metrics(p: &CirculationParams, beats: usize) -> Option<BeatMetrics> {
    let mut c = Circulation::new(p.clone()).ok()?;
    for _ in 0..beats {
        c.advance(p.t_c, None).ok()?;
    }
    measure_beat(&mut c, 800).ok().map(|(m, _)| m)
}

fn cost(p: &CirculationParams) -> f64 {
    match steady_metrics(p, 40) {
        Some(m) => targets().iter().map(|t| (((t.get)(&m) - t.value) / t.tol).powi(2)).sum(),
        None => 1e12,
    }
}

type Free = (&'static str, fn(&mut CirculationParams) -> &mut f64, f64);

/// Free parameters of the fit, with their display-unit factor.
fn free_parameters() -> Vec<Free> {
    vec![
        ("R3 [mmHg s/ml]", |p| &mut p.r3, MMHG_S_PER_ML),
        ("C1 [ml/mmHg]", |p| &mut p.c1, ML_PER_MMHG),
        ("C2 [ml/mmHg]", |p| &mut p.c2, ML_PER_MMHG),
        ("R_l [mmHg s/ml]", |p| &mut p.r_l, MMHG_S_PER_ML),
        ("Es_l [mmHg/ml]", |p| &mut p.es_l, MMHG_PER_ML),
        ("Ed_l [mmHg/ml]", |p| &mut p.ed_l, MMHG_PER_ML),
        ("t_s [s]", |p| &mut p.t_s, 1.0),
        ("Es_r [mmHg/ml]", |p| &mut p.es_r, MMHG_PER_ML),
        ("Ed_r [mmHg/ml]", |p| &mut p.ed_r, MMHG_PER_ML),
        ("C4 [ml/mmHg]", |p| &mut p.c4, ML_PER_MMHG),
        ("R6 [mmHg s/ml]", |p| &mut p.r6, MMHG_S_PER_ML),
        ("L1 [mmHg s^2/ml]", |p| &mut p.l1, MMHG_S2_PER_ML),
        ("R2 [mmHg s/ml]", |p| &mut p.r2, MMHG_S_PER_ML),
        ("R1 [mmHg s/ml]", |p| &mut p.r1, MMHG_S_PER_ML),
        ("L2 [mmHg s^2/ml]", |p| &mut p.l2, MMHG_S2_PER_ML),
        // The stressed volume, through the initial venous pressure x5.
        ("x5(0) [mmHg]", |p| &mut p.x0[4], MMHG),
    ]
}

fn apply(base: &CirculationParams, free: &[Free], logs: &[f64]) -> CirculationParams {
    let mut p = base.clone();
    for (f, l) in free.iter().zip(logs) {
        *(f.1)(&mut p) = l.exp();
    }
    p
}

/// Plain Nelder-Mead on `f` from `x0` with initial simplex steps `step`.
fn nelder_mead(f: impl Fn(&[f64]) -> f64, x0: &[f64], step: f64, iters: usize) -> Vec<f64> {
    let n = x0.len();
    let mut simplex: Vec<(Vec<f64>, f64)> = (0..=n)
        .map(|i| {
            let mut x = x0.to_vec();
            if i > 0 {
                x[i - 1] += step;
            }
            let v = f(&x);
            (x, v)
        })
        .collect();
    for it in 0..iters {
        simplex.sort_by(|a, b| a.1.partial_cmp(&b.1).unwrap());
        if it % 50 == 0 {
            eprintln!("iteration {it}: cost {:.4}", simplex[0].1);
        }
        let centroid: Vec<f64> = (0..n).map(|j| simplex[..n].iter().map(|s| s.0[j]).sum::<f64>() / n as f64).collect();
        let along = |t: f64| -> Vec<f64> { (0..n).map(|j| centroid[j] + t * (simplex[n].0[j] - centroid[j])).collect() };
        let xr = along(-1.0);
        let fr = f(&xr);
        if fr < simplex[0].1 {
            let xe = along(-2.0);
            let fe = f(&xe);
            simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (xr, fr);
        } else {
            let xc = if fr < simplex[n].1 { along(-0.5) } else { along(0.5) };
            let fc = f(&xc);
            if fc < fr.min(simplex[n].1) {
                simplex[n] = (xc, fc);
            } else {
                let best = simplex[0].0.clone();
                for s in simplex.iter_mut().skip(1) {
                    s.0 = (0..n).map(|j| best[j] + 0.5 * (s.0[j] - best[j])).collect();
                    s.1 = f(&s.0);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.partial_cmp(&b.1).unwrap());
    simplex[0].0.clone()
}

fn report(p: &CirculationParams) {
    let mut c = Circulation::new(p.clone()).expect("default parameters refused");
    println!("V_total = {:.6} ml (stressed volume of the default x0)", c.v_total() / ML);
    let (beats, change) = to_steady_state(&mut c, 1e-9, 500);
    println!(
        "periodic steady state from the default x0: beat-to-beat relative state change {change:.2e} \
         after {beats} beats"
    );
    let mut cold = Circulation::new(p.clone()).unwrap();
    let v = cold.v_total();
    let mut x = [0.0; 12];
    x[5] = p.v0_r;
    x[11] = p.v0_l;
    x[4] = (v - p.v0_r - p.v0_l) / p.c3;
    cold.set_state(x).unwrap();
    let (cold_beats, cold_change) = to_steady_state(&mut cold, 1e-9, 500);
    println!(
        "from a cold start (all stressed volume in the veins): change {cold_change:.2e} after \
         {cold_beats} beats"
    );
    let start = *c.state();
    let t_start = c.time();
    let timings = valve_timings(&mut c);
    let (m, _) = measure_beat(&mut c, 8000).unwrap();
    println!("\nsteady beat metrics (beat starting at t = {t_start:.1} s, 8000 samples):");
    for t in targets() {
        println!("  {:32} {:10.3}   (target {} +- {})", t.name, (t.get)(&m), t.value, t.tol);
    }
    println!("  full: {m:#?}");
    println!("\nvalve events within the beat (t' in s, 0.1 ms resolution):");
    for (t, i, open) in timings {
        println!("  t' = {t:.4}  {} {}", VALVE_NAMES[i], if open { "opens" } else { "closes" });
    }
    println!("\nperiodic state at the beat start (display units, paste into x0):");
    let unit = [MMHG, ML, MMHG, ML, MMHG, ML, MMHG, ML, MMHG, ML, MMHG, ML];
    let uname = ["MMHG", "ML", "MMHG", "ML", "MMHG", "ML", "MMHG", "ML", "MMHG", "ML", "MMHG", "ML"];
    for i in 0..12 {
        println!("    {:.10} * {},  // {} {}", start[i] / unit[i], uname[i], STATE_NAMES[i], STATE_DESCRIPTIONS[i]);
    }
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut base = CirculationParams::default();
    // `--set NAME=VALUE` (display units: mmHg, ml, s; any number of them, before the mode) changes
    // a parameter of the reported set, e.g. `--set t_s=0.3`.
    while args.first().map(String::as_str) == Some("--set") {
        let spec = args.get(1).expect("--set needs NAME=VALUE").clone();
        let (name, value) = spec.split_once('=').expect("--set needs NAME=VALUE");
        let value: f64 = value.parse().expect("--set: not a number");
        let unit = match name.as_bytes()[0] {
            b'R' => MMHG_S_PER_ML,
            b'C' => ML_PER_MMHG,
            b'L' => MMHG_S2_PER_ML,
            b'E' => MMHG_PER_ML,
            b'U' => MMHG,
            b'V' => ML,
            _ => 1.0,
        };
        base.set(name, value * unit).expect("--set: unknown parameter");
        args.drain(..2);
    }
    if args.first().map(String::as_str) == Some("--fit") {
        // `--fit ITERS NAME...` restricts the fit to the named parameters (prefix of the label).
        let names: Vec<&String> = args.iter().skip(2).collect();
        let free: Vec<Free> = free_parameters()
            .into_iter()
            .filter(|f| names.is_empty() || names.iter().any(|n| f.0.split(' ').next() == Some(n.as_str())))
            .collect();
        let mut b = base.clone();
        let x0: Vec<f64> = free.iter().map(|f| (*(f.1)(&mut b)).ln()).collect();
        let iters = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(400);
        let best = nelder_mead(|l| cost(&apply(&base, &free, l)), &x0, 0.1, iters);
        let p = apply(&base, &free, &best);
        println!("fitted (cost {:.4}):", cost(&p));
        for (f, l) in free.iter().zip(&best) {
            println!("  {:18} {:.6}", f.0, l.exp() / f.2);
        }
        report(&p);
    } else if args.first().map(String::as_str) == Some("--csv") {
        let path = args.get(1).expect("--csv needs a file name");
        let mut c = Circulation::new(base).unwrap();
        to_steady_state(&mut c, 1e-9, 500);
        let (_, samples) = measure_beat(&mut c, 800).unwrap();
        let mut out = String::from("t,p_ao_mmHg,p_u_mmHg,p_lv_mmHg,V_lv_ml,p_rv_mmHg,V_rv_ml,p_pa_mmHg,p_sv_mmHg,p_pv_mmHg,Q_ao_ml_s\n");
        let t0 = samples[0].t;
        for s in samples {
            out += &format!(
                "{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}\n",
                s.t - t0,
                s.p_ao / MMHG,
                s.p_u / MMHG,
                s.p_lv / MMHG,
                s.v_lv / ML,
                s.p_rv / MMHG,
                s.v_rv / ML,
                s.p_pa / MMHG,
                s.p_sv / MMHG,
                s.p_pv / MMHG,
                s.q_ao / ML
            );
        }
        std::fs::write(path, out).unwrap();
    } else {
        report(&base);
    }
}
