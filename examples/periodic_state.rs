//! How many beats (and how much wall time) `cosim run --periodic` needs to reach the periodic
//! steady state, by method: plain beats (depth 0), Anderson acceleration of the 0D state with the
//! segment going on (depth 4), the same on the whole state (the segment's serialised state too,
//! `--periodic-whole-state`), and the beat map that restarts every FMU (the segment at its static
//! equilibrium) with Anderson (depth 4); for the coupled system at the grids given, and for the 0D
//! model alone from a perturbed state. Prints a markdown table (docs/cosim.md, "The periodic state").
//!
//! `cargo run --release --example periodic_state -- [N_CELLS ...]` (default 100; the FMUs from
//! `scripts/build-fmus.sh` in $CARGO_TARGET_DIR/fmu or target/fmu).

use std::path::PathBuf;

use artery_cosim::cosim::periodic::{PeriodicOptions, find_periodic};
use artery_cosim::cosim::{Master, RunOptions, System, SystemSpec};

const MONITOR: &str = "artery.p_mid,artery.R_mid,artery.u_mid,artery.Q_u";

fn fmu(id: &str) -> PathBuf {
    let dir = std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("target"));
    dir.join("fmu").join(format!("{id}.fmu"))
}

fn row(label: &str, system: &System, p: &PeriodicOptions) {
    let mut m = Master::new(system.clone(), RunOptions { stop: 0.8, ..RunOptions::default() }).expect("system");
    match find_periodic(&mut m, p) {
        Ok(r) => println!(
            "| {label} | {} + 1 | {:.2} | {:.1e} | {:.1e} ({}) |",
            r.evaluations,
            r.wall.as_secs_f64(),
            r.residual,
            r.beat_change,
            r.beat_change_var
        ),
        Err(e) => {
            let msg = e.to_string();
            let tail = msg.split("changes: ").nth(1).and_then(|c| c.rsplit(", ").next()).unwrap_or("?");
            println!("| {label} | not converged in {} | - | - | last change {tail} |", p.max_beats);
        }
    }
}

fn main() {
    let grids: Vec<u32> = std::env::args().skip(1).map(|a| a.parse().expect("N_CELLS")).collect();
    let grids = if grids.is_empty() { vec![100] } else { grids };
    println!("| system, method | beats (evaluations + check) | wall s | residual of the states | change of the check beat |");
    println!("|---|---|---|---|---|");
    for n in grids {
        let mut spec = SystemSpec::default();
        spec.fmus.push(("circulation".into(), fmu("Circulation0D")));
        spec.fmus.push(("artery".into(), fmu("Artery1D")));
        spec.sets.push((format!("artery.n_cells={n}"), "example".into()));
        let system = System::build(&spec).expect("the FMUs (scripts/build-fmus.sh)");
        let base = PeriodicOptions { tolerance: 1e-5, monitor: Some(vec![MONITOR.into()]), max_beats: 120, ..PeriodicOptions::default() };
        row(&format!("coupled n = {n}, plain beats (depth 0)"), &system, &base);
        row(
            &format!("coupled n = {n}, Anderson(4) on the 0D state, segment goes on"),
            &system,
            &PeriodicOptions { depth: 4, ..base.clone() },
        );
        row(
            &format!("coupled n = {n}, Anderson(4) on the whole state (--periodic-whole-state)"),
            &system,
            &PeriodicOptions { depth: 4, whole_state: true, ..base.clone() },
        );
        row(
            &format!("coupled n = {n}, Anderson(4), every FMU restarted (segment re-equilibrated)"),
            &system,
            &PeriodicOptions { depth: 4, restart_all: true, max_beats: 60, ..base.clone() },
        );
    }
    let mut spec = SystemSpec::default();
    spec.fmus.push(("c".into(), fmu("Circulation0D")));
    for s in ["c.coupled=false", "c.x5_0=800", "c.x12_0=1e-4"] {
        spec.sets.push((s.into(), "example".into()));
    }
    let system = System::build(&spec).expect("Circulation0D");
    let base = PeriodicOptions { tolerance: 1e-8, max_beats: 300, ..PeriodicOptions::default() };
    row("0D alone (x5_0 = 800 Pa, x12_0 = 100 ml), plain beats, tol 1e-8", &system, &base);
    row("0D alone, Anderson(4), tol 1e-8", &system, &PeriodicOptions { depth: 4, ..base });
}
