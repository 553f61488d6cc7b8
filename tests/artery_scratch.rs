use artery_cosim::artery::{Artery, ArteryParams};
const MMHG: f64 = 133.322;
#[test]
fn scratch_mass() {
    let p = ArteryParams { n_cells: 200, ..Default::default() };
    let mut a = Artery::new(p).unwrap();
    let r_out = 90.0 * MMHG / 8.3e-5;
    let pin = |t: f64| { let tc = t % 0.8; (80.0 + 40.0 * if tc < 0.3 { (std::f64::consts::PI * tc / 0.3).sin().powi(2) } else { 0.0 }) * MMHG };
    a.equilibrate(pin(0.0), pin(0.0) / r_out).unwrap();
    let v0 = a.volume();
    let mut trap = 0.0;
    let mut qprev = a.q_u() - pin(0.0) / r_out;
    for k in 0..3000 {
        let t = (k + 1) as f64 * 1e-4;
        let qd = a.p_d() / r_out;
        a.advance(1e-4, pin(t), qd).unwrap();
        let q = a.q_u() - qd;
        trap += 0.5e-4 * (q + qprev);
        qprev = q;
    }
    let dv = a.volume() - v0;
    eprintln!("dV {dv:e} I {:e} rel {:e} trap {trap:e} rel {:e} stats {:?}", a.net_inflow(), (dv - a.net_inflow()) / dv.abs(), (dv - trap) / dv.abs(), a.stats());
}
