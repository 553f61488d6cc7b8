//! Benchmark of the 1D arterial segment alone: cost of one internal step, Newton iterations per step
//! and the real-time factor (simulated seconds per wall-clock second, one core) for
//! n = 100 ... 1600 at dt = 1e-4 s. Driven by a physiological-looking inlet pressure pulse
//! (80 + 40 sin^2 mmHg during 0.3 s of every 0.8 s) and a resistive outlet Q_d = p_d / R_out.
//!
//! Besides the wall-clock time a step, the table gives the thread's on-CPU time a step (from
//! /proc/thread-self/schedstat, where available): on a shared machine the wall clock also counts the
//! time the thread waited for a core, the CPU time does not. "best block" is the least wall time a
//! step over blocks of 100 steps (robust to the other processes; for comparing builds).
//!
//! After the table, a breakdown per phase of one step at n = 800: the phases of a Newton correction
//! (residual-only assembly, assembly with the Jacobian, block factorisation, the solve with kept
//! factors) are timed alone on the state of the end of the run, repeated; weighted with the measured
//! corrections and factorisations a step they give the Newton part of a step; the rest of the step
//! (history and predictor, unit conversions, inlet flux, Newton's vector updates) is the remainder.
//!
//! Run: `cargo bench --bench artery_step` (optional arguments: simulated seconds per case, default 0.8;
//! `n=800` or `n=100,800` to run only those grids; the breakdown is for n = 800 or else the largest
//! grid run; `nobreakdown` to skip it, e.g. to profile the stepping alone).
use artery_cosim::artery::discrete::{self, Grid, Mid, Mode};
use artery_cosim::artery::numerics::{BlockTridiag, bdf_coefficients};
use artery_cosim::artery::physics::{self, Material};
use artery_cosim::artery::{Artery, ArteryParams};
use nalgebra::Vector4;
use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// The system allocator, counting allocations: the stepping should not allocate (column "allocs").
struct Counting;
static ALLOCS: AtomicU64 = AtomicU64::new(0);
// SAFETY: forwards to the system allocator unchanged; only counts the calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's contract for `alloc` is passed on as it is.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract for `dealloc` is passed on as it is.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's contract for `realloc` is passed on as it is.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

use artery_cosim::units::MMHG;

mod support;
use support::cpu_ns;

fn p_inlet(t: f64) -> f64 {
    let tc = t % 0.8;
    let pulse = if tc < 0.3 { (std::f64::consts::PI * tc / 0.3).sin().powi(2) } else { 0.0 };
    (80.0 + 40.0 * pulse) * MMHG
}

/// Time (us) of one call of `f`: the least mean over 40 rounds of `reps` calls. The least round is
/// the one in which no other process took the core (this machine is shared; its per-thread CPU
/// time is counted in scheduler ticks, too coarse for rounds of a millisecond).
fn time_us(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..40 {
        let t0 = Instant::now();
        for _ in 0..reps {
            f();
        }
        best = best.min(t0.elapsed().as_secs_f64() * 1e6 / reps as f64);
    }
    best
}

/// The solver's grid for `pr`, as `Artery` builds it (src/artery/mod.rs, build_work).
fn grid(pr: &ArteryParams) -> Grid {
    let sc = pr.scales();
    let n = pr.n_cells;
    let dx = pr.length / n as f64 / sc.length;
    let delta = pr.stent_delta();
    let (xs, sg) = (pr.x_star / sc.length, pr.sigma / sc.length);
    Grid {
        n,
        dx,
        c_mid: (0..n).map(|j| physics::stent_profile((j as f64 + 0.5) * dx, delta, xs, sg)).collect(),
        c_end: [physics::stent_profile(0.0, delta, xs, sg), physics::stent_profile(n as f64 * dx, delta, xs, sg)],
        mu: pr.mu / (pr.rho * sc.velocity * sc.length),
        l_star: pr.l_star / sc.length,
        mat: Material { c1: pr.c1, c2: pr.c2, c3: pr.c3 },
        eta_w: pr.eta_w / sc.time,
        zc: pr.reference_impedance(),
        wall: artery_cosim::artery::discrete::Wall::Membrane,
        fric: 8.0,
        alpha: 1.0,
    }
}

/// One case's end state and its counters a step, for the breakdown.
struct Case {
    params: ArteryParams,
    /// the last two accepted states (SI; u, p, R, S) and the inputs of the last step
    prev: [Vec<f64>; 4],
    last: [Vec<f64>; 4],
    p_u: f64,
    q_d: f64,
    evals_per_step: f64,
    jacs_per_step: f64,
    wall_per_step: f64,
    cpu_per_step: f64,
}

fn state(a: &Artery) -> [Vec<f64>; 4] {
    [a.u().to_vec(), a.p().to_vec(), a.r().to_vec(), a.s().to_vec()]
}

/// Times the phases of a Newton correction on the state of `c` and prints them, scaled to a step.
fn breakdown(c: &Case) {
    let pr = &c.params;
    let sc = pr.scales();
    let g = grid(pr);
    let n = g.n;
    let nd =
        |s: &[Vec<f64>; 4], i: usize| Vector4::new(s[0][i] / sc.velocity, s[1][i] / sc.pressure, s[2][i] / sc.length, s[3][i] / sc.length);
    let y: Vec<Vector4<f64>> = (0..=n).map(|i| nd(&c.last, i)).collect();
    let ym: Vec<Vector4<f64>> = (0..=n).map(|i| nd(&c.prev, i)).collect();
    // a BDF2 step of dt_max after a step of dt_max (omega = 1), history from the last two states
    let (a0, a1, a2) = bdf_coefficients(Some(1.0));
    let hist_u: Vec<f64> = (0..=n).map(|i| a1 * y[i][0] + a2 * ym[i][0]).collect();
    let hist_a: Vec<f64> = (0..=n).map(|i| a1 * y[i][2] * y[i][2] + a2 * ym[i][2] * ym[i][2]).collect();
    let mode = Mode::Dynamic {
        h: pr.dt_max / sc.time,
        a0,
        hist_u: &hist_u,
        hist_a: &hist_a,
        p_u: c.p_u / sc.pressure,
        q_d: c.q_d / sc.flow,
        q_u: None,
        wk: None,
    };
    let mut sys = BlockTridiag::new(n + 1);
    let mut mids: Vec<Mid> = Vec::with_capacity(n);
    let reps = (40_000 / n).max(5);
    let res_us = time_us(reps, || {
        discrete::assemble(&g, mode, black_box(&y), &mut sys, &mut mids, false).unwrap();
    });
    let jac_us = time_us(reps, || {
        discrete::assemble(&g, mode, black_box(&y), &mut sys, &mut mids, true).unwrap();
    });
    // factor works in place: time (copy + factor) and the copy alone
    let jac = sys.clone();
    let mut work = jac.clone();
    let cf_us = time_us(reps, || {
        work.clone_from(&jac);
        assert!(work.factor());
    });
    let cp_us = time_us(reps, || {
        work.clone_from(black_box(&jac));
    });
    work.clone_from(&jac);
    assert!(work.factor());
    let rhs = jac.rhs.clone();
    let mut b = rhs.clone();
    let sol_us = time_us(reps, || {
        b.copy_from_slice(black_box(&rhs));
        assert!(work.solve_factored(&mut b));
    });
    let fac_us = cf_us - cp_us;
    // the kept-Jacobian correction as the Newton solver does it: the residual assembly with the
    // forward sweep fused into it, then the backward sweep
    let fused_us = time_us(reps, || {
        discrete::assemble_residual_forward(&g, mode, black_box(&y), &mut work, &mut mids).unwrap();
    });
    discrete::assemble_residual_forward(&g, mode, &y, &mut work, &mut mids).unwrap();
    let swept = work.rhs.clone();
    let back_us = time_us(reps, || {
        b.copy_from_slice(black_box(&swept));
        assert!(work.back_substitute(&mut b).is_some());
    });
    let copy_us = time_us(reps, || {
        b.copy_from_slice(black_box(&swept));
    });
    let (sol_us, back_us) = (sol_us - copy_us, back_us - copy_us);
    let (e, j) = (c.evals_per_step, c.jacs_per_step);
    println!();
    println!(
        "breakdown a step at n = {n} ({e:.2} corrections, {j:.4} factorisations a step; each phase alone, least of 40 rounds of {reps} calls):"
    );
    println!("{:<44} {:>10} {:>10} {:>10}", "phase", "us a call", "us/step", "% of step");
    // the step's time: CPU time if known (the wall clock counts waiting for a core, too)
    let step = if c.cpu_per_step.is_finite() { c.cpu_per_step } else { c.wall_per_step };
    // (name, us a call, calls a step; None: a reference, not part of the step's sum)
    let rows = [
        ("residual-only assembly alone (reference)", res_us, None),
        ("full solve with kept factors (reference)", sol_us, None),
        ("residual assembly + forward sweep (fused)", fused_us, Some(e)),
        ("backward sweep", back_us, Some(e)),
        ("Jacobian assembly, extra over residual", jac_us - res_us, Some(j)),
        ("block factorisation", fac_us, Some(j)),
    ];
    let mut sum = 0.0;
    for (name, t, per) in rows {
        match per {
            Some(per) => {
                sum += t * per;
                println!("{name:<44} {t:>10.2} {:>10.2} {:>9.1}%", t * per, 100.0 * t * per / step);
            }
            None => println!("{name:<44} {t:>10.2}"),
        }
    }
    let rest = step - sum;
    println!("{:<44} {:>10} {rest:>10.2} {:>9.1}%", "rest (driver, predictor, Newton vectors)", "", 100.0 * rest / step);
    println!("{:<44} {:>10} {step:>10.2} {:>9.1}%", "step (CPU time, from the table)", "", 100.0);
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let t_end: f64 = args.iter().find_map(|a| a.parse().ok()).unwrap_or(0.8);
    let ns: Vec<usize> = args
        .iter()
        .find_map(|a| a.strip_prefix("n="))
        .map(|l| l.split(',').map(|v| v.parse().expect("n=<list of grid sizes>")).collect())
        .unwrap_or_else(|| vec![100, 200, 400, 800, 1600]);
    let r_out = 90.0 * MMHG / 8.3e-5; // Pa s / m^3: 90 mmHg mean at about 5 l/min
    let dt = 1e-4;
    println!(
        "artery_step: dt = {dt} s, simulated {t_end} s per case, inlet 80 + 40 sin^2 mmHg (0.3 s of 0.8 s), Q_d = p_d/R_out, R_out = {r_out:.3e} Pa s/m^3"
    );
    println!(
        "{:>6} {:>10} {:>12} {:>12} {:>11} {:>10} {:>10} {:>9} {:>12} {:>12} {:>7}",
        "n", "steps", "us/step", "CPU us/step", "best block", "us/step/n", "Newton/st", "Jac/step", "real-time x", "R_mid max mm", "allocs"
    );
    let mut cases = Vec::new();
    for &n in &ns {
        let params = ArteryParams { n_cells: n, dt_max: dt, ..ArteryParams::default() };
        let mut a = Artery::new(params.clone()).expect("parameters");
        a.equilibrate(p_inlet(0.0), p_inlet(0.0) / r_out).expect("equilibrate");
        let s0 = a.stats();
        let steps = (t_end / dt).round() as usize;
        let mut rmax: f64 = 0.0;
        let mut prev = state(&a);
        let (mut p_u, mut q_d) = (0.0, 0.0);
        let c0 = cpu_ns();
        let allocs0 = ALLOCS.load(Ordering::Relaxed);
        let start = Instant::now();
        // the least wall time a step over blocks of BLOCK steps: the blocks no other process
        // interrupted (for comparing builds on a busy machine; the cheapest phase of the pulse)
        const BLOCK: usize = 100;
        let mut best_block = f64::INFINITY;
        let mut block_start = Instant::now();
        for k in 0..steps {
            if k % BLOCK == 0 && k > 0 {
                best_block = best_block.min(block_start.elapsed().as_secs_f64() * 1e6 / BLOCK as f64);
                block_start = Instant::now();
            }
            let t = (k + 1) as f64 * dt;
            q_d = a.p_d() / r_out;
            p_u = p_inlet(t);
            if k + 1 == steps {
                prev = state(&a);
            }
            if let Err(e) = a.advance(dt, p_u, q_d) {
                println!("n = {n}: {e}");
                break;
            }
            rmax = rmax.max(a.r_mid());
        }
        let wall = start.elapsed().as_secs_f64();
        // the allocations of the stepping (the two state copies of the last step for the breakdown,
        // 8 vectors, included)
        let allocs = ALLOCS.load(Ordering::Relaxed) - allocs0;
        let cpu = match (c0, cpu_ns()) {
            (Some(x), Some(y)) => (y - x) as f64 * 1e-9,
            _ => f64::NAN,
        };
        let st = a.stats();
        let nsteps = (st.steps - s0.steps) as f64;
        let us = wall / nsteps * 1e6;
        let evals = (st.newton_iterations - s0.newton_iterations) as f64 / nsteps;
        let jacs = (st.jacobians - s0.jacobians) as f64 / nsteps;
        println!(
            "{:>6} {:>10} {:>12.1} {:>12.1} {:>11.1} {:>10.3} {:>10.2} {:>9.3} {:>12.2} {:>12.4} {:>7}",
            n,
            nsteps,
            us,
            cpu / nsteps * 1e6,
            best_block,
            us / n as f64,
            evals,
            jacs,
            a.time() / wall,
            rmax * 1e3,
            allocs
        );
        cases.push(Case {
            params,
            prev,
            last: state(&a),
            p_u,
            q_d,
            evals_per_step: evals,
            jacs_per_step: jacs,
            wall_per_step: us,
            cpu_per_step: cpu / nsteps * 1e6,
        });
    }
    if args.iter().any(|a| a == "nobreakdown") {
        return;
    }
    // the breakdown at n = 800 if it was run, else at the largest grid run
    if let Some(c) = cases.iter().find(|c| c.params.n_cells == 800).or_else(|| cases.iter().max_by_key(|c| c.params.n_cells)) {
        breakdown(c);
    }
}
