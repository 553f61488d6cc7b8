//! The default coupled case in process (issue 14, docs/stability.md section 7): the Circulation0D
//! and Artery1D glue types through the `CoSimModel` trait, coupled as cosim couples them (Gauss-Seidel,
//! the 0D side first, or Jacobi), at the step dt = H = 2.5e-5 s where the scheme before issue 14 grew
//! into a limit cycle and the strong outlet rang at the start (Q_u 423/-236 ml/s in beat 0 at n = 200).
//! Measure: the largest change of p_mid from one beat to the next, relative to the beat's maximum.
use artery_cosim::fmi2::CoSimModel;
use artery_cosim::fmus::{Artery1D, Circulation0D};

const TC: f64 = 0.8;

fn vr<M: CoSimModel>(name: &str) -> u32 {
    M::info().variables.iter().find(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}")).value_reference
}

struct Run {
    /// per beat: beat-to-beat change of p_mid (relative), from beat 1 on
    change: Vec<f64>,
    /// per beat: (max, min) of Q_u in ml/s
    q_u: Vec<(f64, f64)>,
}

fn run(n: i32, h: f64, eta_w: f64, beats: usize, jacobi: bool) -> Run {
    let mut c = Circulation0D::new();
    let mut a = Artery1D::new();
    a.set_integer(vr::<Artery1D>("n_cells"), n).unwrap();
    a.set_real(vr::<Artery1D>("dt_max"), h).unwrap();
    a.set_real(vr::<Artery1D>("eta_w"), eta_w).unwrap();
    let (c_pu, c_qd, c_qu_in, c_pd_in) =
        (vr::<Circulation0D>("p_u"), vr::<Circulation0D>("Q_d"), vr::<Circulation0D>("Q_u"), vr::<Circulation0D>("p_d"));
    let (a_pu, a_qd, a_qu, a_pd, a_pmid) =
        (vr::<Artery1D>("p_u"), vr::<Artery1D>("Q_d"), vr::<Artery1D>("Q_u"), vr::<Artery1D>("p_d"), vr::<Artery1D>("p_mid"));
    // initialisation as cosim does it: the 0D side first, the segment equilibrated at its outputs
    c.initialize(0.0).unwrap();
    let (pu, qd) = (c.get_real(c_pu).unwrap(), c.get_real(c_qd).unwrap());
    a.set_real(a_pu, pu).unwrap();
    a.set_real(a_qd, qd).unwrap();
    a.initialize(0.0).unwrap();
    c.set_real(c_qu_in, a.get_real(a_qu).unwrap()).unwrap();
    c.set_real(c_pd_in, a.get_real(a_pd).unwrap()).unwrap();
    let per_beat = (TC / h).round() as usize;
    let mut prev: Vec<f64> = Vec::new();
    let mut out = Run { change: Vec::new(), q_u: Vec::new() };
    for b in 0..beats {
        let mut cur = Vec::with_capacity(per_beat);
        let (mut qmax, mut qmin) = (f64::MIN, f64::MAX);
        for k in 0..per_beat {
            let t = (b * per_beat + k) as f64 * h;
            c.do_step(t, h).unwrap();
            if jacobi {
                // the segment gets the 0D outputs of the start of the step
                a.do_step(t, h).unwrap();
                a.set_real(a_pu, c.get_real(c_pu).unwrap()).unwrap();
                a.set_real(a_qd, c.get_real(c_qd).unwrap()).unwrap();
            } else {
                a.set_real(a_pu, c.get_real(c_pu).unwrap()).unwrap();
                a.set_real(a_qd, c.get_real(c_qd).unwrap()).unwrap();
                a.do_step(t, h).unwrap_or_else(|e| panic!("beat {b}: {e:?}"));
            }
            c.set_real(c_qu_in, a.get_real(a_qu).unwrap()).unwrap();
            c.set_real(c_pd_in, a.get_real(a_pd).unwrap()).unwrap();
            let q = a.get_real(a_qu).unwrap() * 1e6;
            qmax = qmax.max(q);
            qmin = qmin.min(q);
            cur.push(a.get_real(a_pmid).unwrap());
        }
        if !prev.is_empty() {
            let pmax = cur.iter().cloned().fold(f64::MIN, f64::max);
            let d = cur.iter().zip(&prev).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            out.change.push(d / pmax);
        }
        out.q_u.push((qmax, qmin));
        prev = cur;
    }
    eprintln!(
        "n = {n}, dt = H = {h:e} s, eta_w = {eta_w:e} s{}: Q_u beat 0 {:.1}/{:.1} ml/s; beat-to-beat change of p_mid from beat 1: {}",
        if jacobi { ", Jacobi" } else { "" },
        out.q_u[0].0,
        out.q_u[0].1,
        out.change.iter().map(|v| format!("{v:.2e}")).collect::<Vec<_>>().join(" ")
    );
    out
}

/// Elastic wall at dt = 2.5e-5 s: no start ringing, and the beat-to-beat change decays.
#[test]
fn elastic_wall_at_small_step_decays() {
    let r = run(50, 2.5e-5, 0.0, 14, false);
    let (qmax, qmin) = r.q_u[0];
    assert!(qmax < 200.0 && qmin > 30.0, "start ringing: Q_u {qmax}/{qmin} ml/s in beat 0");
    let c = &r.change;
    assert!(c[c.len() - 1] < 0.03 * c[1], "beat-to-beat change does not decay: {c:?}");
    assert!(c[c.len() - 1] < 2e-4, "beat-to-beat change {c:?}");
}

/// The same with Jacobi coupling (both FMUs from the values of the start of the step).
#[test]
fn elastic_wall_at_small_step_decays_jacobi() {
    let r = run(50, 2.5e-5, 0.0, 5, true);
    let c = &r.change;
    assert!(c[c.len() - 1] < 0.2 * c[0], "beat-to-beat change does not decay: {c:?}");
}

/// A physiological Kelvin-Voigt wall (eta_w = 1e-3 s) does not destabilise it (the scheme before
/// issue 14 rang at +-10 mmHg at this step).
#[test]
fn wall_viscosity_does_not_destabilise() {
    let r = run(50, 2.5e-5, 1e-3, 14, false);
    let c = &r.change;
    assert!(c[c.len() - 1] < 1e-3 * c[1], "beat-to-beat change does not decay: {c:?}");
    assert!(c[c.len() - 1] < 1e-5, "beat-to-beat change {c:?}");
}

/// eta_w = 1e-3 and 3e-3 s (measured Kelvin-Voigt times are 1-3 ms) at dt = 1e-4 and 2.5e-5 s:
/// periodic, the same state at both steps.
#[test]
fn physiological_wall_viscosity_is_periodic_at_both_steps() {
    for eta_w in [1e-3, 3e-3] {
        let coarse = run(50, 1e-4, eta_w, 14, false);
        let fine = run(50, 2.5e-5, eta_w, 14, false);
        for r in [&coarse, &fine] {
            let c = &r.change;
            assert!(c[c.len() - 1] < 1e-5 && c[c.len() - 1] < 1e-3 * c[1], "eta_w = {eta_w}: beat-to-beat change {c:?}");
        }
        let (a, b) = (coarse.q_u[coarse.q_u.len() - 1], fine.q_u[fine.q_u.len() - 1]);
        assert!(
            (a.0 - b.0).abs() < 1e-2 * a.0 && (a.1 - b.1).abs() < 2e-2 * a.1,
            "eta_w = {eta_w}: last beat Q_u max/min {a:?} vs {b:?} ml/s"
        );
    }
}
