use artery_cosim::artery::{Artery, ArteryParams};
const MMHG: f64 = 133.322;
#[test]
fn probe() {
    for n in [200usize, 800] {
    for jump in [-5.0, -10.0, 20.0, -20.0] {
        for ramp in [1e-4, 1e-3, 3e-3] {
            let params = ArteryParams { n_cells: n, ..Default::default() };
            let mut a = Artery::new(params).unwrap();
            a.equilibrate(100.0 * MMHG, 0.0).unwrap();
            let m = 16;
            let mut res = Ok(());
            for k in 1..=m { res = a.advance(ramp / m as f64, (100.0 + jump * k as f64 / m as f64) * MMHG, 0.0); if res.is_err() { break; } }
            if res.is_ok() { res = a.advance(0.02, (100.0 + jump) * MMHG, 0.0); }
            eprintln!("n {n} jump {jump} ramp {ramp}: {:?} t {} rejected {}", res.as_ref().err().map(|e| e.to_string().chars().take(150).collect::<String>()), a.time(), a.stats().rejected_steps);
        }
    }
    }
}
