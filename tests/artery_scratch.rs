use artery_cosim::artery::{Artery, ArteryParams};
const MMHG: f64 = 133.322;
fn smooth_run(n: usize, dt: f64, stride: usize) -> Vec<[f64; 4]> {
    let params = ArteryParams { n_cells: n, dt_max: dt, ..Default::default() };
    let p0 = 75.0 * MMHG;
    let mut a = Artery::new(params).unwrap();
    a.equilibrate(p0, 0.0).unwrap();
    let steps = (0.03 / dt).round() as usize;
    for k in 1..=steps { let t = k as f64 * dt; let pin = p0 + 10.0 * MMHG * (-((t - 0.015) / 0.005).powi(2)).exp(); a.advance(dt, pin, 0.0).unwrap(); }
    (0..=n).step_by(stride).map(|i| [a.r()[i], a.u()[i], a.p()[i], a.s()[i]]).collect()
}
#[test]
fn probe() {
    let s: Vec<_> = [200usize, 400, 800].iter().map(|&n| smooth_run(n, 1e-5, n / 100)).collect();
    for i in (0..=100).step_by(4) { eprintln!("{i} R {:+.3e} {:+.3e}   S {:+.3e} {:+.3e}", s[0][i][0]-s[1][i][0], s[1][i][0]-s[2][i][0], s[0][i][3]-s[1][i][3], s[1][i][3]-s[2][i][3]); }
}
