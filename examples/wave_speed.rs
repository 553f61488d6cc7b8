//! Prints the Rust long-wave speed about the uniform Laplace state, `ArteryParams::laplace_wave_speed`
//! (docs/artery-linearisation.md), for a grid given on the command line, so that a test can compare it
//! with the independent Python version `scripts/paper/linearisation.py`
//! (tests/python/test_linearisation.py). An example rather than an FMU output: the speed is a derived
//! quantity that no FMU variable exposes, and a printer adds nothing to the library or the FMUs.
//!
//! usage: cargo run --release --example wave_speed -- C0 P1,P2,... LR1,LR2,...
//!   C0 in N/m, pressures in Pa, LR = L/L*; one line per (p, LR): `p LR c(m/s) T1(N/m)` ("none" if the
//!   wall collapses), full precision.
use artery_cosim::artery::ArteryParams;

fn list(s: &str) -> Vec<f64> {
    s.split(',').map(|v| v.trim().parse().expect("a number")).collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    assert_eq!(args.len(), 3, "usage: wave_speed C0 P1,P2,... LR1,LR2,...");
    let c0: f64 = args[0].parse().expect("C0 a number");
    for p in list(&args[1]) {
        for lr in list(&args[2]) {
            let prm = ArteryParams { c0, c_s: c0, l_star: ArteryParams::default().length / lr, ..Default::default() };
            match prm.laplace_wave_speed(p) {
                Some((c, t1)) => println!("{p:e} {lr:e} {c:.17e} {t1:.17e}"),
                None => println!("{p:e} {lr:e} none none"),
            }
        }
    }
}
