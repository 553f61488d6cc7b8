use artery_cosim::circulation::*;
fn main() {
    let p = CirculationParams::default();
    let mut c = Circulation::new(p).unwrap();
    for beat in 0..60 {
        let (m, _) = measure_beat(&mut c, 800).unwrap();
        if beat % 5 == 0 || beat == 59 {
            println!("beat {beat}: {m:.3?}");
        }
    }
    println!("V_total = {} ml, switches {}", c.v_total() / ML, c.switch_count());
}
